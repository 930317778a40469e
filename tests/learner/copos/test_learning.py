"""COPOS learns: CartPole (discrete, full observation) through the real actor and learner cores,
a continuous bandit in the default suite, Pendulum behind the slow marker."""

from __future__ import annotations

import itertools

import pytest
import torch

from pogrl.learner.copos import COPOS, COPOSConfig
from tests.learner.trust_region import bandit
from tests.learner.trust_region.loop import layout_of, train

TOLERANCE = 1.5  # the final step may exceed the KL bound by this factor (see test_update)


def _check_trust_region(history: list[dict[str, float | None]], kl: float) -> None:
    for metrics in history:
        kl_value = metrics["policy/kl"]
        assert kl_value is not None
        assert metrics["trust/rejected"] == 1.0 or kl_value <= TOLERANCE * kl


def test_copos_improves_cartpole() -> None:
    torch.manual_seed(0)
    layout = layout_of("cartpole")
    steps = 20_000
    algo = COPOS(layout, COPOSConfig(batch_steps=2000, total_steps=steps))
    history = train("cartpole", algo, layout, steps, seed=0)
    first, last = history[0]["return_last40"], history[-1]["return_last40"]
    assert first is not None
    assert last is not None
    assert first < 40  # a near-uniform policy
    assert last > 2.5 * first
    _check_trust_region(history, algo.config.kl)


def test_continuous_copos_learns_a_bandit() -> None:
    torch.manual_seed(0)
    algo = COPOS(bandit.LAYOUT, COPOSConfig(batch_steps=1000, total_steps=12_000, hidden=(16,)))
    probe = bandit.contexts(2000, torch.Generator().manual_seed(99))
    before = bandit.mean_error(algo, probe)
    history = bandit.run(algo, iterations=12)
    assert bandit.mean_error(algo, probe) < 0.3 * before
    assert sum(m["trust/rejected"] for m in history) < 5
    for m in history:
        assert m["trust/rejected"] == 1.0 or m["policy/kl"] <= TOLERANCE * algo.config.kl


def _spread_reward(actions: torch.Tensor, inputs: torch.Tensor) -> torch.Tensor:
    """Rewards distance from the bandit's target: the gradient asks for more variance."""
    return -bandit.penalty(actions, inputs)


@pytest.mark.parametrize("exact", [False, True])
def test_exact_entropy_target_walks_the_entropy_down_even_against_the_gradient(exact: bool) -> None:
    """The reference's Gaussian schedule: H falls by beta_H per update; an inequality bound is slack here."""
    torch.manual_seed(0)
    config = COPOSConfig(batch_steps=1000, hidden=(16,), entropy_bound_continuous=0.02, entropy_exact_continuous=exact)
    history = bandit.run(COPOS(bandit.LAYOUT, config), iterations=6, reward=_spread_reward)
    assert all(m["trust/rejected"] == 0.0 for m in history)
    entropies = [m["policy/entropy"] for m in history]
    steps = [after - before for before, after in itertools.pairwise(entropies)]
    if exact:
        assert steps == pytest.approx([-0.02] * len(steps), abs=1e-3)
    else:
        assert all(step > 0 for step in steps)  # the policy widens, as the gradient asks


@pytest.mark.slow
def test_copos_improves_pendulum() -> None:
    torch.manual_seed(0)
    layout = layout_of("gym:Pendulum-v1")
    steps = 160_000
    algo = COPOS(layout, COPOSConfig(batch_steps=2000, total_steps=steps))
    history = train("gym:Pendulum-v1", algo, layout, steps, seed=0)
    first, last = history[0]["return_last40"], history[-1]["return_last40"]
    assert first is not None
    assert last is not None
    assert last > first + 300
    _check_trust_region(history, algo.config.kl)


@pytest.mark.slow
def test_copos_solves_cartpole_longer() -> None:
    torch.manual_seed(0)
    layout = layout_of("cartpole")
    steps = 60_000
    algo = COPOS(layout, COPOSConfig(batch_steps=2000, total_steps=steps))
    history = train("cartpole", algo, layout, steps, seed=0)
    last = history[-1]["return_last40"]
    assert last is not None
    assert last > 250
