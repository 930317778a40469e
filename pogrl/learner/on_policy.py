"""The on-policy learner core: ingest chunks, update when the batch is full, publish weights."""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from pogrl.actor.history import HistoryLayout
from pogrl.learner.base import OnPolicyAlgorithm, SequenceAlgorithm
from pogrl.learner.episodes import EpisodeTracker
from pogrl.learner.networks import tensors_from_module
from pogrl.learner.rollout import assemble
from pogrl.learner.views import View, relabel_flags
from pogrl.proto import PROTOCOL_MAJOR, PolicyWeights, ProtocolError, SampleReport, TrajectoryChunk


@dataclass
class Counters:
    accepted_samples: int = 0
    iteration: int = 0
    policy_version: int = 0
    duplicates: int = 0
    dropped: Counter[str] = field(default_factory=Counter)


class OnPolicyLearner:
    """An on-policy algorithm on batches of chunks of the current policy version; no bus."""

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
    ) -> None:
        self.run_id = run_id
        self.learner_id = learner_id
        self.layout = layout
        self.algorithm = algorithm
        self.view = view
        self.target_samples = target_samples
        self.generator = torch.Generator().manual_seed(seed)
        self._rng = np.random.default_rng(seed)
        self.counters = Counters()
        self.episodes = EpisodeTracker(discount=discount if discount is not None else 1.0)
        self.reports_discounted = discount is not None
        self._seen: dict[str, set[int]] = {}
        self._batch: list[TrajectoryChunk] = []
        self._batch_samples = 0

    @property
    def done(self) -> bool:
        return self.counters.accepted_samples >= self.target_samples and not self._batch

    @property
    def batch_samples(self) -> int:
        return self._batch_samples

    @property
    def batch_full(self) -> bool:
        return self._batch_samples >= self.algorithm.batch_steps

    @property
    def accepting(self) -> bool:
        return not self.batch_full and self.counters.accepted_samples < self.target_samples

    def ingest(self, chunk: TrajectoryChunk) -> None:
        """Take a decoded chunk; raises ProtocolError (duplicate, stale) when it is not trained on.

        Episode returns count every chunk seen once, stale or not: the episode happened.
        """
        seen = self._seen.setdefault(chunk.actor_id, set())
        if chunk.seq in seen:
            self.counters.duplicates += 1
            raise ProtocolError("duplicate", f"chunk {chunk.actor_id}/{chunk.seq} already ingested")
        seen.add(chunk.seq)
        self.episodes.add(chunk)
        if chunk.policy_version != self.counters.policy_version or not self.accepting:
            self.counters.dropped["stale"] += 1
            raise ProtocolError(
                "stale", f"chunk of version {chunk.policy_version}, learner at {self.counters.policy_version}"
            )
        self._batch.append(chunk)
        self._batch_samples += chunk.n_new
        self.counters.accepted_samples += chunk.n_new

    def reject(self, reason: str) -> None:
        """Count a message the service could not decode."""
        self.counters.dropped[reason] += 1

    def update(self, relabel_p: float | None = None) -> dict[str, float | None]:
        """One update on the collected batch; the policy version moves on by one.

        relabel_p: make exactly this share of the batch's samples partial first (the paper's
        Algorithm 1; the actors then act on full views).
        """
        started = time.perf_counter()
        algo = self.algorithm
        flags = None if relabel_p is None else relabel_flags(self._batch, relabel_p, self._rng)
        batch: Any
        if isinstance(algo, SequenceAlgorithm):
            batch = algo.make_batch(self._batch, self.layout, self.view, flags)
        else:
            batch = assemble(self._batch, self.layout, self.view, algo.values, algo.gamma, algo.gae_lambda, flags)
        diagnostics = algo.update(batch, self.generator)
        self._batch, self._batch_samples = [], 0
        self.counters.iteration += 1
        self.counters.policy_version += 1
        metrics: dict[str, float | None] = dict(diagnostics)
        metrics.update(
            {
                "iteration": self.counters.iteration,
                "policy_version": self.counters.policy_version,
                "global_samples": self.counters.accepted_samples,
                "batch_samples": batch.size,
                "mix/partial_fraction": float(batch.partial.float().mean()),
                "episodes": self.episodes.completed,
                "return_last40": _nan_to_none(self.episodes.mean_return()),
                "discounted_return_last40": _nan_to_none(self.episodes.mean_discounted_return()),
                "time/update_s": time.perf_counter() - started,
                "dropped/stale": self.counters.dropped["stale"],
                "duplicates": self.counters.duplicates,
            }
        )
        for view, value in self.episodes.mean_return_by_view().items():
            metrics[f"return_last40/{view}"] = value
        return metrics

    def state_dict(self) -> dict[str, Any]:
        """Everything a resumed learner needs; the batch in progress is not kept (its samples are
        not counted as accepted either, so the global counter stays exact)."""
        counters = self.counters
        return {
            "algorithm": self.algorithm.state_dict(),
            "counters": {
                "accepted_samples": counters.accepted_samples - self._batch_samples,
                "iteration": counters.iteration,
                "policy_version": counters.policy_version,
                "duplicates": counters.duplicates,
                "dropped": dict(counters.dropped),
            },
            "episodes": {"window": list(self.episodes.window), "completed": self.episodes.completed},
            "seen": {actor: sorted(seqs) for actor, seqs in self._seen.items()},
            "rng": {"torch": self.generator.get_state(), "numpy": self._rng.bit_generator.state,
                    "torch_global": torch.get_rng_state()},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.algorithm.load_state_dict(state["algorithm"])
        c = state["counters"]
        self.counters = Counters(c["accepted_samples"], c["iteration"], c["policy_version"], c["duplicates"],
                                 Counter(c["dropped"]))
        self.episodes.window.clear()
        self.episodes.window.extend(state["episodes"]["window"])
        self.episodes.completed = state["episodes"]["completed"]
        self._seen = {actor: set(seqs) for actor, seqs in state["seen"].items()}
        self.generator.set_state(state["rng"]["torch"])
        self._rng.bit_generator.state = state["rng"]["numpy"]
        torch.set_rng_state(state["rng"]["torch_global"])
        self._batch, self._batch_samples = [], 0

    def weights(self) -> PolicyWeights:
        return PolicyWeights(
            v=PROTOCOL_MAJOR,
            run_id=self.run_id,
            version=self.counters.policy_version,
            iteration=self.counters.iteration,
            spec=self.algorithm.policy.spec,
            tensors=tensors_from_module(self.algorithm.policy),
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
        )


def _nan_to_none(value: float | None) -> float | None:
    return None if value is None or not np.isfinite(value) else value
