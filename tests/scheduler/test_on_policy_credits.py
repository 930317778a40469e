"""On-policy credits: the scheduler splits what the learner's batch still needs among the live actors, so
actors that step only their grant hand the learner exactly its batches and nothing it must drop."""

from __future__ import annotations

from pogrl.proto import ActorAccepted
from pogrl.scheduler import LinearSchedule, SchedulerCore
from tests.scheduler.test_core import report


class Run:
    """A learner that takes whole steps while its batch is not full, and actors that step `quantum` rows at
    a time while their spent count is below their grant (every step delivered at once)."""

    def __init__(self, actors: int, batch: int, quantum: int, target: int, slices: int = 4) -> None:
        self.core = SchedulerCore("run", target, LinearSchedule(target // 2),
                                  credit_quantum=quantum, per_iteration=True, credit_slices=slices)
        self.batch, self.quantum, self.target = batch, quantum, target
        self.ids = [f"actor-{i}" for i in range(actors)]
        self.accepted = dict.fromkeys(self.ids, 0)
        self.stepped = dict.fromkeys(self.ids, 0)
        self.dropped, self.start, self.iteration, self.now = 0, 0, 0, 0.0
        for actor in self.ids:
            self.core.set_actor_alive(actor, True, now=0.0)
        self.tell()

    @property
    def total(self) -> int:
        return sum(self.accepted.values())

    def tell(self) -> None:
        limit = min(self.start + self.batch, self.target)
        # every step is one chunk, delivered at once: seen_below is the steps taken, in this simulation's seqs
        actors = {a: ActorAccepted(accepted=n, seen_below=self.stepped[a]) for a, n in self.accepted.items()}
        self.core.on_report(report(self.total, iteration=self.iteration, policy_version=self.iteration,
                                   sample_limit=limit, actors=actors), now=self.now)

    def step(self, actor: str) -> bool:
        credits = self.core.mixing_state().credits
        assert credits is not None
        line = credits.get(actor)
        if line is None or line.accepted >= line.granted:  # nothing of it in flight: spent is what was accepted
            return False
        self.stepped[actor] += self.quantum
        if self.total < min(self.start + self.batch, self.target):
            self.accepted[actor] += self.quantum
        else:
            self.dropped += self.quantum
        if self.total >= min(self.start + self.batch, self.target):  # batch full: update, next version
            self.start, self.iteration = self.total, self.iteration + 1
        self.tell()
        return True

    def run(self, actors: list[str] | None = None, slow: str | None = None, every: int = 1) -> None:
        """Step round-robin until nobody can; `slow` takes one step in `every` rounds."""
        rounds = 0
        while self.total < self.target:
            rounds += 1
            moved = [self.step(a) for a in actors or self.ids if a != slow or rounds % every == 0]
            if not any(moved) and (slow is None or not self.step(slow)):
                break


def test_two_actors_step_exactly_the_batches_with_nothing_dropped() -> None:
    run = Run(actors=2, batch=200, quantum=4, target=2000)
    run.run()
    assert run.total == 2000
    assert run.dropped == 0
    assert sum(run.stepped.values()) == 2000  # not one step more than the learner trained on
    assert run.iteration == 10
    assert min(run.stepped.values()) == 1000  # split evenly


def test_a_slow_actor_holds_back_only_a_slice_of_each_batch() -> None:
    run = Run(actors=3, batch=240, quantum=2, target=2400)
    run.run(slow="actor-2", every=10)
    assert run.total == 2400
    assert run.dropped == 0
    assert sum(run.stepped.values()) == 2400
    assert 0 < run.stepped["actor-2"] * 4 < min(run.stepped["actor-0"], run.stepped["actor-1"])


def test_a_lone_actor_is_granted_the_whole_batch_at_once() -> None:
    run = Run(actors=1, batch=200, quantum=4, target=400)
    credits = run.core.mixing_state().credits
    assert credits is not None
    assert credits["actor-0"].granted == 200  # one grant: its steps, and so its chunks, never wait on a top-up


def test_a_batch_that_is_not_whole_steps_overshoots_by_less_than_one_step() -> None:
    run = Run(actors=3, batch=250, quantum=4, target=1000)
    run.run()
    assert run.dropped == 0
    assert 1000 <= sum(run.stepped.values()) < 1000 + 4 * 4  # at most a partial step per batch past it


def test_a_dead_actors_credit_returns_to_the_pool() -> None:
    run = Run(actors=2, batch=200, quantum=4, target=400)
    credits = run.core.mixing_state().credits
    assert credits is not None
    assert credits["actor-1"].granted == 28  # a slice of half the batch (200 / 8, in whole steps)
    run.run(["actor-0"])  # actor-1 never steps: the batch waits on its credit
    assert run.total == 200 - 28
    run.core.set_actor_alive("actor-1", False, now=0.0)
    run.now = 2.0  # past the grace
    run.core.tick(now=2.0)
    run.run(["actor-0"])
    assert run.total == 400
    assert run.dropped == 0
    assert run.stepped == {"actor-0": 400, "actor-1": 0}
