"""The scheduler's state machine: the global sample counter and the mixing probability."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

from pogrl.proto import PROTOCOL_MAJOR, ActorCredit, MixingState, ProtocolError, SampleReport, ScheduleSpec
from pogrl.proto.assignment import actor_rank, learner_id, learner_rank
from pogrl.proto.messages import Phase
from pogrl.scheduler.credits import CreditBook
from pogrl.scheduler.schedules import Schedule, schedule_from_dict, schedule_spec, schedule_to_dict

STATE_FORMAT = 1
MAX_LEARNERS = 64  # learner ids whose counts are summed; a report of one more id is refused ('counter')


@dataclass(frozen=True)
class SchedulerState:
    global_samples: int = 0
    iteration: int = 0
    policy_version: int = 0
    accepting: bool = False
    paused: bool = False
    learner_seen: bool = False
    done: bool = False
    iteration_start_samples: int = 0  # global_samples when the current iteration's batch began


@dataclass
class LearnerLine:
    """The latest report taken from one learner id."""

    epoch: int = 0  # the learner incarnation whose reports are taken (SampleReport.epoch)
    samples: int = 0
    iteration: int = 0
    restored: bool = False  # from a state file: its next report is taken even if it is behind
    accepting: bool = False  # its latest report's (a learner group: actors step while any rank accepts)
    done: bool = False
    version: int = 0  # its policy version


class SchedulerCore:
    """Pure logic, no bus: feed it reports and commands, read the state to broadcast.

    The global counter is the sum, over learner ids, of the accepted count of each one's latest taken
    report (N >= 1 learners); each id has its own epoch and its own forward-only rule (`on_report`). The
    iteration, policy version, accepting, done and the credits come from one learner alone:
    the one that publishes the weights actors act with, `weights_learner`, or when that is None the
    first learner id to report (a run's one learner). Its batch start is counted globally: its own
    start plus the other learners' counts when its iteration began.

    A learner group (`learners` N > 1, pogrl.learner.group): rank r reports as `learner_id(r)`, rank 0
    leads, and each rank has its own credit book over the actors assigned to it (`actor_rank`) and its
    share of the budget; the broadcast says accepting while any rank accepts (a rank whose batch share is
    full waits for the others in its gradient all-reduce) and done once every rank is.

    The scheduler alone holds the mixing schedule: `set_schedule` takes a new one from the learner's
    next iteration on, and every MixingState carries the newest one it holds (`ScheduleSpec`, with the
    learner iteration it applies from), which learners adopt.
    """

    def __init__(self, run_id: str, target_samples: int, schedule: Schedule, credit_quantum: int = 1,
                 per_iteration: bool = False, weights_learner: str | None = None, credit_slices: int = 1,
                 learners: int = 1) -> None:
        """`per_iteration` (on-policy runs): p_partial is the schedule's value at the sample count where the
        current iteration's batch began, one value per batch as in the paper's Algorithm 1; otherwise it
        follows the global count sample by sample (off-policy). `credit_slices`: see CreditBook. `learners`:
        the size of a learner group (its rank 0 leads). ValueError for a schedule the protocol cannot carry."""
        if learners < 1 or target_samples % learners:
            raise ValueError(f"learners must be >= 1 and divide the budget {target_samples}, got {learners}")
        self.run_id = run_id
        self.per_iteration = per_iteration
        self.target_samples = target_samples
        self.schedule = schedule
        self._spec = schedule_spec(schedule, 0)  # what a broadcast carries while nothing is pending
        self.state = SchedulerState()
        # idle until a report has a sample_limit
        self.learners = learners
        self.books = [CreditBook(credit_quantum, target_samples // learners, slices=credit_slices)
                      for _ in range(learners)]  # by rank: the credit of the actors each rank takes
        self.credits = self.books[0]
        self._seq = 0
        self._pending: tuple[int, Schedule, ScheduleSpec] | None = None  # (iteration it was asked at, ...)
        self._lead = learner_id(0) if learners > 1 else weights_learner
        self._learners: dict[str, LearnerLine] = {}
        self._others_at_start = 0  # the other learners' counts when the lead's current iteration began

    def set_schedule(self, schedule: Schedule) -> None:
        """Take `schedule` from the learner's next iteration on (the batch in progress keeps its own);
        ValueError for one the protocol cannot carry."""
        asked_at = self.state.iteration
        self._pending = (asked_at, schedule, schedule_spec(schedule, asked_at + 1))

    def schedule_spec(self) -> ScheduleSpec:
        """The schedule a broadcast carries: the pending one, else the one in force."""
        return self._spec if self._pending is None else self._pending[2]

    def on_report(self, report: SampleReport, now: float | None = None) -> bool:
        """Take a learner report; True when the broadcast state changed. ProtocolError 'counter' for a
        report of a learner id beyond the MAX_LEARNERS already counted, or in a group not of one of its ranks.

        Each learner's count only moves forward: a late or reordered report never lowers it. The
        exceptions are its first report after `load_state_dict` and its first of a newer epoch: the
        learner's count is the truth, and a learner resumed from an older checkpoint than the scheduler's
        saved state (or than its predecessor reached) restarts its count there. A report of an older epoch
        (a late one of a learner that is gone) is ignored. Credits follow every report of the
        lead learner's current epoch: see CreditBook.on_report.
        """
        line = self._line(report.learner_id)
        if report.epoch < line.epoch:
            return False
        newer, line.epoch = report.epoch > line.epoch, report.epoch
        lead = self._is_lead(report.learner_id)
        credits = False
        book = self._book_of(report.learner_id, lead)
        now = time.monotonic() if now is None else now
        if book is not None:
            credits = book.on_report(report.accepted_samples, report.sample_limit, report.actors, now)
            credits |= self.learners == 1 and book.allocate(now)
        behind = (report.accepted_samples, report.iteration) < (line.samples, line.iteration)
        if behind and not (line.restored or newer):
            return credits
        line.samples, line.iteration, line.restored = report.accepted_samples, report.iteration, False
        line.accepting, line.done, line.version = (report.accepting and not report.done, report.done,
                                                   report.policy_version)
        total = sum(learner.samples for learner in self._learners.values())
        new = self._lead_state(report, total) if lead else replace(self.state, global_samples=total)
        if self.learners > 1:
            new = replace(new, **self._group_flags())
        changed = new != self.state
        self.state = new
        if self.learners > 1:
            credits |= self._allocate(now)
        if self._pending is not None and new.iteration > self._pending[0]:
            _, self.schedule, self._spec = self._pending
            self._pending = None
            changed = True
        return changed or credits

    def _line(self, learner_id: str) -> LearnerLine:
        rank = learner_rank(learner_id)
        if self.learners > 1 and (rank is None or rank >= self.learners):
            raise ProtocolError("counter", f"a report of learner {learner_id!r}: not a rank of this group of "
                                           f"{self.learners} learners")
        if learner_id not in self._learners:
            if len(self._learners) >= MAX_LEARNERS:
                raise ProtocolError("counter", f"a report of learner {learner_id!r}: {MAX_LEARNERS} learners "
                                               "are counted already")
            self._learners[learner_id] = LearnerLine()
        return self._learners[learner_id]

    def _book_of(self, learner: str, lead: bool) -> CreditBook | None:
        """The credit book a learner's report moves: the lead's alone, or in a group each rank's own."""
        if self.learners == 1:
            return self.credits if lead else None
        rank = learner_rank(learner)
        return self.books[rank] if rank is not None and rank < self.learners else None

    def _allocate(self, now: float) -> bool:
        """Top up the actors' credit. In a group, only from the books of ranks at the broadcast's policy version:
        a rank that finished its update before rank 0 published the weights would otherwise have its actors
        step the old version, samples it must drop."""
        if self.learners == 1:
            return self.credits.allocate(now)
        changed = False
        for rank, book in enumerate(self.books):
            line = self._learners.get(learner_id(rank))
            if line is not None and line.version == self.state.policy_version:
                changed |= book.allocate(now)
        return changed

    def _group_flags(self) -> dict[str, bool]:
        ranks = [self._learners.get(learner_id(r)) for r in range(self.learners)]
        lead = ranks[0]
        return {"accepting": any(line is not None and line.accepting for line in ranks),
                "done": lead is not None and lead.done and all(line is not None and line.done for line in ranks)}

    def _is_lead(self, learner_id: str) -> bool:
        if self._lead is None:
            self._lead = learner_id
        return learner_id == self._lead

    def _lead_state(self, report: SampleReport, total: int) -> SchedulerState:
        others = total - report.accepted_samples
        if report.iteration != self.state.iteration:
            self._others_at_start = others
        return replace(
            self.state,
            iteration_start_samples=self._iteration_start(report, total),
            global_samples=total,
            iteration=report.iteration,
            policy_version=report.policy_version,
            accepting=report.accepting and not report.done,
            learner_seen=True,
            done=report.done,
        )

    def _iteration_start(self, report: SampleReport, total: int) -> int:
        """Where the batch of the lead's iteration began. A learner of minor 5 on says so; for an older
        one, the first report of an iteration precedes every sample of its batch (actors act on a version
        only once a MixingState carries it, and that MixingState follows this report), which fails when
        that report was missed, as by a scheduler restored from a file an iteration behind."""
        if report.iteration_start_samples is not None:
            return self._others_at_start + report.iteration_start_samples
        started = report.iteration != self.state.iteration
        return total if started else self.state.iteration_start_samples

    def set_actor_alive(self, actor_id: str, alive: bool, now: float | None = None) -> bool:
        """Membership (an actor's liveliness token came or went); True when the broadcast changed."""
        now = time.monotonic() if now is None else now
        book = self.books[actor_rank(actor_id, self.learners)]
        was = actor_id in book.accounts and book.accounts[actor_id].live
        book.set_live(actor_id, alive, now)
        changed = self._allocate(now)
        return changed or (book.active and was != alive)

    def tick(self, now: float | None = None) -> bool:
        """Timers: reclaim the credit of actors gone long enough, split around stalled ones."""
        return self._allocate(time.monotonic() if now is None else now)

    def credit_entries(self) -> dict[str, ActorCredit] | None:
        """What MixingState.credits carries: every active book's lines (the books hold disjoint actors)."""
        active = [book for book in self.books if book.active]
        return {a: c for book in active for a, c in book.entries().items()} if active else None

    def set_paused(self, paused: bool) -> bool:
        changed = paused != self.state.paused
        self.state = replace(self.state, paused=paused)
        return changed

    def p_partial(self) -> float:
        count = self.state.iteration_start_samples if self.per_iteration else self.state.global_samples
        return self.schedule.p_partial(count)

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
            credits=self.credit_entries(),
            schedule=self.schedule_spec(),
        )

    def state_dict(self) -> dict[str, Any]:
        """What a restarted scheduler needs to go on: the counters (in all and per learner id), pause,
        schedule (and the learner iteration it applies from), broadcast seq and the actors' credit grants.

        Whether a learner is alive, accepting or done is not kept: the next report says.
        """
        state = self.state
        return {
            "format": STATE_FORMAT,
            "run_id": self.run_id,
            "global_samples": state.global_samples,
            "iteration": state.iteration,
            "iteration_start_samples": state.iteration_start_samples,
            "policy_version": state.policy_version,
            "paused": state.paused,
            "seq": self._seq,
            "schedule": schedule_to_dict(self.schedule),
            "schedule_from": self._spec.from_iteration,
            "pending": None if self._pending is None else [self._pending[0], schedule_to_dict(self._pending[1])],
            "credits": self.credits.state_dict(),
            "group_credits": [book.state_dict() for book in self.books[1:]],
            "lead": self._lead,
            "learners": {learner_id: line.samples for learner_id, line in self._learners.items()},
        }

    def load_state_dict(self, data: dict[str, Any]) -> None:
        """Take a `state_dict` of this run; ValueError for another run or format, or a schedule the protocol
        cannot carry. Keys added since format 1 (`schedule_from`, `lead`, `learners`) may be absent."""
        if data.get("format") != STATE_FORMAT or data.get("run_id") != self.run_id:
            raise ValueError(f"scheduler state of format {data.get('format')} and run {data.get('run_id')!r}; "
                             f"this scheduler reads format {STATE_FORMAT} of run {self.run_id!r}")
        pending = data["pending"]
        self.schedule = schedule_from_dict(data["schedule"])
        self._spec = schedule_spec(self.schedule, int(data.get("schedule_from", 0)))
        if pending is None:
            self._pending = None
        else:
            asked_at, schedule = int(pending[0]), schedule_from_dict(pending[1])
            self._pending = (asked_at, schedule, schedule_spec(schedule, asked_at + 1))
        self._seq = int(data["seq"])
        self.state = SchedulerState(global_samples=int(data["global_samples"]), iteration=int(data["iteration"]),
                                    policy_version=int(data["policy_version"]), paused=bool(data["paused"]),
                                    iteration_start_samples=int(data.get("iteration_start_samples",
                                                                         data["global_samples"])))
        if "credits" in data:  # absent in files written before credit pacing
            self.credits.load_state_dict(data["credits"], time.monotonic())
        group = list(data.get("group_credits", []))
        if len(group) != self.learners - 1:
            raise ValueError(f"scheduler state of a group of {len(group) + 1} learners; this run has {self.learners}")
        for book, saved in zip(self.books[1:], group, strict=True):
            book.load_state_dict(saved, time.monotonic())
        lead = data.get("lead", self._lead)
        if lead is not None and not isinstance(lead, str):
            raise ValueError(f"lead {lead!r} is not a learner id")
        self._lead = lead
        self._learners = {str(learner_id): LearnerLine(samples=int(samples), restored=True)
                          for learner_id, samples in dict(data.get("learners", {})).items()}
