"""Golden vectors of the wire protocol: one small, deterministic message per file.

Run `python tests/proto/golden/make_golden.py` from the repository root to (re)write the
`*.msgpack` files next to this script; `--check` only compares and exits 1 on a difference.
The tests (tests/proto/test_golden.py) import this module for the expected messages and fail
when `encode(expected)` no longer reproduces a file byte for byte, so an accidental schema change
is caught. After an intended change, regenerate, review the diff and update docs/protocol.md.

The factories below (`chunk`, `mixing_state`, ...) are also the tests' canonical valid messages.
Between them the files reach every message type, every nested type and every optional field
(tests/proto/test_golden.py fails when one is left out). `policy_weights` keeps placeholder tensor
names (`net.*`); `policy_weights_squashed` and `policy_weights_recurrent` carry the names, order and
shapes of the real networks (`pogrl.policy`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import msgspec
import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
if str(REPO) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(REPO))

from pogrl.proto import (  # noqa: E402
    ActorAccepted,
    ActorCredit,
    Command,
    LearnerMetrics,
    Message,
    MixingState,
    NDArray,
    PolicySpec,
    PolicyWeights,
    SampleReport,
    ScheduleSpec,
    Stats,
    TrajectoryBulk,
    TrajectoryChunk,
    encode,
)
from pogrl.proto.bulk import bulk_of  # noqa: E402

RUN = "run-1"


def arr(values: object, dtype: str) -> NDArray:
    return NDArray.from_numpy(np.asarray(values, dtype=dtype))


def chunk(
    *,
    continuous: bool = False,
    n_rows: int = 3,
    n_context: int = 1,
    first_step: int = 5,
    obs_dim: int = 2,
    action_dim: int = 2,
    terminated_last: bool = True,
    run_id: str = RUN,
) -> TrajectoryChunk:
    """A valid chunk: obs values are row*10 + column, so every row is recognisable."""
    obs = np.arange(n_rows + 1, dtype=np.float32)[:, None] * 10 + np.arange(obs_dim, dtype=np.float32)
    if continuous:
        actions = arr(np.arange(n_rows * action_dim).reshape(n_rows, action_dim) * 0.25 - 0.5, "float32")
    else:
        actions = arr(np.arange(n_rows) % 4, "int64")
    terminated = np.zeros(n_rows, dtype=bool)
    terminated[-1] = terminated_last
    return TrajectoryChunk(
        v=1,
        run_id=run_id,
        actor_id="actor-0",
        env_index=1,
        episode_id=7,
        seq=42,
        policy_version=3,
        first_step=first_step,
        n_context=n_context,
        full_obs=arr(obs, "float32"),
        partial_obs=arr(obs * np.array([1.0] + [0.0] * (obs_dim - 1), dtype=np.float32), "float32"),
        acted_partial=arr(np.arange(n_rows + 1) % 2 == 1, "bool"),
        actions=actions,
        log_probs=arr(-0.5 * np.arange(1, n_rows + 1), "float32"),
        rewards=arr(np.arange(n_rows) * 0.5 + 1.0, "float32"),
        terminated=arr(terminated, "bool"),
        truncated=arr(np.zeros(n_rows, dtype=bool), "bool"),
    )


def mixing_state(run_id: str = RUN) -> MixingState:
    return MixingState(
        v=1,
        run_id=run_id,
        seq=17,
        global_samples=12288,
        target_samples=1000000,
        iteration=6,
        policy_version=6,
        p_partial=0.25,
        phase="training",
        paused=False,
        accepting=True,
    )


def mixing_state_with_credits(run_id: str = RUN) -> MixingState:
    """An off-policy MixingState with two actors' credit lines (minor 3)."""
    return msgspec.structs.replace(mixing_state(run_id), credits={
        "actor-0": ActorCredit(granted=12400, accepted=12200, seen_below=1700000000000042),
        "actor-1": ActorCredit(granted=96, accepted=88, seen_below=0),
    })


SCHEDULES: dict[str, ScheduleSpec] = {  # MixingState.schedule (minor 7): between them, every ScheduleSpec field
    "step": ScheduleSpec(kind="StepSchedule", from_iteration=7, n_mix=500000, levels=4),
    "exponential": ScheduleSpec(kind="ExponentialSchedule", from_iteration=0, n_mix=500000, rate=-2.5),
    "table": ScheduleSpec(kind="TableSchedule", from_iteration=7, points=[(0, 0.0), (10000, 0.25), (500000, 1.0)]),
    "constant": ScheduleSpec(kind="ConstantSchedule", from_iteration=3, value=1.0),
}


def mixing_state_with_schedule(kind: str, run_id: str = RUN) -> MixingState:
    """The plain MixingState carrying the schedule the scheduler holds (minor 7): the run's own
    (from_iteration 0) or one a set_schedule asked for, applying from a learner iteration."""
    return msgspec.structs.replace(mixing_state(run_id), schedule=SCHEDULES[kind])


def policy_weights(run_id: str = RUN) -> PolicyWeights:
    return PolicyWeights(
        v=1,
        run_id=run_id,
        version=6,
        iteration=6,
        spec=PolicySpec(kind="categorical", input_dim=3, action_dim=2, hidden=[4], activation="tanh"),
        tensors={
            "net.0.weight": arr(np.arange(12).reshape(4, 3) * 0.125 - 0.75, "float32"),
            "net.0.bias": arr(np.zeros(4), "float32"),
            "net.2.weight": arr(0.25 - np.arange(8).reshape(2, 4) * 0.25, "float32"),
            "net.2.bias": arr([0.5, -0.5], "float32"),
        },
    )


def sample_report(run_id: str = RUN, return_last40: float | None = -12.5) -> SampleReport:
    return SampleReport(
        v=1,
        run_id=run_id,
        learner_id="learner-0",
        accepted_samples=12288,
        iteration=6,
        policy_version=6,
        accepting=True,
        done=False,
        episodes=31,
        return_last40=return_last40,
        dropped={"stale": 2, "shape": 1},
        duplicates=3,
    )


def sample_report_with_actors(run_id: str = RUN) -> SampleReport:
    """An off-policy SampleReport with its sample limit and two actors' counts (minor 3)."""
    return msgspec.structs.replace(sample_report(run_id), sample_limit=12400, actors={
        "actor-0": ActorAccepted(accepted=12200, seen_below=1700000000000042),
        "actor-1": ActorAccepted(accepted=88, seen_below=0),
    })


def command(run_id: str = RUN) -> Command:
    return Command(
        v=1,
        run_id=run_id,
        command="set_schedule",
        args={"schedule": "linear", "steps": 100000, "start": 1.0, "hold": True},
        issued_by="api",
    )


def stats(run_id: str = RUN) -> Stats:
    return Stats(
        v=1,
        run_id=run_id,
        role="actor",
        process_id="actor-0",
        host="node-a",
        pid=4242,
        time=1700000000.5,
        policy_version=6,
        steps=2048,
        counters={"chunks_sent": 64.0, "steps_per_s": 512.25},
    )


def learner_metrics(run_id: str = RUN) -> LearnerMetrics:
    return LearnerMetrics(
        v=1,
        run_id=run_id,
        learner_id="learner",
        iteration=12,
        time=1700000001.25,
        record={"iteration": 12.0, "loss/policy": -0.5, "return_last40": None},
    )


def recurrent_chunk(run_id: str = RUN) -> TrajectoryChunk:
    """A PPO-LSTM chunk (minor 1): the discrete chunk with the (h, c) states of both LSTMs (lstm_hidden 2)
    before its first new row; one context row, as a recurrent policy's history is one frame."""
    state = np.arange(8, dtype=np.float32).reshape(4, 2) * 0.125 - 0.5
    return msgspec.structs.replace(chunk(run_id=run_id), policy_state=arr(state, "float32"))


def bulk(run_id: str = RUN) -> TrajectoryBulk:
    """A bulk (minor 8) of two chunks of actor-0 at version 3: the discrete chunk (environment 1, 1 context
    row, 2 new) and a whole 2-step episode of environment 2."""
    episode = msgspec.structs.replace(chunk(run_id=run_id, n_rows=2, n_context=0, first_step=0), env_index=2,
                                      episode_id=8)
    return bulk_of([chunk(run_id=run_id), episode], seq=43)


def recurrent_bulk(run_id: str = RUN) -> TrajectoryBulk:
    """The recurrent chunk alone as a bulk: `policy_state` float32 [1, 4, 2]."""
    return bulk_of([recurrent_chunk(run_id)], seq=44)


def policy_weights_minor(run_id: str = RUN) -> PolicyWeights:
    """The placeholder weights from a learner of minor 8 (`minor`: it takes TrajectoryBulk)."""
    return msgspec.structs.replace(policy_weights(run_id), minor=8)


def squashed_policy_weights(run_id: str = RUN) -> PolicyWeights:
    """SAC's acting policy (kind squashed_gaussian, minor 1) with the real network's tensors: input 3 ->
    [4] (relu) -> [mean, log std] of one action in [-2, 2] (scale 2, bias 0), from a learner resumed once
    (epoch 1, minor 6). A zero input gives mean 0.5625, log std 1.625; an all-ones input a log std of 7.25,
    clamped to 2."""
    return PolicyWeights(
        v=1,
        run_id=run_id,
        version=3,
        iteration=3,
        spec=PolicySpec(kind="squashed_gaussian", input_dim=3, action_dim=1, hidden=[4], activation="relu"),
        tensors={
            "action_scale": arr([2.0], "float32"),
            "action_bias": arr([0.0], "float32"),
            "body.0.weight": arr(np.arange(12).reshape(4, 3) * 0.25 - 1.5, "float32"),
            "body.0.bias": arr([0.0, 0.25, -0.25, 0.5], "float32"),
            "body.2.weight": arr([[0.5, -0.25, 0.75, 1.0], [0.25, 0.5, -0.5, 2.0]], "float32"),
            "body.2.bias": arr([0.125, 0.5], "float32"),
        },
        epoch=1,
    )


_RECURRENT_TENSORS: tuple[tuple[str, tuple[int, ...]], ...] = (  # the state_dict of RecurrentPolicyNet below
    ("obs_mean", (4,)), ("obs_std", (4,)), ("critic_mean", (4,)), ("critic_std", (4,)),
    ("lstm.weight_ih_l0", (8, 4)), ("lstm.weight_hh_l0", (8, 2)), ("lstm.bias_ih_l0", (8,)), ("lstm.bias_hh_l0", (8,)),
    ("critic_lstm.weight_ih_l0", (8, 4)), ("critic_lstm.weight_hh_l0", (8, 2)), ("critic_lstm.bias_ih_l0", (8,)),
    ("critic_lstm.bias_hh_l0", (8,)), ("head.weight", (2, 2)), ("head.bias", (2,)),
)


def _recurrent_values(name: str, shape: tuple[int, ...]) -> np.ndarray:
    """Recognisable values: a std is 1, 1.25, 1.5, ...; everything else cycles -0.375 .. 0.375."""
    count = int(np.prod(shape))
    if name.endswith("_std"):
        return (1.0 + 0.25 * np.arange(count)).reshape(shape)
    return ((np.arange(count) % 7 - 3) * 0.125).reshape(shape)


def recurrent_policy_weights(run_id: str = RUN) -> PolicyWeights:
    """PPO-LSTM's acting policy with the real network's tensors: categorical over 2 actions, one frame of
    1 + obs_dim 1 + 2 = 4 inputs, lstm_hidden 2 (minor 1), standardised inputs (obs_norm, minor 2 and 4)
    and the asymmetric critic (critic_full, minor 2)."""
    return PolicyWeights(
        v=1,
        run_id=run_id,
        version=2,
        iteration=2,
        spec=PolicySpec(kind="categorical", input_dim=4, action_dim=2, hidden=[], activation="tanh", lstm_hidden=2,
                        obs_norm=True, critic_full=True),
        tensors={name: arr(_recurrent_values(name, shape), "float32") for name, shape in _RECURRENT_TENSORS},
    )


def sample_report_resumed(run_id: str = RUN) -> SampleReport:
    """An on-policy report of a learner resumed twice (epoch 2, minor 6), 512 samples into the batch of
    its seventh iteration (iteration_start_samples, minor 5)."""
    return msgspec.structs.replace(sample_report(run_id), accepted_samples=12800, iteration_start_samples=12288,
                                   epoch=2)


def golden_messages() -> dict[str, Message]:
    """File stem -> the message the file holds."""
    return {
        "trajectory_chunk_discrete": chunk(),
        "trajectory_chunk_continuous": chunk(continuous=True, terminated_last=False),
        "trajectory_chunk_recurrent": recurrent_chunk(),
        "trajectory_bulk": bulk(),
        "trajectory_bulk_recurrent": recurrent_bulk(),
        "mixing_state": mixing_state(),
        "mixing_state_credits": mixing_state_with_credits(),
        "mixing_state_schedule_step": mixing_state_with_schedule("step"),
        "mixing_state_schedule_exponential": mixing_state_with_schedule("exponential"),
        "mixing_state_schedule_table": mixing_state_with_schedule("table"),
        "mixing_state_schedule_constant": mixing_state_with_schedule("constant"),
        "policy_weights": policy_weights(),
        "policy_weights_minor": policy_weights_minor(),
        "policy_weights_squashed": squashed_policy_weights(),
        "policy_weights_recurrent": recurrent_policy_weights(),
        "sample_report": sample_report(),
        "sample_report_actors": sample_report_with_actors(),
        "sample_report_resumed": sample_report_resumed(),
        "command": command(),
        "stats": stats(),
        "learner_metrics": learner_metrics(),
    }


def main(argv: list[str]) -> int:
    check = "--check" in argv
    differ = []
    for stem, message in golden_messages().items():
        path = HERE / f"{stem}.msgpack"
        payload = encode(message)
        if check:
            if not path.exists() or path.read_bytes() != payload:
                differ.append(path.name)
        else:
            path.write_bytes(payload)
            print(f"wrote {path.relative_to(REPO)} ({len(payload)} bytes)")
    if differ:
        print("differ from the current encoding: " + ", ".join(differ))
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
