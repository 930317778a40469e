"""The off-policy learner core: every admitted chunk goes into the replay; the agent's updates keep pace."""

from __future__ import annotations

import time
from typing import Any

import msgspec
from torch import nn

from pogrl.core import Schedule
from pogrl.learner.actor_ledger import ActorLedger
from pogrl.learner.base import OffPolicyAgent
from pogrl.learner.core import LearnerCore
from pogrl.learner.replay import ReplayBuffer
from pogrl.learner.staleness import PolicyLag
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec, SampleReport, TrajectoryBulk, TrajectoryChunk

UPDATES_PER_WORK = 4  # gradient steps per call of `work`: the service drains its inbox and reports between


class OffPolicyLearner(LearnerCore):
    """An off-policy agent (SAC) on a rolling replay; a policy version (and a metrics record) every
    `iteration_updates` updates.

    Pacing: `accepting` turns false while the actors are more than `max_ahead_steps` environment
    steps ahead of the updates they call for, so adding actors never changes the update-to-data ratio.
    Each report also says up to which count that holds (`sample_limit`) and what each actor id
    delivered (`actors`): the scheduler grants the actors credits within it (docs/scaling.md).
    """

    def __init__(
        self,
        run_id: str,
        learner_id: str,
        layout: HistoryLayout,
        algorithm: OffPolicyAgent,
        target_samples: int,
        seed: int,
        discount: float | None = None,
        iteration_updates: int = 1000,
        max_ahead_steps: int = 1000,
        max_policy_lag: int | None = None,
    ) -> None:
        super().__init__(run_id, learner_id, layout, target_samples, seed, discount, max_policy_lag)
        self.algorithm = algorithm
        self.replay: ReplayBuffer = ReplayBuffer(layout, algorithm.config.buffer_size)
        self.iteration_updates = iteration_updates
        self.max_ahead_steps = max_ahead_steps
        self._iteration_started = time.perf_counter()
        self._last: dict[str, float] = {}
        self.actors = ActorLedger()
        self.train_lag = PolicyLag(iteration_updates)

    def policy_module(self) -> tuple[nn.Module, PolicySpec]:
        return self.algorithm.policy, self.algorithm.spec

    def _steps_ahead(self, samples: int | None = None) -> float:
        """Environment steps taken beyond what the updates run so far have consumed (at `samples`
        accepted; default: the count now)."""
        samples = self.counters.accepted_samples if samples is None else samples
        return self.algorithm.updates_due(samples) / self.algorithm.config.updates_per_step

    @property
    def accepting(self) -> bool:
        return self.counters.accepted_samples < self.target_samples and self._steps_ahead() <= self.max_ahead_steps

    @property
    def pacing_limit(self) -> int:
        """The largest accepted count at which the data is at most `max_ahead_steps` ahead of the updates
        run so far, capped at the budget: `learning_starts + max_ahead_steps + num_updates /
        updates_per_step`, rounded as `updates_due` rounds (the estimate is corrected against it)."""
        config, updates = self.algorithm.config, self.algorithm.num_updates
        limit = config.learning_starts + self.max_ahead_steps + int(updates / config.updates_per_step)
        while self._steps_ahead(limit + 1) <= self.max_ahead_steps:
            limit += 1
        while limit > 0 and self._steps_ahead(limit) > self.max_ahead_steps:
            limit -= 1
        return min(limit, self.target_samples)

    @property
    def done(self) -> bool:
        return self.counters.accepted_samples >= self.target_samples and self.algorithm.updates_due(
            self.counters.accepted_samples) == 0

    @property
    def has_work(self) -> bool:
        """Updates are due and the replay can serve a batch (after a resume it refills first)."""
        return (self.algorithm.updates_due(self.counters.accepted_samples) > 0
                and len(self.replay) >= self.algorithm.config.batch_size)

    def ingest(self, chunk: TrajectoryChunk | TrajectoryBulk) -> None:
        """Every chunk seen once enters the replay, whatever policy version acted it, unless it is over
        `max_policy_lag` (None, the default: no limit). Chunks in flight when pacing stops the actors
        are still taken: they were stepped, and the updates they call for run before `done`."""
        self.admit(chunk)
        self.actors.saw(chunk.actor_id, chunk.seq)
        lag = self.check_lag(chunk)
        if isinstance(chunk, TrajectoryBulk):
            self.replay.add_bulk(chunk)
        else:
            self.replay.add_chunk(chunk)
        self.accept(chunk, lag)
        self.actors.accept(chunk.actor_id, chunk.n_new)

    def report(self) -> SampleReport:
        return msgspec.structs.replace(super().report(), sample_limit=self.pacing_limit, actors=self.actors.entries())

    def work(self, schedule: Schedule) -> dict[str, float | None] | None:
        """Up to UPDATES_PER_WORK due updates, each batch's views redrawn with the schedule's share at the
        accepted count now; the metrics when an iteration's updates are complete."""
        if len(self.replay) < self.algorithm.config.batch_size:
            return None
        p_partial = schedule.p_partial(self.counters.accepted_samples)
        due = min(self.algorithm.updates_due(self.counters.accepted_samples), UPDATES_PER_WORK)
        for _ in range(due):
            batch = self.algorithm.sample(self.replay, self._rng, p_partial)
            self.train_lag.observe(self.replay.sampled_versions, self.counters.policy_version,
                                   self.algorithm.num_updates)
            self._last = self.algorithm.update(batch)
            if self.algorithm.num_updates % self.iteration_updates == 0:
                return self._close_iteration(p_partial)
        if self.done and self.algorithm.num_updates > self.counters.iteration * self.iteration_updates:
            return self._close_iteration(p_partial)  # the last, shorter iteration
        return None

    def _close_iteration(self, p_partial: float) -> dict[str, float | None]:
        self.counters.iteration += 1
        self.counters.policy_version += 1
        self.train_lag.publish(self.counters.policy_version, self.algorithm.num_updates)
        metrics: dict[str, float | None] = dict(self._last)
        metrics.update(self.train_lag.metrics())
        metrics.update(self.common_metrics())
        now = time.perf_counter()
        metrics["updates"] = self.algorithm.num_updates
        metrics["replay/transitions"] = len(self.replay)
        metrics["mix/sample_p_partial"] = p_partial
        metrics["time/iteration_s"] = now - self._iteration_started
        metrics["updates_per_s"] = self.iteration_updates / max(now - self._iteration_started, 1e-9)
        self._iteration_started = now
        return metrics

    def state_dict(self) -> dict[str, Any]:
        """Networks, optimiser, temperature and counters; the replay is not kept (it refills on resume)."""
        return {"algorithm": self.algorithm.state_dict(), **self.ledger_state(), "actors": self.actors.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.algorithm.load_state_dict(state["algorithm"])
        self.load_ledger_state(state)
        self.train_lag.publish(self.counters.policy_version, self.algorithm.num_updates)
        self.actors.load_state_dict(state.get("actors"), {actor: seen.below for actor, seen in self._seen.items()})

