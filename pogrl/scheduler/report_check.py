"""Which learner reports can be true of this run: the counters a learner can have reached, and when it is done."""

from __future__ import annotations

from dataclasses import dataclass

from pogrl.proto import MixingState, ProtocolError, SampleReport


@dataclass(frozen=True)
class ReportBounds:
    """A learner takes chunks only while its count is below the budget, so it ends at most one round of
    chunks past it: `slack` is that round (every actor's environments, one chunk each)."""

    target_samples: int
    slack: int
    learners: int = 1  # a learner group: each rank reports its own count, of its share of the budget

    @property
    def rank_target(self) -> int:
        return self.target_samples // self.learners

    @property
    def most_samples(self) -> int:
        return self.target_samples + self.slack

    def check(self, report: SampleReport) -> None:
        """Raise ProtocolError 'counter' for a report no learner of this run can send."""
        if report.accepted_samples > self.most_samples:
            raise ProtocolError("counter", f"{report.accepted_samples} accepted samples, the run can reach at most "
                                           f"{self.most_samples}")
        if report.sample_limit is not None and report.sample_limit > self.rank_target:
            raise ProtocolError("counter", f"sample_limit {report.sample_limit} above the budget {self.rank_target}")
        if report.done and report.accepted_samples < self.rank_target:
            raise ProtocolError("counter", f"done at {report.accepted_samples} of {self.rank_target} samples")

    def check_mixing(self, state: MixingState) -> None:
        """Raise ProtocolError 'counter' for a mixing state of another budget, or past what the learner can reach."""
        if state.target_samples != self.target_samples or state.global_samples > self.most_samples:
            raise ProtocolError("counter", f"mixing state at {state.global_samples} of {state.target_samples}, "
                                           f"this run's budget is {self.target_samples}")


def report_bounds(target_samples: int, chunk_rows: int, actors: int, envs_per_actor: int,
                  learners: int = 1) -> ReportBounds:
    """The bounds of a run with this budget and these actors, with one more actor's worth of slack for one
    that attaches from outside (a robot); `learners`: the size of its learner group."""
    return ReportBounds(target_samples, chunk_rows * envs_per_actor * (actors + 1), learners)
