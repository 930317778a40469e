"""ppo_loss on known ratios, and ppo_update moving a tiny policy the right way, deterministically."""

from __future__ import annotations

import copy
import math

import pytest
import torch

from pogrl.learner.ppo import PPO, ActorCritic, PPOConfig, ppo_loss, ppo_update
from pogrl.learner.ppo.learning import log_prob_entropy
from pogrl.learner.rollout import RolloutBatch
from pogrl.policy.history import HistoryLayout

LAYOUT = HistoryLayout(obs_dim=3, action_dim=2, discrete=True, length=2)
CONFIG = PPOConfig(batch_steps=16, minibatches=2, epochs=4, hidden=(16,), lr=1e-2)


def _model(config: PPOConfig = CONFIG, layout: HistoryLayout = LAYOUT, seed: int = 0) -> ActorCritic:
    torch.manual_seed(seed)
    return ActorCritic(layout, config)


def _batch(model: ActorCritic, n: int = 16, seed: int = 0, advantages: torch.Tensor | None = None) -> RolloutBatch:
    """A batch whose log_probs are the model's own (ratio 1)."""
    gen = torch.Generator().manual_seed(seed)
    inputs = torch.randn(n, model.spec.input_dim, generator=gen)
    if model.spec.kind == "categorical":
        actions = torch.randint(0, model.spec.action_dim, (n,), generator=gen)
    else:
        actions = torch.randn(n, model.spec.action_dim, generator=gen)
    with torch.no_grad():
        log_probs = model.policy.distribution(inputs).log_prob(actions)
    if advantages is None:
        advantages = torch.randn(n, generator=gen)
    returns = torch.randn(n, generator=gen)
    values, partial = torch.zeros(n), torch.zeros(n, dtype=torch.bool)
    return RolloutBatch(inputs, actions, log_probs, advantages, returns, values, partial)


@pytest.mark.parametrize("discrete", [True, False])
def test_ratio_one_gives_zero_policy_loss_kl_and_clipping(discrete: bool) -> None:
    layout = HistoryLayout(obs_dim=3, action_dim=2, discrete=discrete, length=2)
    model = _model(layout=layout)
    batch = _batch(model)
    loss, info = ppo_loss(model, batch, CONFIG)
    # normalised advantages have mean 0, so -mean(1 * A_norm) = 0
    assert info["loss/policy"] == pytest.approx(0.0, abs=1e-6)
    assert info["policy/kl"] == pytest.approx(0.0, abs=1e-7)
    assert info["policy/clip_fraction"] == 0.0
    with torch.no_grad():
        value_loss = (model.value(batch.inputs) - batch.returns).pow(2).mean().item()
    assert info["loss/value"] == pytest.approx(value_loss, rel=1e-6)
    assert loss.item() == pytest.approx(info["loss/policy"] + CONFIG.value_coef * value_loss, rel=1e-5, abs=1e-6)


def test_ratio_one_without_normalisation_is_minus_mean_advantage() -> None:
    config = PPOConfig(batch_steps=16, minibatches=2, hidden=(16,), normalize_advantages=False)
    model = _model(config)
    batch = _batch(model)
    _, info = ppo_loss(model, batch, config)
    assert info["loss/policy"] == pytest.approx(-batch.advantages.mean().item(), rel=1e-5)


def _with(batch: RolloutBatch, **fields: torch.Tensor) -> RolloutBatch:
    # not batch._replace: RolloutBatch overrides __len__ (samples), which NamedTuple._make trips on
    return RolloutBatch(**{**batch._asdict(), **fields})


def _shifted(batch: RolloutBatch, ratio: float, advantages: torch.Tensor) -> RolloutBatch:
    return _with(batch, log_probs=batch.log_probs - math.log(ratio), advantages=advantages)


def test_ratio_above_range_with_positive_advantages_is_clipped() -> None:
    config = PPOConfig(batch_steps=16, minibatches=2, hidden=(16,), normalize_advantages=False, clip=0.2)
    model = _model(config)
    advantages = torch.linspace(0.5, 2.0, 16)
    batch = _shifted(_batch(model), 2.0, advantages)
    loss, info = ppo_loss(model, batch, config)
    assert info["loss/policy"] == pytest.approx(-(1.2 * advantages).mean().item(), rel=1e-5)
    assert info["policy/clip_fraction"] == 1.0
    assert info["policy/kl"] == pytest.approx(1.0 - math.log(2.0), rel=1e-5)  # (r - 1) - log r at r = 2
    # the clipped term is constant: no gradient reaches the policy
    model.zero_grad()
    loss.backward()
    for param in model.policy.parameters():
        assert param.grad is None or torch.count_nonzero(param.grad) == 0


def test_ratio_above_range_with_negative_advantages_is_not_clipped() -> None:
    config = PPOConfig(batch_steps=16, minibatches=2, hidden=(16,), normalize_advantages=False, clip=0.2)
    model = _model(config)
    advantages = -torch.linspace(0.5, 2.0, 16)
    batch = _shifted(_batch(model), 2.0, advantages)
    _, info = ppo_loss(model, batch, config)
    assert info["loss/policy"] == pytest.approx(-(2.0 * advantages).mean().item(), rel=1e-5)  # pessimistic min


def test_ratio_below_range_with_negative_advantages_is_clipped() -> None:
    config = PPOConfig(batch_steps=16, minibatches=2, hidden=(16,), normalize_advantages=False, clip=0.2)
    model = _model(config)
    advantages = -torch.ones(16)
    batch = _shifted(_batch(model), 0.5, advantages)
    _, info = ppo_loss(model, batch, config)
    assert info["loss/policy"] == pytest.approx(0.8, rel=1e-5)  # -(0.8 * -1)
    assert info["policy/clip_fraction"] == 1.0


def _signed_batch(model: ActorCritic) -> RolloutBatch:
    """Action 0 is good (+1), action 1 is bad (-1); returns are fixed targets."""
    batch = _batch(model, n=32, seed=3)
    advantages = torch.where(batch.actions == 0, 1.0, -1.0)
    return _with(batch, advantages=advantages)


def test_update_raises_log_prob_of_positive_advantage_actions_and_lowers_loss() -> None:
    model = _model()
    optimizer = torch.optim.Adam(model.parameters(), lr=CONFIG.lr)
    batch = _signed_batch(model)
    loss_before, _ = ppo_loss(model, batch, CONFIG)
    metrics = ppo_update(model, optimizer, batch, CONFIG, torch.Generator().manual_seed(0))
    with torch.no_grad():
        new_log_probs = model.policy.distribution(batch.inputs).log_prob(batch.actions)
        loss_after, _ = ppo_loss(model, batch, CONFIG)
    good = batch.actions == 0
    assert good.any()
    assert not good.all()
    change = new_log_probs - batch.log_probs
    assert change[good].mean() > 0
    assert change[~good].mean() < 0
    assert loss_after.item() < loss_before.item()
    assert set(metrics) == {"loss/policy", "loss/value", "policy/entropy", "policy/kl", "policy/clip_fraction"}
    assert all(math.isfinite(v) for v in metrics.values())


def _run_update(seed: int) -> tuple[dict[str, float], list[torch.Tensor]]:
    model = _model(seed=0)
    optimizer = torch.optim.Adam(model.parameters(), lr=CONFIG.lr)
    metrics = ppo_update(model, optimizer, _signed_batch(model), CONFIG, torch.Generator().manual_seed(seed))
    return metrics, [p.detach().clone() for p in model.parameters()]


def test_update_is_deterministic_for_a_generator_seed() -> None:
    metrics_a, params_a = _run_update(7)
    metrics_b, params_b = _run_update(7)
    assert metrics_a == metrics_b
    for a, b in zip(params_a, params_b, strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=0)
    _, params_c = _run_update(8)  # another shuffle order gives other weights
    assert any(not torch.equal(a, c) for a, c in zip(params_a, params_c, strict=True))


def test_update_on_a_batch_smaller_than_minibatches() -> None:
    """The learner's last batch can be a single short chunk (fewer rows than minibatches)."""
    config = PPOConfig(batch_steps=16, minibatches=8, epochs=2, hidden=(16,))
    model = _model(config)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    batch = _batch(model, n=3)
    metrics = ppo_update(model, optimizer, batch, config, torch.Generator().manual_seed(0))
    assert all(math.isfinite(v) for v in metrics.values())
    assert all(torch.isfinite(p).all() for p in model.parameters())


def test_ppo_agent_state_dict_round_trip() -> None:
    torch.manual_seed(0)
    source = PPO(LAYOUT, CONFIG)
    batch = _signed_batch(source.model)
    source.update(batch, torch.Generator().manual_seed(0))
    torch.manual_seed(1)
    target = PPO(LAYOUT, CONFIG)
    target.load_state_dict(copy.deepcopy(source.state_dict()))  # as if saved and loaded: no shared storage
    with torch.no_grad():
        torch.testing.assert_close(target.values(batch.inputs), source.values(batch.inputs), rtol=0, atol=0)
    # the optimiser state travels too: the next update is the same on both
    a = source.update(batch, torch.Generator().manual_seed(5))
    b = target.update(batch, torch.Generator().manual_seed(5))
    assert a == b


@pytest.mark.parametrize(("discrete", "obs_norm"), [(True, False), (False, False), (True, True), (False, True)])
def test_closed_form_log_probs_and_entropy_are_the_distributions(discrete: bool, obs_norm: bool) -> None:
    layout = HistoryLayout(obs_dim=3, action_dim=2, discrete=discrete, length=2)
    model = _model(PPOConfig(batch_steps=16, minibatches=2, hidden=(16,), obs_norm=obs_norm), layout)
    with torch.no_grad():
        if not discrete:
            model.policy.log_std.copy_(torch.tensor([-0.7, 0.4]))  # unequal widths: a per-dim slip would show
        if obs_norm:
            model.policy.obs_mean.copy_(torch.linspace(-1.0, 1.0, layout.input_dim))
            model.policy.obs_std.copy_(torch.linspace(0.5, 2.0, layout.input_dim))
    batch = _batch(model, n=32)
    log_probs, entropy = log_prob_entropy(model.policy, batch.inputs, batch.actions)
    dist = model.policy.distribution(batch.inputs)
    torch.testing.assert_close(log_probs, dist.log_prob(batch.actions), rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(entropy, dist.entropy(), rtol=1e-5, atol=1e-6)


def test_closed_form_log_probs_carry_the_gradient_of_the_distributions() -> None:
    layout = HistoryLayout(obs_dim=3, action_dim=2, discrete=False, length=2)
    model = _model(layout=layout)
    batch = _batch(model, n=32)
    grads = []
    for closed_form in (True, False):
        model.zero_grad()
        if closed_form:
            log_probs, entropy = log_prob_entropy(model.policy, batch.inputs, batch.actions)
        else:
            dist = model.policy.distribution(batch.inputs)
            log_probs, entropy = dist.log_prob(batch.actions), dist.entropy()
        (log_probs.mean() + entropy.mean()).backward()
        grads.append([p.grad.clone() for p in model.policy.parameters() if p.grad is not None])
    assert len(grads[0]) == len(grads[1]) == len(list(model.policy.parameters()))
    for a, b in zip(*grads, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-7)


def test_ppo_refuses_a_squashed_policy() -> None:
    from pogrl.policy.networks import PolicyNet
    from pogrl.proto import PolicySpec

    policy = PolicyNet(PolicySpec(kind="squashed_gaussian", input_dim=4, action_dim=1, hidden=[8], activation="relu"))
    with pytest.raises(ValueError, match="categorical or Gaussian"):
        log_prob_entropy(policy, torch.zeros(2, 4), torch.zeros(2, 1))
