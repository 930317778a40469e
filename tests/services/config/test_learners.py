"""`learners`: which runs a learner group takes, and the one-line error for those it refuses."""

from __future__ import annotations

import pytest

from pogrl.services.config.settings import ConfigError, build_config


def test_ppo_and_sac_take_a_group_with_an_even_split() -> None:
    assert build_config(learners=2, steps=4096).learners == 2
    assert build_config(learners=2, algo="sac", task="gym:Pendulum-v1", obs="full", steps=2000).learners == 2
    assert build_config().learners == 1


@pytest.mark.parametrize(("fields", "message"), [
    ({"algo": "trpo"}, "learners must be 1 for trpo"),
    ({"algo": "copos"}, "learners must be 1 for copos"),
    ({"algo": "ppo-lstm"}, "learners must be 1 for ppo-lstm"),
    ({"steps": 1001}, "must be a multiple of learners"),
    ({"ppo": {"obs_norm": True}}, "obs_norm is not supported"),
    ({"plugins": ["tests.plugins.toy_reinforce"], "algo": "toy-reinforce", "obs": "full"},
     "does not run as a data-parallel"),
    ({"ppo": {"batch_steps": 32, "minibatches": 32}}, "cannot be split among the ranks"),
])
def test_a_group_the_algorithm_cannot_run_is_a_config_error(fields: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        build_config(dict(fields), learners=2)
