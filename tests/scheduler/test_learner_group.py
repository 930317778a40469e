"""SchedulerCore over a learner group: each rank's credit book pays its own actors within its own limit, the
broadcast accepts while any rank accepts and is done once every rank is; a rank ahead of the weights waits."""

from __future__ import annotations

from pathlib import Path

import pytest

from pogrl.proto import ActorAccepted, ProtocolError, SampleReport
from pogrl.scheduler import LinearSchedule, SchedulerCore
from pogrl.scheduler.persistence import check_state, save_state
from tests.scheduler.test_core import report

STEPS, QUANTUM = 1000, 2
NOTHING = ActorAccepted(accepted=0, seen_below=0)


def _group() -> SchedulerCore:
    core = SchedulerCore("run", STEPS, LinearSchedule(500), credit_quantum=QUANTUM, per_iteration=True, learners=2)
    for actor in ("actor-0", "actor-1", "actor-2"):
        core.set_actor_alive(actor, True, now=0.0)
    return core


def _rank_report(rank: int, accepted: int, limit: int, actors: dict[str, ActorAccepted],
                 **fields: object) -> SampleReport:
    return report(accepted, learner_id="learner" if rank == 0 else f"learner-{rank}", sample_limit=limit,
                  actors=actors, **fields)


def test_each_rank_pays_only_its_own_actors_within_its_own_limit() -> None:
    core = _group()
    core.on_report(_rank_report(0, 0, 100, {"actor-0": NOTHING, "actor-2": NOTHING}), now=1.0)
    core.on_report(_rank_report(1, 0, 40, {"actor-1": NOTHING}), now=1.0)
    credits = core.mixing_state().credits
    assert credits is not None
    rank0 = credits["actor-0"].granted + credits["actor-2"].granted
    assert 0 < rank0 <= 100
    assert credits["actor-1"].granted == 40
    assert core.state.global_samples == 0


def test_counts_sum_exactly_and_the_group_is_done_when_every_rank_is() -> None:
    core = _group()
    core.on_report(_rank_report(0, 500, 500, {}, done=True, accepting=False), now=1.0)
    assert core.state.global_samples == 500
    assert not core.state.done
    assert not core.state.accepting
    core.on_report(_rank_report(1, 300, 400, {}), now=1.0)
    assert core.state.global_samples == 800
    assert not core.state.done
    assert core.state.accepting  # rank 0 is full, rank 1 still takes samples: its actors must step
    core.on_report(_rank_report(1, 500, 500, {}, done=True, accepting=False), now=1.0)
    assert core.state.global_samples == STEPS
    assert core.state.done
    assert core.mixing_state().phase == "done"


def test_a_rank_past_the_broadcast_version_gets_no_credit_until_rank_0_publishes_it() -> None:
    core = _group()
    core.on_report(_rank_report(0, 0, 100, {"actor-0": NOTHING}), now=1.0)
    core.on_report(_rank_report(1, 100, 200, {"actor-1": ActorAccepted(accepted=100, seen_below=2)},
                                iteration=1, policy_version=1), now=1.0)
    credits = core.mixing_state().credits
    assert credits is not None
    assert credits["actor-1"].granted == 100
    core.on_report(_rank_report(0, 100, 200, {"actor-0": ActorAccepted(accepted=100, seen_below=2)},
                                iteration=1, policy_version=1), now=1.0)
    credits = core.mixing_state().credits
    assert credits is not None
    assert credits["actor-1"].granted == 200
    assert core.state.policy_version == 1


def test_a_report_of_no_rank_of_the_group_is_refused_and_not_counted() -> None:
    core = _group()
    for forged in ("learner-2", "intruder", "learner-0"):
        with pytest.raises(ProtocolError, match="not a rank"):
            core.on_report(report(400, learner_id=forged), now=1.0)
    assert core.state.global_samples == 0


def test_a_group_of_two_needs_an_even_budget() -> None:
    with pytest.raises(ValueError, match="divide"):
        SchedulerCore("run", 1001, LinearSchedule(500), learners=2)


def test_the_group_state_round_trips_and_only_resumes_a_group_of_its_size(tmp_path: Path) -> None:
    core = _group()
    core.on_report(_rank_report(1, 0, 40, {"actor-1": NOTHING}), now=1.0)
    state = core.state_dict()
    restored = _group()
    restored.load_state_dict(state)
    assert restored.books[1].accounts["actor-1"].granted == 40
    path = tmp_path / "scheduler.json"
    save_state(path, state)
    check_state(path, "run")  # a group's file is a valid file
    with pytest.raises(ValueError, match="group of 2"):
        SchedulerCore("run", STEPS, LinearSchedule(500)).load_state_dict(state)
