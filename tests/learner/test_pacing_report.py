"""The off-policy learner's side of credit pacing: the sample limit it reports is exactly the edge of
its own ahead rule, and it counts what each actor id delivered (kept across a checkpoint)."""

from __future__ import annotations

from dataclasses import replace

import msgspec
import pytest

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.actor.tasks import make_task
from pogrl.learner.off_policy import OffPolicyLearner
from pogrl.learner.sac import SAC
from pogrl.proto import ActorAccepted, Decoder, ProtocolError, SampleReport, encode
from tests.learner.test_off_policy import CONFIG, chunks, make
from tests.learner.test_on_policy import _learner


@pytest.mark.parametrize("updates_per_step", [1.0, 0.5, 2.0, 0.3, 3.7])
@pytest.mark.parametrize("updates", [0, 1, 7, 40, 333])
def test_the_limit_is_the_last_count_the_ahead_rule_accepts(updates_per_step: float, updates: int) -> None:
    actor, _ = make()
    sac = SAC(actor.layout, replace(CONFIG, updates_per_step=updates_per_step), actor.action_space.low,
              actor.action_space.high, seed=0)
    learner = OffPolicyLearner("run", "learner", actor.layout, sac, target_samples=10**6, seed=0, max_ahead_steps=30)
    sac.num_updates = updates
    limit = learner.pacing_limit

    def within(samples: int) -> bool:  # the learner's `accepting` rule, at `samples` accepted
        learner.counters.accepted_samples = samples
        return learner.accepting

    assert within(limit)
    assert not within(limit + 1)
    assert limit >= CONFIG.learning_starts + 30  # before any update: learning_starts + max_ahead


def test_the_limit_never_passes_the_budget() -> None:
    _, learner = make(target=100, max_ahead=10_000)
    assert learner.pacing_limit == 100


def test_reports_carry_the_limit_and_each_actors_accepted_samples_and_newest_chunk() -> None:
    first, learner = make()
    second = ActorCore(make_task("gym:Pendulum-v1"), ActorSettings("run", "b", num_envs=2, history_length=2,
                                                                   chunk_rows=8, seed=1, id_base=1000))
    sent_a, sent_b = chunks(first, learner, 12), chunks(second, learner, 10)
    for chunk in [*sent_a, *sent_b]:
        learner.ingest(chunk)
    with pytest.raises(ProtocolError):
        learner.ingest(sent_a[0])  # a duplicate: not counted twice
    report = Decoder(SampleReport).decode(encode(learner.report()))  # as the scheduler sees it
    print(f"observed: limit {report.sample_limit}, actors {report.actors}")
    assert report.sample_limit == learner.pacing_limit == CONFIG.learning_starts + 30
    assert report.actors == {
        "a": ActorAccepted(accepted=sum(c.n_new for c in sent_a), seen_below=max(c.seq for c in sent_a) + 1),
        "b": ActorAccepted(accepted=sum(c.n_new for c in sent_b), seen_below=max(c.seq for c in sent_b) + 1),
    }
    assert sum(e.accepted for e in report.actors.values()) == report.accepted_samples


def test_per_actor_counts_survive_a_checkpoint_and_older_checkpoints_load() -> None:
    actor, learner = make()
    for chunk in chunks(actor, learner, 12):
        learner.ingest(chunk)
    state = learner.state_dict()
    _, resumed = make()
    resumed.load_state_dict(state)
    assert resumed.report().actors == learner.report().actors
    older = {k: v for k, v in state.items() if k != "actors"}  # written before credit pacing
    _, old = make()
    old.load_state_dict(older)
    entry = old.report().actors["a"]
    assert (entry.accepted, entry.seen_below) == (0, learner.report().actors["a"].seen_below)


def test_on_policy_reports_say_where_the_batch_is_full() -> None:
    report = _learner().report()  # batch_steps 8, budget 16
    assert report.sample_limit == 8
    assert report.actors == {}
    assert msgspec.msgpack.decode(encode(report))["sample_limit"] == 8
