"""VectorAdder against the per-environment adder it replaced: the same chunks, field for field, in the same order."""

from __future__ import annotations

import numpy as np
import pytest

from pogrl.actor.adder import VectorAdder
from pogrl.proto import ProtocolError, TrajectoryChunk, encode
from tests.actor.reference_adder import EpisodeAdder

ENVS, OBS_DIM, ACTION_DIM, HIDDEN = 5, 3, 2, 4


class Both:
    """The two adders fed the same rows, numbering chunks and episodes as ActorCore does."""

    def __init__(self, context: int, max_rows: int, recurrent: bool) -> None:
        self.vector = VectorAdder("run", "actor-0", ENVS, context, max_rows)
        self.per_env = [EpisodeAdder("run", "actor-0", i, context, max_rows) for i in range(ENVS)]
        self.recurrent = recurrent
        self.seq = {"vector": 0, "per_env": 0}
        self.episodes = 0
        self.chunks: dict[str, list[TrajectoryChunk]] = {"vector": [], "per_env": []}

    def start(self, envs: np.ndarray, full: np.ndarray, partial: np.ndarray, acted: np.ndarray) -> None:
        ids = np.arange(self.episodes, self.episodes + len(envs))
        self.episodes += len(envs)
        self.vector.start(envs, ids, full, partial, acted)
        for k, i in enumerate(envs.tolist()):
            self.per_env[i].start(int(ids[k]), full[k], partial[k], bool(acted[k]))

    def _take(self, side: str, chunks: list[TrajectoryChunk]) -> None:
        self.chunks[side] += chunks
        self.seq[side] += len(chunks)

    def flush(self, version: int) -> None:
        self._take("vector", self.vector.flush(version, self.seq["vector"]))
        for adder in self.per_env:
            chunk = adder.flush(version, self.seq["per_env"])
            if chunk is not None:
                self._take("per_env", [chunk])

    def step(self, rng: np.random.Generator, version: int, discrete: bool, p_end: float) -> np.ndarray:
        if self.recurrent:
            states = rng.normal(size=(ENVS, 4, HIDDEN)).astype(np.float32)
            self.vector.set_policy_states(states)
            for i, adder in enumerate(self.per_env):
                if adder.pending == 0:
                    adder.policy_state = states[i]
        if discrete:
            actions = rng.integers(0, ACTION_DIM, ENVS)
        else:
            actions = rng.normal(size=(ENVS, ACTION_DIM)).astype(np.float32)
        log_probs = rng.normal(size=ENVS).astype(np.float32)
        rewards = rng.normal(size=ENVS)  # float64, as environments return them
        terminated = rng.random(ENVS) < p_end
        truncated = ~terminated & (rng.random(ENVS) < p_end / 2)
        full = rng.normal(size=(ENVS, OBS_DIM)).astype(np.float32)
        partial = full * (rng.random((ENVS, OBS_DIM)) < 0.5)
        acted = rng.random(ENVS) < 0.5
        self._take("vector", self.vector.add(actions, log_probs, rewards, terminated, truncated, full, partial,
                                             acted, version, self.seq["vector"]))
        for i, adder in enumerate(self.per_env):
            chunk = adder.add(actions[i], log_probs[i], rewards[i], terminated[i], truncated[i], full[i], partial[i],
                              acted[i], version, self.seq["per_env"])
            if chunk is not None:
                self._take("per_env", [chunk])
        ended = np.flatnonzero(terminated | truncated)
        if len(ended):
            self.start(ended, rng.normal(size=(len(ended), OBS_DIM)).astype(np.float32),
                       np.zeros((len(ended), OBS_DIM), np.float32), rng.random(len(ended)) < 0.5)
        return ended


@pytest.mark.parametrize("recurrent", [False, True])
@pytest.mark.parametrize("discrete", [False, True])
@pytest.mark.parametrize(("context", "max_rows", "p_end"), [(3, 4, 0.15), (0, 1, 0.1), (2, 7, 0.05), (4, 64, 0.3)])
def test_vector_adder_matches_the_per_environment_adder(
    context: int, max_rows: int, p_end: float, discrete: bool, recurrent: bool
) -> None:
    rng = np.random.default_rng([context, max_rows, int(discrete), int(recurrent)])
    both = Both(context, max_rows, recurrent)
    both.start(np.arange(ENVS), rng.normal(size=(ENVS, OBS_DIM)).astype(np.float32),
               np.zeros((ENVS, OBS_DIM), np.float32), rng.random(ENVS) < 0.5)
    version, ends = 0, 0
    for _ in range(300):
        if rng.random() < 0.05:  # a new policy version: the rows of the old one are sent first
            both.flush(version)
            version += 1
        ends += len(both.step(rng, version, discrete, p_end))
    both.flush(version)
    vector, per_env = both.chunks["vector"], both.chunks["per_env"]
    assert ends > 20
    assert len(vector) == len(per_env) > 50
    assert any(c.n_context > 0 for c in vector) == (context > 0)
    assert any(c.policy_state is not None for c in vector) == recurrent
    for new, old in zip(vector, per_env, strict=True):
        assert new == old  # every field, arrays by dtype, shape and bytes
        assert encode(new) == encode(old)
    assert [c.seq for c in vector] == list(range(len(vector)))


def test_pending_counts_rows_not_yet_sent() -> None:
    adder = VectorAdder("run", "a", 2, context=1, max_rows=3)
    adder.start(np.arange(2), np.arange(2), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros(2, bool))
    np.testing.assert_array_equal(adder.pending, [0, 0])
    no = np.zeros(2, bool)
    assert adder.add(np.zeros(2, np.int64), np.zeros(2), np.zeros(2), no, no, np.ones((2, 1)), np.ones((2, 1)),
                     no, 0, 0) == []
    np.testing.assert_array_equal(adder.pending, [1, 1])
    chunks = adder.add(np.zeros(2, np.int64), np.zeros(2), np.zeros(2), np.array([True, False]), no,
                       np.ones((2, 1)), np.ones((2, 1)), no, 0, 7)
    assert [(c.env_index, c.seq, c.n_rows) for c in chunks] == [(0, 7, 2)]
    np.testing.assert_array_equal(adder.pending, [0, 2])


@pytest.mark.parametrize("bad", ["reward", "log_prob", "next_obs", "action", "first_obs", "state"])
def test_nonfinite_rows_are_refused_as_they_are_written(bad: str) -> None:
    """Chunks are built unchecked, so the adder checks each row for what the chunk's checks would find."""
    adder = VectorAdder("run", "a", 2, context=1, max_rows=3)
    first = np.zeros((2, 1), np.float32)
    if bad == "first_obs":
        first[1] = np.nan
        with pytest.raises(ProtocolError, match="nonfinite"):
            adder.start(np.arange(2), np.arange(2), first, first, np.zeros(2, bool))
        return
    adder.start(np.arange(2), np.arange(2), first, first, np.zeros(2, bool))
    if bad == "state":
        with pytest.raises(ProtocolError, match="nonfinite"):
            adder.set_policy_states(np.full((2, 4, 3), np.inf, np.float32))
        return
    row = {"actions": np.zeros((2, 1), np.float32), "log_probs": np.zeros(2), "rewards": np.zeros(2),
           "next_full": np.zeros((2, 1), np.float32)}
    key = {"reward": "rewards", "log_prob": "log_probs", "next_obs": "next_full", "action": "actions"}[bad]
    row[key][1] = np.inf if bad == "reward" else np.nan
    no = np.zeros(2, bool)
    named = {"rewards": "rewards", "log_probs": "log_probs", "next_full": "full_obs, partial_obs", "actions": "actions"}
    with pytest.raises(ProtocolError, match=f"^nonfinite: {named[key]} holds"):
        adder.add(row["actions"], row["log_probs"], row["rewards"], no, no, row["next_full"], row["next_full"], no,
                  0, 0)


@pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")
def test_a_float64_reward_too_large_for_float32_is_refused() -> None:
    adder = VectorAdder("run", "a", 1, context=0, max_rows=3)
    adder.start(np.arange(1), np.arange(1), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros(1, bool))
    no = np.zeros(1, bool)
    with pytest.raises(ProtocolError, match="nonfinite"):
        adder.add(np.zeros(1, np.int64), np.zeros(1), np.array([1e300]), no, no, np.zeros((1, 1)),
                  np.zeros((1, 1)), no, 0, 0)
