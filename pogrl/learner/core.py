"""What every learner core shares: exactly-once chunk accounting, episode returns, weights, reports."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import Counter
from dataclasses import astuple, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from torch import nn

from pogrl.core import Schedule
from pogrl.learner.episodes import Episode, EpisodeTracker
from pogrl.learner.lag import LagWindow, check_policy_lag
from pogrl.learner.seen import SeenSeqs
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import tensors_from_module
from pogrl.proto import (
    PROTOCOL_MAJOR,
    PROTOCOL_MINOR,
    PolicySpec,
    PolicyWeights,
    ProtocolError,
    RejectReason,
    SampleReport,
    TrajectoryBulk,
    TrajectoryChunk,
)

if TYPE_CHECKING:
    from pogrl.learner.replay import ReplayBuffer

DROP_REASONS = ("policy_lag", "not_accepting")  # the learner's own drops, always in the metrics record


@dataclass
class Counters:
    accepted_samples: int = 0
    iteration: int = 0
    policy_version: int = 0
    duplicates: int = 0
    dropped: Counter[str] = field(default_factory=Counter)  # chunks not used, by reason
    dropped_samples: Counter[str] = field(default_factory=Counter)  # their new samples (stepped, never trained on)


class LearnerCore(ABC):
    """The ledger of a learner; subclasses decide what to do with admitted chunks and when to update.

    `accepting`, `done`, `work`, `state_dict` and `load_state_dict` come from the subclass. A chunk's
    way in: `admit` (duplicates), `check_lag` (over `max_policy_lag`, None for no limit), then the
    subclass's own rule, then `accept` (the count). Every drop is counted under its reason.
    """

    def __init__(
        self, run_id: str, learner_id: str, layout: HistoryLayout, target_samples: int, seed: int,
        discount: float | None, max_policy_lag: int | None = None,
    ) -> None:
        self.run_id = run_id
        self.learner_id = learner_id
        self.layout = layout
        self.target_samples = target_samples
        self.generator = torch.Generator().manual_seed(seed)
        self._rng = np.random.default_rng(seed)
        self.counters = Counters()
        self.episodes = EpisodeTracker(discount=discount if discount is not None else 1.0)
        self.reports_discounted = discount is not None
        self._seen: dict[str, SeenSeqs] = {}
        self.max_policy_lag = max_policy_lag
        self.lag = LagWindow()
        self.epoch = 0  # the incarnation: 0 for a fresh run, one more each time it starts from a checkpoint

    @property
    @abstractmethod
    def accepting(self) -> bool:
        """Whether new samples are wanted now (the scheduler relays it to the actors)."""

    @property
    @abstractmethod
    def done(self) -> bool:
        """The budget is spent and every update it calls for has run."""

    replay: ReplayBuffer | None = None  # off-policy: the rolling replay, checkpointed beside the state
    pauses_to_update: bool = False  # on-policy: actors stop while a batch trains (report before the work)

    @property
    def unsaved_samples(self) -> int:
        """Accepted samples a checkpoint now would not hold (an on-policy batch in progress)."""
        return 0

    @property
    def pacing_limit(self) -> int | None:
        """Off-policy: the accepted count up to which actors may be granted credits; None: no credits."""
        return None

    @abstractmethod
    def policy_module(self) -> tuple[nn.Module, PolicySpec]:
        """The acting policy and its spec, as published to actors."""

    @property
    @abstractmethod
    def has_work(self) -> bool:
        """Training is due now (the service then works before waiting for more messages)."""

    @abstractmethod
    def ingest(self, chunk: TrajectoryChunk | TrajectoryBulk) -> None:
        """Take a decoded chunk or bulk (counted as one unit, by its seq); raise ProtocolError when it is not used."""

    @abstractmethod
    def work(self, schedule: Schedule) -> dict[str, float | None] | None:
        """Do the training that is due, with the views mixed as `schedule` says at this learner's counts;
        an iteration's metrics when one completed, else None."""

    @abstractmethod
    def state_dict(self) -> dict[str, Any]: ...

    @abstractmethod
    def load_state_dict(self, state: dict[str, Any]) -> None: ...

    def admit(self, chunk: TrajectoryChunk | TrajectoryBulk) -> None:
        """Count a chunk once (raises ProtocolError 'duplicate' for a repeat) and its episode's return.

        Episode returns count every chunk seen once, trained on or not: the episode happened.
        """
        if not self._seen.setdefault(chunk.actor_id, SeenSeqs()).add(chunk.seq):
            self.counters.duplicates += 1
            raise ProtocolError("duplicate", f"chunk {chunk.actor_id}/{chunk.seq} already ingested")
        if isinstance(chunk, TrajectoryBulk):
            self.episodes.add_bulk(chunk)
        else:
            self.episodes.add(chunk)

    def check_lag(self, chunk: TrajectoryChunk | TrajectoryBulk) -> int:
        """The chunk's policy lag; raises (and counts) ProtocolError 'policy_lag' when it is over the limit."""
        try:
            return check_policy_lag(self.counters.policy_version, chunk.policy_version, self.max_policy_lag)
        except ProtocolError:
            self.counters.dropped["policy_lag"] += 1
            self.counters.dropped_samples["policy_lag"] += chunk.n_new
            raise

    def drop(self, reason: RejectReason, detail: str, samples: int = 0) -> ProtocolError:
        """Count a chunk the learner will not use (`samples`: its new samples); the error to raise."""
        self.counters.dropped[reason] += 1
        self.counters.dropped_samples[reason] += samples
        return ProtocolError(reason, detail)

    def accept(self, chunk: TrajectoryChunk | TrajectoryBulk, lag: int) -> None:
        """Count a chunk's new samples as accepted (the global counter) and their lag."""
        self.counters.accepted_samples += chunk.n_new
        self.lag.add(lag, chunk.n_new)

    def reject(self, reason: str) -> None:
        """Count a message the service could not decode."""
        self.counters.dropped[reason] += 1

    def common_metrics(self) -> dict[str, float | None]:
        """The record every iteration shares; it closes the iteration's policy-lag window."""
        lag_mean, lag_max = self.lag.take()
        metrics: dict[str, float | None] = {
            "iteration": self.counters.iteration,
            "policy_version": self.counters.policy_version,
            "global_samples": self.counters.accepted_samples,
            "episodes": self.episodes.completed,
            "episodes_incomplete": self.episodes.incomplete,  # ended with a step never seen: not in the returns
            "return_last40": _finite_or_none(self.episodes.mean_return()),
            "discounted_return_last40": _finite_or_none(self.episodes.mean_discounted_return()),
            "policy_lag/mean": lag_mean,  # versions behind, over the samples accepted this iteration
            "policy_lag/max": lag_max,
            "duplicates": self.counters.duplicates,
        }
        for reason in sorted({*DROP_REASONS, *self.counters.dropped}):
            metrics[f"dropped/{reason}"] = self.counters.dropped[reason]
        for view, value in self.episodes.mean_return_by_view().items():
            metrics[f"return_last40/{view}"] = value
        return metrics

    def ledger_state(self, uncounted: int = 0) -> dict[str, Any]:
        """Counters, episodes, seen chunks and RNG states; `uncounted` samples are left out of the count."""
        counters = self.counters
        return {
            "counters": {
                "accepted_samples": counters.accepted_samples - uncounted,
                "iteration": counters.iteration,
                "policy_version": counters.policy_version,
                "duplicates": counters.duplicates,
                "dropped": dict(counters.dropped),
                "dropped_samples": dict(counters.dropped_samples),
            },
            "episodes": {"window": [astuple(e) for e in self.episodes.window], "completed": self.episodes.completed,
                         "incomplete": self.episodes.incomplete},
            "seen": {actor: seen.state() for actor, seen in self._seen.items()},
            "epoch": self.epoch,
            "rng": {"torch": self.generator.get_state(), "numpy": self._rng.bit_generator.state,
                    "torch_global": torch.get_rng_state()},
        }

    def load_ledger_state(self, state: dict[str, Any]) -> None:
        """Restore `ledger_state`; the learner starting from it is the next epoch (a checkpoint without one: 1)."""
        self.epoch = int(state.get("epoch", 0)) + 1
        c = state["counters"]
        self.counters = Counters(c["accepted_samples"], c["iteration"], c["policy_version"], c["duplicates"],
                                 Counter(c["dropped"]), Counter(c.get("dropped_samples", {})))
        self.episodes.window.clear()
        self.episodes.window.extend(Episode(*e) for e in state["episodes"]["window"])
        self.episodes.completed = state["episodes"]["completed"]
        self.episodes.incomplete = state["episodes"].get("incomplete", 0)
        self._seen = {actor: SeenSeqs.from_state(seen) for actor, seen in state["seen"].items()}
        self.generator.set_state(state["rng"]["torch"])
        self._rng.bit_generator.state = state["rng"]["numpy"]
        torch.set_rng_state(state["rng"]["torch_global"])

    def weights(self) -> PolicyWeights:
        module, spec = self.policy_module()
        return PolicyWeights(
            v=PROTOCOL_MAJOR,
            run_id=self.run_id,
            version=self.counters.policy_version,
            iteration=self.counters.iteration,
            spec=spec,
            tensors=tensors_from_module(module),
            epoch=self.epoch,
            minor=PROTOCOL_MINOR,
        )

    def report(self) -> SampleReport:
        return SampleReport(
            v=PROTOCOL_MAJOR,
            run_id=self.run_id,
            learner_id=self.learner_id,
            accepted_samples=self.counters.accepted_samples,
            iteration=self.counters.iteration,
            policy_version=self.counters.policy_version,
            accepting=self.accepting,
            done=self.done,
            episodes=self.episodes.completed,
            return_last40=self.episodes.mean_return(),
            dropped=dict(self.counters.dropped),
            duplicates=self.counters.duplicates,
            iteration_start_samples=self.iteration_start_samples(),
        )

    def iteration_start_samples(self) -> int | None:
        """The accepted count where the current iteration's batch began; None where the learner has no batches."""
        return None


def _finite_or_none(value: float | None) -> float | None:
    return None if value is None or not np.isfinite(value) else value
