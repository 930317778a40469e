"""Policy lag: how many versions behind the learner's policy the accepted samples were acted.

A chunk carries the version of the weights that chose its actions; its lag is the learner's current
version minus that. The learner drops chunks over `max_policy_lag` (reason `policy_lag`) and reports,
per iteration, the sample-weighted mean and the maximum lag of what it accepted.
"""

from __future__ import annotations

from dataclasses import dataclass

from pogrl.proto import ProtocolError


def check_policy_lag(learner_version: int, chunk_version: int, max_lag: int | None) -> int:
    """The chunk's lag; raises ProtocolError 'policy_lag' when it is over `max_lag` (None: no limit)
    or negative (a version this learner never published)."""
    lag = learner_version - chunk_version
    if lag < 0 or (max_lag is not None and lag > max_lag):
        limit = "no limit" if max_lag is None else f"max_policy_lag {max_lag}"
        raise ProtocolError(
            "policy_lag", f"chunk of version {chunk_version}, learner at {learner_version} ({limit})"
        )
    return lag


@dataclass
class LagWindow:
    """Lag of the samples accepted since the last `take` (one learner iteration)."""

    samples: int = 0
    total: int = 0  # sum over samples of their lag
    max: int = 0

    def add(self, lag: int, samples: int) -> None:
        self.samples += samples
        self.total += lag * samples
        self.max = max(self.max, lag)

    def take(self) -> tuple[float | None, int | None]:
        """(mean, max) lag of the window, None when it accepted nothing; starts a new window."""
        result = (self.total / self.samples, self.max) if self.samples else (None, None)
        self.samples = self.total = self.max = 0
        return result
