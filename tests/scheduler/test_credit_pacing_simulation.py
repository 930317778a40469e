"""Credit pacing end to end without a bus: simulated actors (with the real CreditLedger), a simulated
learner (SAC's ratio rule, one update per step) and the real CreditBook, with message delays.

The property: the samples stepped by all actors together never exceed the learner's limit
`learning_starts + max_ahead + updates` (at the end, the budget plus less than one step of one actor),
whatever the number of actors, their speeds and the delays; and the run still reaches its budget."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import pytest

from pogrl.actor.credit import CreditLedger
from pogrl.proto import ActorAccepted, ActorCredit
from pogrl.scheduler.credits import CreditBook

LEARNING_STARTS, MAX_AHEAD, TARGET = 200, 100, 3000
ENVS, CHUNK_ROWS = 2, 16


@dataclass
class Chunk:
    actor: str
    seq: int
    n_new: int


@dataclass
class SimActor:
    """Steps ENVS rows at a time every `period` ticks while its credit allows; sends a chunk of an
    environment's rows every CHUNK_ROWS steps and flushes what it holds while it waits."""

    name: str
    period: int
    ledger: CreditLedger = field(default_factory=CreditLedger)
    credit: ActorCredit | None = None
    stepped: int = 0
    unsent: int = 0
    seq: int = 0

    def _chunk(self) -> Chunk:
        chunk = Chunk(self.name, self.seq, self.unsent)
        self.seq, self.unsent = self.seq + 1, 0
        return chunk

    def tick(self, now: int) -> list[Chunk]:
        if self.credit is None or not self.ledger.allows(self.credit, self.stepped):
            return [self._chunk()] if self.unsent else []
        if now % self.period:
            return []
        self.stepped += ENVS
        self.unsent += ENVS
        return [self._chunk()] if self.unsent >= CHUNK_ROWS * ENVS else []


@dataclass
class SimLearner:
    updates_per_tick: int
    max_ahead: int = MAX_AHEAD
    accepted: dict[str, int] = field(default_factory=dict)
    seen_below: dict[str, int] = field(default_factory=dict)
    updates: int = 0

    @property
    def total(self) -> int:
        return sum(self.accepted.values())

    @property
    def limit(self) -> int:
        return min(TARGET, LEARNING_STARTS + self.max_ahead + self.updates)

    def tick(self, chunks: list[Chunk]) -> None:
        for chunk in chunks:
            self.accepted[chunk.actor] = self.accepted.get(chunk.actor, 0) + chunk.n_new
            self.seen_below[chunk.actor] = max(self.seen_below.get(chunk.actor, 0), chunk.seq + 1)
        due = max(0, self.total - LEARNING_STARTS - self.updates)
        self.updates += min(due, self.updates_per_tick)


class Delay:
    """A FIFO that hands items out `ticks` after they went in."""

    def __init__(self, ticks: int) -> None:
        self.ticks, self.queue = ticks, deque[tuple[int, object]]()

    def put(self, now: int, item: object) -> None:
        self.queue.append((now + self.ticks, item))

    def take(self, now: int) -> list[object]:
        out = []
        while self.queue and self.queue[0][0] <= now:
            out.append(self.queue.popleft()[1])
        return out


def simulate(periods: list[int], delay: int, updates_per_tick: int = 3,
             max_ahead: int = MAX_AHEAD) -> tuple[int, int, dict[str, int]]:
    """(the most the stepped total ever was above the learner's limit, ticks taken, samples per actor)."""
    actors = [SimActor(f"actor-{i}", p) for i, p in enumerate(periods)]
    learner = SimLearner(updates_per_tick, max_ahead)
    book = CreditBook(ENVS, TARGET)
    for actor in actors:
        book.set_live(actor.name, True, 0.0)
    chunks, reports, broadcasts = Delay(delay), Delay(delay), Delay(delay)
    worst = -TARGET
    now = 0
    while learner.total < TARGET or learner.total > learner.updates + LEARNING_STARTS:
        now += 1
        assert now < 200_000, f"stalled at {learner.total} samples, {learner.updates} updates"
        for actor in actors:
            for chunk in actor.tick(now):
                actor.ledger.sent(chunk)  # type: ignore[arg-type]  # the ledger reads seq and n_new only
                chunks.put(now, chunk)
        learner.tick([c for c in chunks.take(now) if isinstance(c, Chunk)])
        lines = {a: ActorAccepted(accepted=n, seen_below=learner.seen_below[a]) for a, n in learner.accepted.items()}
        reports.put(now, (learner.total, learner.limit, lines))
        for total, limit, seen in reports.take(now):  # type: ignore[misc]
            book.on_report(total, limit, seen, float(now))
            book.allocate(float(now))
            broadcasts.put(now, book.entries())
        for entries in broadcasts.take(now):
            for actor in actors:
                actor.credit = entries.get(actor.name)  # type: ignore[attr-defined]
        worst = max(worst, sum(a.stepped for a in actors) - learner.limit)
    return worst, now, {a.name: a.stepped for a in actors}


@pytest.mark.parametrize("actors", [1, 3, 8])
@pytest.mark.parametrize("delay", [1, 5, 20])
def test_the_data_never_runs_past_the_learners_limit_whatever_the_number_of_actors(actors: int, delay: int) -> None:
    periods = [1] * (actors - 1) + [10] if actors > 1 else [1]  # the last one ten times slower
    worst, ticks, stepped = simulate(periods, delay)
    print(f"injected: {actors} actors (periods {periods}), delay {delay} ticks each way; observed: stepped "
          f"{stepped}, at most {worst} samples past the limit, done in {ticks} ticks")
    assert worst <= 0
    assert sum(stepped.values()) < TARGET + ENVS  # the budget, plus less than one step at the very end
    if actors > 1:  # the slow one just contributes less (how much less depends on who is the bottleneck)
        assert stepped[f"actor-{actors - 1}"] < min(n for a, n in stepped.items() if a != f"actor-{actors - 1}")


@pytest.mark.parametrize("max_ahead", [1, 3])
def test_a_window_under_a_step_per_actor_still_reaches_the_budget(max_ahead: int) -> None:
    worst, ticks, stepped = simulate([1, 1, 10], 3, max_ahead=max_ahead)
    print(f"injected: max_ahead {max_ahead} with 3 actors of {ENVS} environments; observed: at most {worst} past "
          f"the limit, {sum(stepped.values())} samples in {ticks} ticks")
    assert worst <= ENVS - 1  # a grant under one step goes out only when no actor holds credit
    assert sum(stepped.values()) == TARGET
