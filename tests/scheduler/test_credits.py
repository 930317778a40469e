"""CreditBook: known answers for the split of the learner's window across live actors, the reclaim of
dead actors' credit, stalled actors, the end of the budget, a learner regression and a restart."""

from __future__ import annotations

from pogrl.proto import ActorAccepted
from pogrl.scheduler import SchedulerCore, make_schedule
from pogrl.scheduler.credits import CreditBook
from tests.scheduler.test_core import report

ACTORS = ("actor-0", "actor-1", "actor-2")


def _book(quantum: int = 2, target: int = 10_000, **kwargs: float) -> CreditBook:
    book = CreditBook(quantum, target, **kwargs)
    for actor in ACTORS:
        book.set_live(actor, True, now=0.0)
    return book


def _seen(**accepted: int) -> dict[str, ActorAccepted]:
    return {actor.replace("_", "-"): ActorAccepted(accepted=n, seen_below=n + 1) for actor, n in accepted.items()}


def _granted(book: CreditBook) -> dict[str, int]:
    return {actor: line.granted for actor, line in book.entries().items()}


def test_nothing_is_granted_before_a_report_with_a_limit() -> None:
    book = _book()
    assert not book.allocate(0.0)
    assert not book.on_report(0, None, {}, 0.0)  # an on-policy report: no credit pacing
    assert not book.active
    assert _granted(book) == {a: 0 for a in ACTORS}


def test_three_actors_share_the_window_in_whole_steps_and_the_grants_sum_to_it() -> None:
    book = _book(quantum=2)
    book.on_report(200, 300, {}, 0.0)  # window 100
    assert book.allocate(0.0)
    granted = _granted(book)
    print(f"observed: window 100, quantum 2, grants {granted}")
    assert granted == {"actor-0": 34, "actor-1": 34, "actor-2": 32}  # cap 2 * ceil(100 / 6) = 34; 32 left
    assert sum(granted.values()) == book.window == 100
    assert not book.allocate(0.0)  # nothing left to give


def test_one_actor_gets_the_whole_window() -> None:
    book = CreditBook(2, 10_000)
    book.set_live("actor-0", True, 0.0)
    book.on_report(200, 300, {}, 0.0)
    book.allocate(0.0)
    assert _granted(book) == {"actor-0": 100}


def test_spent_credit_is_topped_up_as_the_learner_moves_its_limit() -> None:
    book = _book(quantum=2)
    book.on_report(0, 100, {}, 0.0)
    book.allocate(0.0)
    assert _granted(book) == {"actor-0": 34, "actor-1": 34, "actor-2": 32}
    # actor-0 delivered all 34, the learner took them and ran 34 updates: the limit moved by 34 too
    assert book.on_report(34, 134, _seen(actor_0=34), 1.0)
    book.allocate(1.0)
    granted = _granted(book)
    assert granted["actor-0"] == 68  # its outstanding back to the cap
    assert book.outstanding == book.window == 100
    # without updates the limit stays: what actor-1 delivers frees nothing, nobody gets more
    book.on_report(68, 134, _seen(actor_0=34, actor_1=34), 2.0)
    assert not book.allocate(2.0)
    assert book.outstanding == book.window == 66


def test_a_dead_actors_unspent_credit_is_reclaimed_after_the_grace_and_given_to_the_others() -> None:
    book = _book(quantum=2, dead_grace_s=1.0)
    book.on_report(0, 100, {}, 0.0)
    book.allocate(0.0)
    book.on_report(20, 100, _seen(actor_2=20), 0.5)  # actor-2 delivered 20 of its 32, then died
    book.set_live("actor-2", False, now=1.0)
    assert "actor-2" not in book.entries()
    assert not book.allocate(1.5)  # its last chunks may still be on their way
    assert book.accounts["actor-2"].outstanding == 12
    assert book.allocate(2.0)
    assert book.accounts["actor-2"].granted == book.accounts["actor-2"].accepted == 20
    granted = _granted(book)
    print(f"observed: after actor-2 died with 12 unspent, grants {granted}")
    assert granted == {"actor-0": 40, "actor-1": 40}  # the window of 80 split over the two left
    assert book.outstanding == book.window == 80
    # a late chunk of the dead actor is accepted: its grant follows, nobody's credit grows
    book.on_report(24, 100, _seen(actor_2=24), 3.0)
    assert book.accounts["actor-2"].granted == 24
    assert book.outstanding == 80 > book.window == 76
    assert not book.allocate(3.0)


def test_an_actor_that_comes_back_within_the_grace_keeps_its_line() -> None:
    book = _book(quantum=2, dead_grace_s=1.0)
    book.on_report(0, 100, {}, 0.0)
    book.allocate(0.0)
    book.set_live("actor-1", False, now=1.0)
    book.set_live("actor-1", True, now=1.5)  # a restarted actor under the same id
    book.allocate(5.0)
    assert _granted(book)["actor-1"] == 34


def test_a_stalled_actor_holding_credit_is_left_out_of_the_split() -> None:
    book = _book(quantum=2, stall_s=10.0)
    book.on_report(0, 100, {}, 0.0)
    book.allocate(0.0)
    # the learner ran 100 updates; actors 0 and 1 delivered everything, actor-2 nothing for 10 s
    book.on_report(68, 200, _seen(actor_0=34, actor_1=34), 10.0)
    book.allocate(10.0)
    granted = _granted(book)
    print(f"observed: actor-2 holds 32 unspent for 10 s; grants {granted}")
    assert granted["actor-2"] == 32  # its grant stands (it may still be stepping it) but grows no more
    assert granted["actor-0"] - 34 == granted["actor-1"] - 34 == 50  # the rest of the window of 132, halved
    assert book.outstanding == book.window == 132


def test_the_end_of_the_budget_gives_out_the_last_partial_step() -> None:
    book = _book(quantum=4, target=1002)
    book.set_live("actor-1", False, 0.0)
    book.set_live("actor-2", False, 0.0)
    book.on_report(1000, 1002, _seen(actor_0=1000), 0.0)  # the limit is the budget: 2 samples to go
    book.allocate(0.0)
    assert _granted(book) == {"actor-0": 1002}  # less than a quantum: the actor takes one step of 4
    mid_run = _book(quantum=4, target=10_000)
    mid_run.on_report(1000, 1008, _seen(actor_0=1000), 0.0)
    mid_run.allocate(0.0)  # 4 each to actor-0 and actor-1: 0 left
    mid_run.on_report(1004, 1010, _seen(actor_0=1004), 1.0)  # 2 free, but actor-1 still holds 4: wait
    assert not mid_run.allocate(1.0)
    mid_run.on_report(1008, 1010, _seen(actor_0=1004, actor_1=4), 2.0)
    assert mid_run.allocate(2.0)  # nobody holds credit: the 2 go out, or no update would ever be due
    assert mid_run.outstanding == mid_run.window == 2


def test_a_learner_resumed_from_an_older_checkpoint_restarts_every_grant_at_its_counts() -> None:
    book = _book(quantum=2)
    book.on_report(300, 400, _seen(actor_0=100, actor_1=100, actor_2=100), 0.0)
    book.allocate(0.0)
    assert sum(_granted(book).values()) == 400
    assert book.on_report(150, 250, _seen(actor_0=50, actor_1=100), 1.0)  # actor-2 unknown to it
    assert _granted(book) == {"actor-0": 50, "actor-1": 100, "actor-2": 0}
    book.allocate(1.0)
    assert book.outstanding == book.window == 100
    # the same total but one id's count lower (a checkpoint without per-actor counts): also a regression
    book.on_report(150, 250, _seen(actor_0=0, actor_1=100), 2.0)
    assert _granted(book) == {"actor-0": 0, "actor-1": 100, "actor-2": 0}


def test_a_restarted_scheduler_never_grants_less_than_it_had() -> None:
    core = SchedulerCore("run", 10_000, make_schedule("full", 10_000), credit_quantum=2)
    for actor in ACTORS:
        core.set_actor_alive(actor, True, now=0.0)
    core.on_report(report(0, sample_limit=100), now=0.0)
    before = core.mixing_state().credits
    assert before is not None
    assert sum(line.granted for line in before.values()) == 100
    restarted = SchedulerCore("run", 10_000, make_schedule("full", 10_000), credit_quantum=2)
    restarted.load_state_dict(core.state_dict())
    assert restarted.mixing_state().credits is None  # waiting for the learner's next report
    for actor in ACTORS:
        restarted.set_actor_alive(actor, True)
    restarted.on_report(report(0, sample_limit=100))
    after = restarted.mixing_state().credits
    print(f"observed: grants before the restart {before}, after {after}")
    assert after == before


def test_mixing_state_carries_credits_only_when_the_learner_paces_by_them() -> None:
    core = SchedulerCore("run", 1000, make_schedule("full", 1000), credit_quantum=1)
    assert core.set_actor_alive("actor-0", True, 0.0) is False  # nothing to tell before a report
    core.on_report(report(0), now=0.0)  # on-policy report
    assert core.mixing_state().credits is None
    core.on_report(report(0, sample_limit=10), now=0.0)
    assert core.mixing_state().credits == {"actor-0": core.credits.entries()["actor-0"]}
    assert core.set_actor_alive("actor-1", True, 0.0)  # a new member is news
