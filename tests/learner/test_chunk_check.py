"""ChunkCheck: what the run's own actors send passes; chunks no honest actor of the run can make are refused."""

from __future__ import annotations

from typing import Any

import msgspec
import numpy as np
import pytest

from pogrl.actor.core import ActorCore, ActorSettings, task_layout
from pogrl.learner.chunk_check import ChunkCheck
from pogrl.policy.acting import make_acting_policy
from pogrl.proto import NDArray, ProtocolError, TrajectoryChunk
from pogrl.services.config.settings import build_config
from pogrl.services.roles.learner_service import build_chunk_check, build_core, chunk_sender
from tests.zero_chunk import zero_chunk

CASES = [("cartpole", "ppo"), ("cartpole", "ppo-lstm"), ("rocksample-4-4", "copos"), ("gym:Pendulum-v1", "sac"),
         ("gym:Pendulum-v1", "trpo")]


def honest_chunks(task: str, algo: str, steps: int = 120) -> tuple[ChunkCheck, list[TrajectoryChunk]]:
    """The check of a run and the chunks its own actor makes (its real acting policy, real environments)."""
    config = build_config(task=task, algo=algo, chunk_rows=16, envs_per_actor=2)
    run_task = config.make_task()
    layout = task_layout(run_task, config.policy_history_length)
    policy = make_acting_policy(build_core(config, "learner", layout, run_task).weights(), seed=0)
    settings = ActorSettings(config.run_id, "actor-0", num_envs=2, history_length=config.policy_history_length,
                             chunk_rows=config.chunk_rows, seed=0)
    actor = ActorCore(run_task, settings)
    chunks: list[TrajectoryChunk] = []
    for _ in range(steps):
        chunks += actor.step(policy, 0.5)
    actor.close()
    return build_chunk_check(config, layout, run_task), chunks + actor.flush()


@pytest.mark.parametrize(("task", "algo"), CASES)
def test_every_chunk_of_the_runs_own_actor_passes(task: str, algo: str) -> None:
    check, chunks = honest_chunks(task, algo)
    assert chunks
    for chunk in chunks:
        check.check(chunk, chunk_sender(f"pogrl/run/chunk/{chunk.actor_id}"))


def altered(chunk: TrajectoryChunk, **arrays: np.ndarray | None) -> TrajectoryChunk:
    """The chunk with some fields replaced (arrays given as numpy), through the real constructor."""
    fields: dict[str, Any] = {name: getattr(chunk, name) for name in chunk.__struct_fields__}
    for name, value in arrays.items():
        fields[name] = value if value is None or not isinstance(value, np.ndarray) else NDArray.from_numpy(value)
    return TrajectoryChunk(**fields)


@pytest.fixture(scope="module")
def cartpole() -> tuple[ChunkCheck, TrajectoryChunk]:
    check, chunks = honest_chunks("cartpole", "ppo")
    return check, next(c for c in chunks if c.n_new >= 4)


def reason(check: ChunkCheck, chunk: TrajectoryChunk, key_actor: str | None = None) -> str:
    with pytest.raises(ProtocolError) as caught:
        check.check(chunk, key_actor)
    return caught.value.reason


def test_an_action_index_beyond_the_task_is_refused(cartpole: tuple[ChunkCheck, TrajectoryChunk]) -> None:
    check, chunk = cartpole
    actions = chunk.actions.to_numpy().copy()
    actions[-1] = 99
    assert reason(check, altered(chunk, actions=actions)) == "action_range"
    actions[-1] = -1
    assert reason(check, altered(chunk, actions=actions)) == "action_range"


def test_observations_of_another_width_are_refused(cartpole: tuple[ChunkCheck, TrajectoryChunk]) -> None:
    check, chunk = cartpole
    wide = np.zeros((chunk.n_rows + 1, 65), np.float32)
    assert reason(check, altered(chunk, full_obs=wide, partial_obs=wide)) == "spec"


def test_continuous_actions_for_a_discrete_task_are_refused(cartpole: tuple[ChunkCheck, TrajectoryChunk]) -> None:
    check, chunk = cartpole
    assert reason(check, altered(chunk, actions=np.zeros((chunk.n_rows, 2), np.float32))) == "spec"


def test_a_policy_state_for_a_feed_forward_policy_is_refused(cartpole: tuple[ChunkCheck, TrajectoryChunk]) -> None:
    check, chunk = cartpole
    assert reason(check, altered(chunk, policy_state=np.zeros((4, 32), np.float32))) == "spec"


def test_more_rows_than_an_actor_cuts_a_chunk_at_are_refused(cartpole: tuple[ChunkCheck, TrajectoryChunk]) -> None:
    check, chunk = cartpole
    long = zero_chunk(chunk.run_id, check.chunk_rows + 1, actor_id=chunk.actor_id)
    assert reason(check, long) == "episode"
    over_context = check.context_rows + 1
    assert reason(check, msgspec.structs.replace(long, n_context=over_context, first_step=over_context)) == "episode"
    check.check(msgspec.structs.replace(long, n_context=1, first_step=1))  # 16 new rows, 1 context: an actor's


def test_an_episode_past_the_time_limit_is_refused() -> None:
    check, chunks = honest_chunks("cartpole", "ppo")
    chunk = next(c for c in chunks if c.n_context == check.context_rows and c.n_new >= 4)  # mid-episode
    assert check.max_episode_steps == 500
    last = msgspec.structs.replace(chunk, first_step=500 - chunk.n_new)
    check.check(last)
    assert reason(check, msgspec.structs.replace(last, first_step=last.first_step + 1)) == "episode"


def test_a_chunk_naming_another_actor_than_its_key_is_refused(cartpole: tuple[ChunkCheck, TrajectoryChunk]) -> None:
    check, chunk = cartpole
    assert reason(check, chunk, key_actor="actor-7") == "key"
    check.check(chunk, key_actor=chunk.actor_id)


def test_squashed_actions_must_lie_within_the_bounds() -> None:
    check, chunks = honest_chunks("gym:Pendulum-v1", "sac", steps=20)
    assert check.action_bounds is not None
    chunk = chunks[0]
    actions = chunk.actions.to_numpy().copy()
    actions[0, 0] = 2.0  # the bound itself
    check.check(altered(chunk, actions=actions))
    actions[0, 0] = 2.5
    assert reason(check, altered(chunk, actions=actions)) == "action_range"


def test_a_recurrent_run_needs_the_state_of_its_own_lstm_size() -> None:
    check, chunks = honest_chunks("cartpole", "ppo-lstm", steps=20)
    chunk = chunks[0]
    assert reason(check, altered(chunk, policy_state=None)) == "spec"
    assert reason(check, altered(chunk, policy_state=np.zeros((4, 8), np.float32))) == "spec"


def test_a_chunk_must_repeat_exactly_the_context_its_history_needs() -> None:
    """Fewer context rows than the history needs once crashed SAC's replay, and fed on-policy learners wrong
    histories; more are refused too."""
    check, chunks = honest_chunks("gym:Pendulum-v1", "sac", steps=40)
    chunk = next(c for c in chunks if c.n_context == check.context_rows)
    for n_context in (0, check.context_rows - 1):
        cut = msgspec.structs.replace(chunk, n_context=n_context)
        assert reason(check, cut) == "episode"
