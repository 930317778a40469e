"""The policy spec derived from a run config alone is the one the run's real learner core publishes."""

from __future__ import annotations

from typing import Any

import pytest

from pogrl.actor.core import task_layout
from pogrl.learner.policy_spec import expected_policy_spec
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles.learner_service import build_core

TASKS = {"discrete": {"task": "cartpole", "mask": "1,3"}, "continuous": {"task": "gym:Pendulum-v1", "mask": "2"}}
ALGOS = ["ppo", "ppo-lstm", "copos", "trpo", "sac"]
VARIANTS: dict[str, dict[str, Any]] = {  # every field the specs read, away from its default
    "ppo": {"ppo": {"hidden": [8, 6], "activation": "relu", "obs_norm": True}, "history_length": 2},
    "ppo-lstm": {"ppo_lstm": {"lstm_hidden": 8, "critic_view": "full", "obs_norm": True}},
    "copos": {"copos": {"hidden": [8], "activation": "relu", "obs_norm": False}, "history_length": 3},
    "trpo": {"trpo": {"hidden": [8], "activation": "relu", "obs_norm": False}},
    "sac": {"sac": {"hidden": [8], "activation": "tanh"}, "history_length": 1},
}


def _both(config: RunConfig) -> tuple[Any, Any]:
    task = config.make_task()
    layout = task_layout(task, config.policy_history_length)
    published = build_core(config, "learner", layout, task).weights().spec
    return expected_policy_spec(config, layout), published


@pytest.mark.parametrize("variant", [False, True], ids=["defaults", "variant"])
@pytest.mark.parametrize(("algo", "kind"), [(a, k) for a in ALGOS for k in sorted(TASKS)
                                            if (a, k) != ("sac", "discrete")])  # SAC: see the test below
def test_the_derived_spec_is_the_published_one(algo: str, kind: str, variant: bool) -> None:
    config = build_config({**TASKS[kind], "algo": algo, "obs": "guided", **(VARIANTS[algo] if variant else {})})
    derived, published = _both(config)
    assert derived == published
    assert derived.kind == {"discrete": "categorical", "continuous": "squashed_gaussian" if algo == "sac"
                            else "gaussian"}[kind]


def test_sac_on_discrete_actions_has_no_spec_as_it_has_no_learner() -> None:
    config = build_config({**TASKS["discrete"], "algo": "sac", "obs": "full"})
    layout = task_layout(config.make_task(), config.policy_history_length)
    with pytest.raises(ValueError, match="continuous"):
        expected_policy_spec(config, layout)
    with pytest.raises(ValueError, match="continuous"):
        build_core(config, "learner", layout, config.make_task())


def test_the_variant_specs_differ_from_the_defaults() -> None:
    """The variants exercise the fields: each changes the spec the defaults give."""
    for algo in ALGOS:
        base = build_config({**TASKS["continuous"], "algo": algo})
        changed = build_config({**TASKS["continuous"], "algo": algo, **VARIANTS[algo]})
        layout = task_layout(base.make_task(), base.policy_history_length)
        changed_layout = task_layout(changed.make_task(), changed.policy_history_length)
        assert expected_policy_spec(base, layout) != expected_policy_spec(changed, changed_layout), algo
