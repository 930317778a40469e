"""The on-policy learner core: collect a batch of the current policy version, then update."""

from __future__ import annotations

import time
from collections import Counter
from typing import Any

import msgspec
import numpy as np
from torch import nn

from pogrl.core import Schedule
from pogrl.learner.actor_ledger import ActorLedger
from pogrl.learner.base import OnPolicyAlgorithm, SequenceAlgorithm
from pogrl.learner.core import Counters, LearnerCore
from pogrl.learner.rollout import assemble
from pogrl.learner.staleness import version_lag_metrics
from pogrl.learner.views import View, relabel_flags
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec, SampleReport, TrajectoryBulk, TrajectoryChunk
from pogrl.proto.bulk import split

__all__ = ["Counters", "OnPolicyLearner"]


class OnPolicyLearner(LearnerCore):
    """An on-policy algorithm on batches of chunks of the current policy version; no bus.

    `max_policy_lag` 0 (the default) trains every batch on samples of one version only; above 0, a
    batch also takes samples of up to that many versions back. PPO's ratio uses the log-probabilities
    of the policy that acted them (and clips it); TRPO and COPOS take the current policy as the
    acting one, so the run config keeps them at 0.

    Pacing: each report says where the batch in progress ends (`sample_limit`) and what each actor id
    delivered (`actors`); the scheduler grants the actors credits within it, so together they step
    only what the batch still needs (docs/scaling.md).
    """

    def __init__(
        self,
        run_id: str,
        learner_id: str,
        layout: HistoryLayout,
        algorithm: OnPolicyAlgorithm | SequenceAlgorithm,
        target_samples: int,
        seed: int,
        discount: float | None = None,
        view: View = "acted",
        max_policy_lag: int = 0,
        relabel: bool = False,
        step_rows: int = 1,
    ) -> None:
        """`relabel`: before each update make the batch's share of partial samples exactly the schedule's at
        the count where the batch began (the paper's Algorithm 1; the actors then act on full views).
        `step_rows`: the samples of one actor step (its environments); a batch is `batch_steps` rounded up to
        whole steps, so the actors' credits fill it exactly and no step is cut short by a full batch."""
        if step_rows < 1:
            raise ValueError(f"step_rows must be at least 1, got {step_rows}")
        super().__init__(run_id, learner_id, layout, target_samples, seed, discount, max_policy_lag)
        self.relabel = relabel
        self.algorithm = algorithm
        self.batch_target = step_rows * -(-algorithm.batch_steps // step_rows)
        self.view = view
        self._batch: list[TrajectoryChunk | TrajectoryBulk] = []  # bulks are split into chunks at the update
        self._batch_samples = 0
        self.actors = ActorLedger()

    def policy_module(self) -> tuple[nn.Module, PolicySpec]:
        return self.algorithm.policy, self.algorithm.policy.spec

    @property
    def done(self) -> bool:
        return self.counters.accepted_samples >= self.target_samples and not self._batch

    pauses_to_update = True

    @property
    def unsaved_samples(self) -> int:
        return self.batch_samples

    @property
    def batch_samples(self) -> int:
        return self._batch_samples

    @property
    def batch_full(self) -> bool:
        return self._batch_samples >= self.batch_target

    @property
    def accepting(self) -> bool:
        return not self.batch_full and self.counters.accepted_samples < self.target_samples

    @property
    def pacing_limit(self) -> int:
        """The accepted count at which the batch in progress is full, at most the budget."""
        batch_start = self.counters.accepted_samples - self._batch_samples
        return min(batch_start + self.batch_target, self.target_samples)

    def report(self) -> SampleReport:
        return msgspec.structs.replace(super().report(), sample_limit=self.pacing_limit, actors=self.actors.entries())

    def ingest(self, chunk: TrajectoryChunk | TrajectoryBulk) -> None:
        """Take a decoded chunk or bulk (a bulk is taken or dropped whole); raises ProtocolError (duplicate,
        policy_lag, not_accepting) when it is not trained on.

        A chunk that arrives once the budget is spent was stepped after the run's last sample: it is
        dropped before its episodes are counted, so how many of them reach the learner before the last
        update (a race) cannot change the run's final returns.
        """
        self.actors.saw(chunk.actor_id, chunk.seq)  # delivered, used or not: the actor's credit is free again
        if self.counters.accepted_samples >= self.target_samples:
            raise self.drop("not_accepting", f"chunk {chunk.actor_id}/{chunk.seq} arrived with the budget spent",
                            chunk.n_new)
        self.admit(chunk)
        lag = self.check_lag(chunk)
        if not self.accepting:
            raise self.drop("not_accepting", f"chunk {chunk.actor_id}/{chunk.seq} arrived with the batch full "
                                             "or the budget spent", chunk.n_new)
        self._batch.append(chunk)
        self._batch_samples += chunk.n_new
        self.accept(chunk, lag)
        self.actors.accept(chunk.actor_id, chunk.n_new)

    @property
    def update_due(self) -> bool:
        return not self.accepting and not self.done

    @property
    def has_work(self) -> bool:
        return self.update_due

    def work(self, schedule: Schedule) -> dict[str, float | None] | None:
        """The update, when the batch is full (or the budget reached); None otherwise."""
        if not self.update_due:
            return None
        batch_start = self.counters.accepted_samples - self.batch_samples
        return self.update(schedule.p_partial(batch_start) if self.relabel else None)

    def update(self, relabel_p: float | None = None) -> dict[str, float | None]:
        """One update on the collected batch; the policy version moves on by one.

        relabel_p: make exactly this share of the batch's samples partial first (the paper's
        Algorithm 1; the actors then act on full views).
        """
        started = time.perf_counter()
        algo = self.algorithm
        chunks = [c for m in self._batch for c in (split(m) if isinstance(m, TrajectoryBulk) else [m])]
        flags = None if relabel_p is None else relabel_flags(chunks, relabel_p, self._rng)
        batch: Any
        if isinstance(algo, SequenceAlgorithm):
            batch = algo.make_batch(chunks, self.layout, self.view, flags)
        else:
            batch = assemble(chunks, self.layout, self.view, algo.values, algo.gamma, algo.gae_lambda, flags,
                             algo.critic_view)
        lags = np.repeat([self.counters.policy_version - c.policy_version for c in chunks], [c.n_new for c in chunks])
        diagnostics = algo.update(batch, self.generator)
        self._batch, self._batch_samples = [], 0
        self.counters.iteration += 1
        self.counters.policy_version += 1
        metrics: dict[str, float | None] = dict(diagnostics)
        metrics.update(self.common_metrics())
        metrics.update(version_lag_metrics(lags))
        metrics["batch_samples"] = batch.size
        metrics["mix/partial_fraction"] = float(batch.partial.float().mean())
        metrics["time/update_s"] = time.perf_counter() - started
        return metrics

    def iteration_start_samples(self) -> int | None:
        return self.counters.accepted_samples - self._batch_samples

    def state_dict(self) -> dict[str, Any]:
        """Everything a resumed learner needs; the batch in progress is not kept (its samples are
        not counted as accepted either, so the global counter stays exact)."""
        in_batch = Counter[str]()
        for chunk in self._batch:
            in_batch[chunk.actor_id] += chunk.n_new
        accepted = {a: n - in_batch[a] for a, n in self.actors.accepted.items()}
        return {"algorithm": self.algorithm.state_dict(), **self.ledger_state(uncounted=self._batch_samples),
                "actors": {"accepted": accepted}}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.algorithm.load_state_dict(state["algorithm"])
        self.load_ledger_state(state)
        self._batch, self._batch_samples = [], 0
        self.actors.load_state_dict(state.get("actors"), {actor: seen.below for actor, seen in self._seen.items()})
