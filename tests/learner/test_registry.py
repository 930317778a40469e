"""The algorithm registry: every algorithm by one builder, torch-free names, plugins by registration."""

from __future__ import annotations

import subprocess
import sys

import pytest

from pogrl.learner import registry
from pogrl.learner.registry import AlgorithmBuilder, RunFacts


def test_the_built_ins_come_first_and_each_builder_names_its_own_section() -> None:
    assert registry.names()[:5] == ["ppo", "ppo-lstm", "copos", "trpo", "sac"]
    sections = {name: registry.get(name).section for name in registry.builtin_names()}
    assert sections == {"ppo": "ppo", "ppo-lstm": "ppo_lstm", "copos": "copos", "trpo": "trpo", "sac": "sac",
                        "distill": "distill"}
    families = {name: registry.get(name).family for name in registry.builtin_names()}
    assert families == {"ppo": "on-policy", "ppo-lstm": "on-policy", "copos": "on-policy", "trpo": "on-policy",
                        "sac": "off-policy", "distill": "on-policy"}


def test_an_unknown_algorithm_is_named_with_the_known_ones() -> None:
    with pytest.raises(registry.UnknownAlgorithmError, match="unknown algorithm 'dqn'; known: ppo, ppo-lstm"):
        registry.get("dqn")


def test_a_name_is_registered_once() -> None:
    taken = registry.get("ppo")
    with pytest.raises(ValueError, match="already registered"):
        registry.register(taken)
    toy = AlgorithmBuilder(name="registry-test", section="registry_test", config=dict, family="on-policy",
                           policy_spec=taken.policy_spec, build=taken.build)
    try:
        registry.register(toy)
        assert registry.get("registry-test") is toy
        assert "registry-test" in registry.names()
        with pytest.raises(ValueError, match="already registered"):
            registry.register(toy)
    finally:
        registry.unregister("registry-test")
    assert "registry-test" not in registry.names()


def test_constraints_say_why_a_run_cannot_use_the_algorithm() -> None:
    sac, copos = registry.get("sac"), registry.get("copos")
    assert sac.violations(RunFacts(discrete=True, obs="full", max_policy_lag=None)) == [
        "sac supports continuous actions only; this task's are discrete"]
    assert sac.violations(RunFacts(discrete=None, obs="full", max_policy_lag=None)) == []  # not known yet
    assert copos.violations(RunFacts(discrete=False, obs="guided", max_policy_lag=2))[0].startswith(
        "max_policy_lag must be 0 for copos")
    assert copos.violations(RunFacts(discrete=False, obs="guided", max_policy_lag=0)) == []


def test_naming_the_algorithms_imports_no_torch() -> None:
    code = "import sys; from pogrl.learner import registry; registry.names(); print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_a_plugin_that_cannot_be_imported_is_named() -> None:
    with pytest.raises(ValueError, match="plugins: cannot import 'no_such_plugin'"):
        registry.load_plugins(["no_such_plugin"])
