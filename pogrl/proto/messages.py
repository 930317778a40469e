"""Message types, one per channel. Field comments are the protocol reference (docs/protocol.md).

Evolution rules: a new optional field (with a default) is a minor change and old receivers ignore
it; removing or retyping a field, or changing a meaning, bumps PROTOCOL_MAJOR.
"""

from __future__ import annotations

import itertools
import math
from typing import Annotated, Literal

import msgspec
import numpy as np

from pogrl.proto.arrays import NDArray
from pogrl.proto.errors import ProtocolError
from pogrl.proto.version import PROTOCOL_MAJOR

NonNegInt = Annotated[int, msgspec.Meta(ge=0)]
Probability = Annotated[float, msgspec.Meta(ge=0.0, le=1.0)]
Identifier = Annotated[str, msgspec.Meta(pattern=r"^[A-Za-z0-9_.\-]{1,64}\Z")]  # \Z: "$" would allow a trailing newline
MAX_ACTORS = 4096  # entries of a per-actor map (SampleReport.actors, MixingState.credits)


class _Message(msgspec.Struct, frozen=True, tag_field="type", tag=True):
    v: int
    run_id: Identifier

    def __post_init__(self) -> None:
        if self.v != PROTOCOL_MAJOR:
            raise ProtocolError("version", f"protocol major {self.v}, this side speaks {PROTOCOL_MAJOR}")


def _check_finite(name: str, value: float | None) -> None:
    if value is not None and not math.isfinite(value):
        raise ProtocolError("nonfinite", f"{name} is {value}")


class TrajectoryChunk(_Message, frozen=True, omit_defaults=True):
    """Actor to learner: a contiguous piece of one episode of one environment.

    Rows 0..n_context-1 repeat the episode's preceding steps (already sent) so that the learner
    can rebuild every new step's history without keeping state; rows n_context..n_rows-1 are new.
    Observation arrays carry one extra, final row: the observation after the last step (the
    bootstrap frame). Only the last step may be terminated or truncated.
    """

    actor_id: Identifier  # the publishing actor process
    env_index: NonNegInt  # which of the actor's environments
    episode_id: NonNegInt  # unique per actor
    seq: NonNegInt  # per-actor chunk sequence number, strictly increasing
    policy_version: NonNegInt  # version of the weights that chose every new action
    first_step: NonNegInt  # step index within the episode of the first new row
    n_context: NonNegInt  # number of leading context rows
    full_obs: NDArray  # float32 [n_rows + 1, obs_dim]
    partial_obs: NDArray  # float32 [n_rows + 1, obs_dim]
    acted_partial: NDArray  # bool [n_rows + 1]: the view the actor acted on was partial
    actions: NDArray  # int64 [n_rows] (discrete) or float32 [n_rows, action_dim]
    log_probs: NDArray  # float32 [n_rows]: log-probability under the acting policy
    rewards: NDArray  # float32 [n_rows]
    terminated: NDArray  # bool [n_rows]
    truncated: NDArray  # bool [n_rows]
    policy_state: NDArray | None = None  # recurrent: float32 [4, lstm_hidden], (h, c) of policy and critic LSTMs
    # before the first new row; absent for feed-forward policies

    def __post_init__(self) -> None:
        super().__post_init__()
        rows = self.rewards.shape[0] if self.rewards.shape else -1
        per_row = {
            "actions": self.actions,
            "log_probs": self.log_probs,
            "rewards": self.rewards,
            "terminated": self.terminated,
            "truncated": self.truncated,
        }
        for name, array in per_row.items():
            if not array.shape or array.shape[0] != rows:
                raise ProtocolError("shape", f"{name} has {array.shape}, expected {rows} rows")
        for name, array in {"log_probs": self.log_probs, "rewards": self.rewards}.items():
            if len(array.shape) != 1 or array.dtype != "float32":
                raise ProtocolError("shape", f"{name} must be float32 [rows], got {array.dtype}{array.shape}")
        for name, array in {"terminated": self.terminated, "truncated": self.truncated}.items():
            if len(array.shape) != 1 or array.dtype != "bool":
                raise ProtocolError("shape", f"{name} must be bool [rows], got {array.dtype}{array.shape}")
        if not (self.actions.dtype == "int64" and len(self.actions.shape) == 1) and not (
            self.actions.dtype == "float32" and len(self.actions.shape) == 2
        ):
            raise ProtocolError(
                "shape", f"actions must be int64 [rows] or float32 [rows, dim], got {self.actions.dtype}"
            )
        obs_shape = self.full_obs.shape
        if len(obs_shape) != 2 or obs_shape[0] != rows + 1 or self.full_obs.dtype != "float32":
            raise ProtocolError("shape", f"full_obs must be float32 [{rows + 1}, dim], got {obs_shape}")
        if self.partial_obs.shape != obs_shape or self.partial_obs.dtype != "float32":
            raise ProtocolError("shape", f"partial_obs {self.partial_obs.shape} differs from full_obs {obs_shape}")
        if self.acted_partial.shape != [rows + 1] or self.acted_partial.dtype != "bool":
            raise ProtocolError("shape", f"acted_partial must be bool [{rows + 1}]")
        if self.n_context >= rows or self.n_context > self.first_step:
            raise ProtocolError("shape", f"n_context {self.n_context} with {rows} rows at step {self.first_step}")
        state = self.policy_state
        if state is not None and (state.dtype != "float32" or len(state.shape) != 2 or state.shape[0] != 4):
            raise ProtocolError("shape", f"policy_state must be float32 [4, hidden], got {state.dtype}{state.shape}")
        ends = self.terminated.to_numpy()[:-1] | self.truncated.to_numpy()[:-1]
        if ends.any():
            raise ProtocolError("shape", "an episode end before the last row")

    @property
    def n_rows(self) -> int:
        return self.rewards.shape[0]

    @property
    def n_new(self) -> int:
        return self.n_rows - self.n_context


MAX_SEGMENTS = 1 << 16  # chunks one TrajectoryBulk carries at most
_SEGMENT_FIELDS = ("env_index", "episode_id", "first_step", "n_context")


class TrajectoryBulk(_Message, frozen=True, omit_defaults=True):
    """Actor to learner (minor 8): k chunks of one actor and one policy version in one message, their
    arrays concatenated.

    Segment j is what a TrajectoryChunk would carry: its rows (context rows first) are rows
    offsets[j]..offsets[j+1]-1 of the per-row arrays, and its observation rows, each segment with its
    bootstrap row, are rows offsets[j]+j..offsets[j+1]+j of the observation arrays. The learner counts the
    bulk once, by (actor_id, seq), as it counts a chunk. Every rule of a chunk holds per segment, checked in
    one pass over the arrays.
    """

    actor_id: Identifier  # the publishing actor process (also the last key segment)
    seq: NonNegInt  # per-actor sequence number, shared with the actor's chunks, strictly increasing
    policy_version: NonNegInt  # version of the weights that chose every new action of every segment
    env_index: NDArray  # int64 [k]: each segment's environment
    episode_id: NDArray  # int64 [k]: each segment's episode
    first_step: NDArray  # int64 [k]: step index within the episode of each segment's first new row
    n_context: NDArray  # int64 [k]: each segment's leading context rows
    offsets: NDArray  # int64 [k + 1]: 0, then the cumulative row count of the segments
    full_obs: NDArray  # float32 [n_rows + k, obs_dim]
    partial_obs: NDArray  # float32 [n_rows + k, obs_dim]
    acted_partial: NDArray  # bool [n_rows + k]
    actions: NDArray  # int64 [n_rows] (discrete) or float32 [n_rows, action_dim]
    log_probs: NDArray  # float32 [n_rows]
    rewards: NDArray  # float32 [n_rows]
    terminated: NDArray  # bool [n_rows]
    truncated: NDArray  # bool [n_rows]
    policy_state: NDArray | None = None  # recurrent: float32 [k, 4, lstm_hidden], each segment's state

    def __post_init__(self) -> None:
        super().__post_init__()
        k = self._check_segments()
        rows = self.n_rows
        counts = np.diff(self.offsets.to_numpy())
        context = self.n_context.to_numpy()
        if (counts < 1).any() or (context >= counts).any() or (context > self.first_step.to_numpy()).any():
            raise ProtocolError("shape", "a segment without new rows, or with more context rows than its step")
        _check_rows(self, rows, rows + k)
        state = self.policy_state
        if state is not None and (state.dtype != "float32" or len(state.shape) != 3 or state.shape[:2] != [k, 4]):
            raise ProtocolError("shape", f"policy_state must be float32 [{k}, 4, hidden], got "
                                         f"{state.dtype}{state.shape}")
        ends = self.terminated.to_numpy() | self.truncated.to_numpy()
        last = self.offsets.to_numpy()[1:] - 1
        if int(ends.sum()) != int(ends[last].sum()):
            raise ProtocolError("shape", "an episode end before a segment's last row")

    def _check_segments(self) -> int:
        """The segment count; raises unless the per-segment arrays are int64 [k], k in 1..MAX_SEGMENTS,
        non-negative, and the offsets run from 0 to the row count."""
        k = self.env_index.shape[0] if len(self.env_index.shape) == 1 else -1
        if not 1 <= k <= MAX_SEGMENTS:
            raise ProtocolError("shape", f"{k} segments, a bulk carries 1 to {MAX_SEGMENTS}")
        for name in _SEGMENT_FIELDS:
            array = getattr(self, name)
            if array.dtype != "int64" or array.shape != [k]:
                raise ProtocolError("shape", f"{name} must be int64 [{k}], got {array.dtype}{array.shape}")
            if (array.to_numpy() < 0).any():
                raise ProtocolError("shape", f"{name} holds a negative value")
        offsets = self.offsets
        if offsets.dtype != "int64" or offsets.shape != [k + 1]:
            raise ProtocolError("shape", f"offsets must be int64 [{k + 1}], got {offsets.dtype}{offsets.shape}")
        ends = offsets.to_numpy()
        rows = self.rewards.shape[0] if self.rewards.shape else -1
        if ends[0] != 0 or ends[-1] != rows:
            raise ProtocolError("shape", f"offsets run {ends[0]}..{ends[-1]}, the rows 0..{rows}")
        return k

    @property
    def n_rows(self) -> int:
        return self.rewards.shape[0]

    @property
    def segments(self) -> int:
        return self.env_index.shape[0]

    @property
    def n_new(self) -> int:
        return self.n_rows - int(self.n_context.to_numpy().sum())


def _check_rows(message: TrajectoryChunk | TrajectoryBulk, rows: int, obs_rows: int) -> None:
    """The per-row arrays have `rows` rows of their dtypes, the observation arrays `obs_rows`."""
    for name in ("log_probs", "rewards", "terminated", "truncated", "actions"):
        array = getattr(message, name)
        if not array.shape or array.shape[0] != rows:
            raise ProtocolError("shape", f"{name} has {array.shape}, expected {rows} rows")
    kinds = (("log_probs", "float32"), ("rewards", "float32"), ("terminated", "bool"), ("truncated", "bool"))
    for name, dtype in kinds:
        array = getattr(message, name)
        if len(array.shape) != 1 or array.dtype != dtype:
            raise ProtocolError("shape", f"{name} must be {dtype} [rows], got {array.dtype}{array.shape}")
    actions = message.actions
    if not (actions.dtype == "int64" and len(actions.shape) == 1) and not (
        actions.dtype == "float32" and len(actions.shape) == 2
    ):
        raise ProtocolError("shape", f"actions must be int64 [rows] or float32 [rows, dim], got {actions.dtype}")
    obs_shape = message.full_obs.shape
    if len(obs_shape) != 2 or obs_shape[0] != obs_rows or message.full_obs.dtype != "float32":
        raise ProtocolError("shape", f"full_obs must be float32 [{obs_rows}, dim], got {obs_shape}")
    if message.partial_obs.shape != obs_shape or message.partial_obs.dtype != "float32":
        raise ProtocolError("shape", f"partial_obs {message.partial_obs.shape} differs from full_obs {obs_shape}")
    if message.acted_partial.shape != [obs_rows] or message.acted_partial.dtype != "bool":
        raise ProtocolError("shape", f"acted_partial must be bool [{obs_rows}]")


Phase = Literal["waiting", "training", "done"]


class ActorCredit(msgspec.Struct, frozen=True):
    """MixingState.credits[actor_id]: how many samples one actor id may step (off-policy pacing).

    The actor's spent count is `accepted` plus the rows it stepped that are in no chunk below
    `seen_below` (unsent rows and chunks still in flight); it steps only while that is below `granted`.
    """

    granted: NonNegInt  # samples this actor id may have stepped over the run (cumulative; grows)
    accepted: NonNegInt  # samples of this actor id the learner has accepted (its last report)
    seen_below: NonNegInt  # 1 + the highest chunk seq of this id the learner has seen (0: none yet)

    def __post_init__(self) -> None:
        if self.accepted > self.granted:
            raise ProtocolError("schema", f"credit accepted {self.accepted} > granted {self.granted}")


CreditMap = Annotated[dict[Identifier, ActorCredit], msgspec.Meta(max_length=MAX_ACTORS)]


MAX_SCHEDULE_COUNT = 2**53  # samples and iterations in a ScheduleSpec: beyond any run, and exact as a float64
MAX_SCHEDULE_LEVELS = 1_000_000  # stairs of a step schedule (more is a linear ramp)
MAX_SCHEDULE_RATE = 700.0  # |rate| of an exponential schedule: exp(700) is finite, so p stays a number
MAX_SCHEDULE_POINTS = 1024  # (samples, p) points of a table schedule
ScheduleCount = Annotated[int, msgspec.Meta(ge=0, le=MAX_SCHEDULE_COUNT)]
ScheduleKindName = Literal["LinearSchedule", "CosineSchedule", "StepSchedule", "ExponentialSchedule",
                           "TableSchedule", "ConstantSchedule"]
SCHEDULE_PARAMETERS: dict[str, tuple[str, ...]] = {  # the fields each kind has, and no other
    "LinearSchedule": ("n_mix",), "CosineSchedule": ("n_mix",), "StepSchedule": ("n_mix", "levels"),
    "ExponentialSchedule": ("n_mix", "rate"), "TableSchedule": ("points",), "ConstantSchedule": ("value",),
}


class ScheduleSpec(msgspec.Struct, frozen=True, omit_defaults=True):
    """MixingState.schedule: the mixing schedule the scheduler holds, and the learner iteration it applies from.

    `kind` and the parameters are those of the scheduler's state file (pogrl/scheduler/schedules.py); a spec
    has exactly the parameters of its kind.
    """

    kind: ScheduleKindName
    from_iteration: ScheduleCount  # the learner iteration from which it applies (0: the run's own schedule)
    n_mix: Annotated[int, msgspec.Meta(ge=1, le=MAX_SCHEDULE_COUNT)] | None = None  # ramps: samples until p is 1
    levels: Annotated[int, msgspec.Meta(ge=1, le=MAX_SCHEDULE_LEVELS)] | None = None  # StepSchedule: stairs
    rate: Annotated[float, msgspec.Meta(ge=-MAX_SCHEDULE_RATE, le=MAX_SCHEDULE_RATE)] | None = None  # exponential:
    # curvature, non-zero
    points: Annotated[list[tuple[ScheduleCount, Probability]],
                      msgspec.Meta(min_length=1, max_length=MAX_SCHEDULE_POINTS)] | None = None  # TableSchedule:
    # (samples, p), samples strictly increasing
    value: Probability | None = None  # ConstantSchedule: p throughout

    def __post_init__(self) -> None:
        wanted = SCHEDULE_PARAMETERS[self.kind]
        present = tuple(name for name in ("n_mix", "levels", "rate", "points", "value")
                        if getattr(self, name) is not None)
        if present != wanted:
            raise ProtocolError("schema", f"{self.kind} takes {', '.join(wanted)}, got {', '.join(present) or 'none'}")
        if self.rate == 0.0:
            raise ProtocolError("schema", "an exponential schedule's rate must be non-zero")
        if self.points is not None and any(b[0] <= a[0] for a, b in itertools.pairwise(self.points)):
            raise ProtocolError("schema", "a table schedule's sample counts must be strictly increasing")


class MixingState(_Message, frozen=True, omit_defaults=True):
    """Scheduler to all: the global counters and the current mixing probability."""

    seq: NonNegInt  # increases with every broadcast of this scheduler
    global_samples: NonNegInt  # samples the learners have accepted (summed), over the whole run
    target_samples: NonNegInt  # the run's sample budget
    iteration: NonNegInt  # learner iterations (updates) completed
    policy_version: NonNegInt  # the version the learner is collecting samples for
    p_partial: Probability  # probability that a new step is acted on the partial view
    phase: Phase  # waiting for a learner, training, or done
    paused: bool  # when true actors do not step
    accepting: bool  # when false the learner is updating and new samples would be stale
    credits: CreditMap | None = None  # off-policy: per live actor id, what it may step; None: no credit
    # pacing (on-policy runs, or before the learner's first report); an actor missing from the map waits
    schedule: ScheduleSpec | None = None  # the newest schedule the scheduler holds (a learner adopts it at its
    # iteration from_iteration); None: a scheduler older than minor 7


class PolicySpec(msgspec.Struct, frozen=True, omit_defaults=True):
    """What an actor needs to rebuild the policy network from its tensors."""

    kind: Literal["categorical", "gaussian", "squashed_gaussian"]  # squashed_gaussian: tanh, state-dependent std (SAC)
    input_dim: Annotated[int, msgspec.Meta(ge=1)]
    action_dim: Annotated[int, msgspec.Meta(ge=1)]  # number of actions, or action dimensions
    hidden: list[Annotated[int, msgspec.Meta(ge=1)]]
    activation: Literal["tanh", "relu"]
    lstm_hidden: NonNegInt = 0  # > 0: a recurrent policy (LSTM of this size over the newest frame)
    obs_norm: bool = False  # the network standardises its input: clip((x - obs_mean) / obs_std, -5, 5)
    critic_full: bool = False  # recurrent: the critic's LSTM reads full-view frames (an asymmetric critic)


class PolicyWeights(_Message, frozen=True, omit_defaults=True):
    """Learner to actors: the acting policy. Also served by a queryable for late joiners.

    Actors take weights newer by (epoch, version): a newer epoch whatever its version, else a newer version.
    """

    version: NonNegInt  # increases by one with every update
    iteration: NonNegInt
    spec: PolicySpec
    tensors: dict[str, NDArray]  # torch state_dict of the policy network, by parameter name
    epoch: NonNegInt = 0  # the learner's incarnation: 0 for a fresh run, one more at each resume from a
    # checkpoint (whose version may be older than the one actors hold)
    minor: NonNegInt = 0  # the protocol minor the publishing learner speaks (0: older than 8); from 8 on it
    # takes TrajectoryBulk on the chunk channel


class ActorAccepted(msgspec.Struct, frozen=True):
    """SampleReport.actors[actor_id]: what the learner has taken from one actor id."""

    accepted: NonNegInt  # samples of this actor id accepted over the run
    seen_below: NonNegInt  # 1 + the highest chunk seq of this id the learner has seen (0: none yet)


ActorMap = Annotated[dict[Identifier, ActorAccepted], msgspec.Meta(max_length=MAX_ACTORS)]


class SampleReport(_Message, frozen=True, omit_defaults=True):
    """Learner to scheduler (and anyone listening): what the learner accepted."""

    learner_id: Identifier
    accepted_samples: NonNegInt  # cumulative over the run
    iteration: NonNegInt
    policy_version: NonNegInt  # the version now being collected
    accepting: bool
    done: bool  # the learner has finished the run
    episodes: NonNegInt  # completed training episodes seen
    return_last40: float | None  # mean return of the last 40 completed episodes
    dropped: dict[str, NonNegInt]  # rejected chunks by reason
    duplicates: NonNegInt
    sample_limit: NonNegInt | None = None  # off-policy: the accepted count the update-to-data rule allows
    # now (never above the budget); the scheduler grants credits up to it. None: no credit pacing
    actors: ActorMap = {}  # off-policy: per actor id, its accepted samples and the chunks seen
    iteration_start_samples: NonNegInt | None = None  # on-policy: accepted_samples when the batch of the
    # current iteration began (p_partial is one value per batch, taken at that count). None: not said
    epoch: NonNegInt = 0  # the learner's incarnation, as in PolicyWeights.epoch: a report of a newer epoch
    # is the truth even when its counts are behind (a learner resumed from an older checkpoint)

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_finite("return_last40", self.return_last40)
        by_actor = sum(entry.accepted for entry in self.actors.values())
        if by_actor > self.accepted_samples:
            raise ProtocolError("schema", f"actors accepted {by_actor} > accepted_samples {self.accepted_samples}")
        start = self.iteration_start_samples
        if start is not None and start > self.accepted_samples:
            raise ProtocolError("schema", f"iteration_start_samples {start} > accepted_samples {self.accepted_samples}")


CommandName = Literal["pause", "resume", "checkpoint", "stop", "set_schedule"]


class Command(_Message, frozen=True):
    """Operator to services."""

    command: CommandName
    args: dict[str, str | int | float | bool] = {}
    issued_by: str = ""

    def __post_init__(self) -> None:
        super().__post_init__()
        for name, value in self.args.items():
            if isinstance(value, float):
                _check_finite(f"args.{name}", value)


Role = Literal["router", "scheduler", "learner", "actor", "api", "launcher"]


class Stats(_Message, frozen=True):
    """Every process, periodically: who it is and what it has done."""

    role: Role
    process_id: Identifier
    host: str
    pid: NonNegInt
    time: float  # seconds since the epoch
    policy_version: NonNegInt
    steps: NonNegInt  # environment steps (actors) or updates (learner)
    counters: dict[str, float] = {}

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_finite("time", self.time)
        for name, value in self.counters.items():
            _check_finite(f"counters.{name}", value)


class LearnerMetrics(_Message, frozen=True):
    """Learner to the API (and anyone listening): one record per learner iteration."""

    learner_id: Identifier
    iteration: NonNegInt  # the iteration the record closes (1 for the first update)
    time: float  # seconds since the epoch when the iteration ended
    record: dict[str, float | None]  # the metrics.jsonl record: name -> value, None where undefined yet

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_finite("time", self.time)
        for name, value in self.record.items():
            _check_finite(f"record.{name}", value)


ChunkMessage = TrajectoryChunk | TrajectoryBulk  # what the chunk channel carries (a bulk: minor 8 on)
Message = (TrajectoryChunk | TrajectoryBulk | MixingState | PolicyWeights | SampleReport | Command | Stats
           | LearnerMetrics)
