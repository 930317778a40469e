"""The scheduler's state machine: the global sample counter and the mixing probability."""

from __future__ import annotations

from dataclasses import dataclass, replace

from pogrl.proto import PROTOCOL_MAJOR, MixingState, SampleReport
from pogrl.proto.messages import Phase
from pogrl.scheduler.schedules import Schedule


@dataclass(frozen=True)
class SchedulerState:
    global_samples: int = 0
    iteration: int = 0
    policy_version: int = 0
    accepting: bool = False
    paused: bool = False
    learner_seen: bool = False
    done: bool = False


class SchedulerCore:
    """Pure logic, no bus: feed it reports and commands, read the state to broadcast."""

    def __init__(self, run_id: str, target_samples: int, schedule: Schedule) -> None:
        self.run_id = run_id
        self.target_samples = target_samples
        self.schedule = schedule
        self.state = SchedulerState()
        self._seq = 0
        self._pending: tuple[int, Schedule] | None = None  # (iteration it was asked at, schedule)

    def set_schedule(self, schedule: Schedule) -> None:
        """Take `schedule` from the learner's next iteration on (the batch in progress keeps its own)."""
        self._pending = (self.state.iteration, schedule)

    def on_report(self, report: SampleReport) -> bool:
        """Take a learner report; True when the broadcast state changed.

        The counter only moves forward: a late or reordered report never lowers it.
        """
        if (report.accepted_samples, report.iteration) < (self.state.global_samples, self.state.iteration):
            return False
        new = replace(
            self.state,
            global_samples=report.accepted_samples,
            iteration=report.iteration,
            policy_version=report.policy_version,
            accepting=report.accepting and not report.done,
            learner_seen=True,
            done=report.done,
        )
        changed = new != self.state
        self.state = new
        if self._pending is not None and new.iteration > self._pending[0]:
            self.schedule, self._pending = self._pending[1], None
            changed = True
        return changed

    def set_paused(self, paused: bool) -> bool:
        changed = paused != self.state.paused
        self.state = replace(self.state, paused=paused)
        return changed

    def p_partial(self) -> float:
        return self.schedule.p_partial(self.state.global_samples)

    def mixing_state(self) -> MixingState:
        self._seq += 1
        phase: Phase = "done" if self.state.done else "training" if self.state.learner_seen else "waiting"
        return MixingState(
            v=PROTOCOL_MAJOR,
            run_id=self.run_id,
            seq=self._seq,
            global_samples=self.state.global_samples,
            target_samples=self.target_samples,
            iteration=self.state.iteration,
            policy_version=self.state.policy_version,
            p_partial=self.p_partial(),
            phase=phase,
            paused=self.state.paused,
            accepting=self.state.accepting,
        )
