"""Which learner rank takes an actor's chunks: stable, spread evenly over the indexed actors, every id placed."""

from __future__ import annotations

import pytest

from pogrl.proto.assignment import LEAD_LEARNER, actor_rank, learner_id, learner_rank


def test_indexed_actors_go_round_robin_over_the_ranks() -> None:
    assert [actor_rank(f"actor-{i}", 2) for i in range(5)] == [0, 1, 0, 1, 0]
    assert [actor_rank(f"actor-{i}", 3) for i in range(4)] == [0, 1, 2, 0]
    assert {actor_rank(f"actor-{i}", 1) for i in range(10)} == {0}


def test_other_ids_land_on_one_stable_rank() -> None:
    ranks = {actor_rank("robot-arm", 4) for _ in range(3)}
    assert len(ranks) == 1
    assert ranks <= {0, 1, 2, 3}
    assert actor_rank("robot-arm", 4) == 3  # crc32 pinned: every process of a run must agree, across versions


def test_learner_ids_name_their_rank_and_rank_0_is_a_lone_learners_id() -> None:
    assert learner_id(0) == LEAD_LEARNER == "learner"
    assert [learner_rank(learner_id(r)) for r in range(4)] == [0, 1, 2, 3]
    assert learner_rank("learner-0") is None
    assert learner_rank("someone") is None
    with pytest.raises(ValueError, match="world"):
        actor_rank("actor-0", 0)
