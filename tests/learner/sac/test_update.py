"""SAC's update against hand computations on tiny fixed networks."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from pogrl.learner.replay import ReplayBatch
from pogrl.learner.sac import SAC, QEnsemble, SACConfig, critic_target, polyak_update
from pogrl.policy.history import HistoryLayout

LAYOUT = HistoryLayout(obs_dim=2, action_dim=2, discrete=False, length=1)  # input_dim 5
TINY = SACConfig(hidden=(3,), batch_size=8, learning_starts=0, init_alpha=0.7, gamma=0.9, tau=0.1)
LOW, HIGH = np.array([-1.0, -3.0]), np.array([1.0, 1.0])


def _sac(config: SACConfig = TINY, seed: int = 0) -> SAC:
    torch.manual_seed(seed)
    sac = SAC(LAYOUT, config, LOW, HIGH, seed=seed)
    with torch.no_grad():  # make the policy's spread and the target critics distinct from the defaults
        sac.policy.body[-1].weight.normal_(0.0, 0.5)
        for t in sac.critic_target.params():
            t.add_(0.1 * torch.randn_like(t))
    return sac


def _batch(n: int = 8, seed: int = 1) -> ReplayBatch:
    g = torch.Generator().manual_seed(seed)
    inputs = torch.randn(n, LAYOUT.input_dim, generator=g)
    next_inputs = torch.randn(n, LAYOUT.input_dim, generator=g)
    actions = torch.rand(n, 2, generator=g) * 2 - 1
    rewards = torch.randn(n, generator=g)
    terminated = (torch.arange(n) % 3 == 0).float()
    return ReplayBatch(inputs, actions, rewards, next_inputs, terminated, torch.zeros(n, dtype=torch.bool),
                       inputs, next_inputs)


def _np(t: torch.Tensor) -> np.ndarray:
    return t.detach().double().numpy()


def hand_policy(sac: SAC, inputs: torch.Tensor, noise: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """The squashed Gaussian by hand (float64 numpy): actions and log pi."""
    w0, b0 = _np(sac.policy.body[0].weight), _np(sac.policy.body[0].bias)
    w1, b1 = _np(sac.policy.body[2].weight), _np(sac.policy.body[2].bias)
    h = np.maximum(_np(inputs) @ w0.T + b0, 0.0)
    out = h @ w1.T + b1
    mean, log_std = out[:, :2], np.clip(out[:, 2:], -20, 2)
    eps = _np(noise)
    u = mean + np.exp(log_std) * eps
    scale, bias = (HIGH - LOW) / 2, (HIGH + LOW) / 2
    log_pi = (-0.5 * eps**2 - log_std - 0.5 * math.log(2 * math.pi) - np.log(scale * (1 - np.tanh(u) ** 2))).sum(1)
    return np.tanh(u) * scale + bias, log_pi


def hand_q(critic: QEnsemble, inputs: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """[2, n] Q values by hand, one member at a time."""
    x = np.concatenate([inputs, actions], 1)
    w0, b0, w1, b1 = (_np(t) for t in critic.params())
    return np.stack([np.maximum(x @ w0[i] + b0[i], 0.0) @ w1[i] + b1[i] for i in range(2)])[..., 0]


def test_critic_target_is_the_soft_bellman_backup() -> None:
    sac, batch = _sac(), _batch()
    noise = torch.randn(8, 2)
    alpha = 0.7
    got = critic_target(sac.policy, sac.critic_target, batch.next_inputs, batch.next_inputs, batch.rewards,
                        batch.terminated, alpha, 0.9, noise)
    a_next, log_pi = hand_policy(sac, batch.next_inputs, noise)
    q_next = hand_q(sac.critic_target, _np(batch.next_inputs), a_next).min(0)
    want = _np(batch.rewards) + 0.9 * (1 - _np(batch.terminated)) * (q_next - alpha * log_pi)
    np.testing.assert_allclose(_np(got), want, rtol=1e-5, atol=1e-5)
    assert (batch.terminated == 1).any()  # the terminated rows are just r


def test_update_uses_that_target_and_reports_the_hand_losses() -> None:
    sac, batch = _sac(), _batch()
    noise = torch.empty(16, 2).normal_(generator=torch.Generator().set_state(sac.generator.get_state()))
    alpha = sac.alpha
    a_next, log_next = hand_policy(sac, batch.next_inputs, noise[8:])
    y = _np(batch.rewards) + 0.9 * (1 - _np(batch.terminated)) * (
        hand_q(sac.critic_target, _np(batch.next_inputs), a_next).min(0) - alpha * log_next
    )
    q = hand_q(sac.critic, _np(batch.inputs), _np(batch.actions))
    a_pi, log_pi = hand_policy(sac, batch.inputs, noise[:8])
    q_pi = hand_q(sac.critic, _np(batch.inputs), a_pi).min(0)
    out = sac.update(batch)
    assert out["loss/critic"] == pytest.approx(0.5 * ((q - y) ** 2).mean(1).sum(), rel=1e-5)
    assert out["loss/actor"] == pytest.approx((alpha * log_pi - q_pi).mean(), rel=1e-5, abs=1e-6)
    assert out["sac/entropy"] == pytest.approx(-log_pi.mean(), rel=1e-5, abs=1e-6)
    assert out["sac/q_mean"] == pytest.approx(q.mean(), rel=1e-5, abs=1e-6)
    assert out["sac/alpha"] == pytest.approx(0.7, rel=1e-6)
    assert out["loss/alpha"] == pytest.approx(-math.log(0.7) * (log_pi.mean() - 2.0), rel=1e-5)


def test_targets_move_by_tau_toward_the_updated_critics() -> None:
    sac = _sac()
    before = [t.detach().clone() for t in sac.critic_target.params()]
    sac.update(_batch())
    for old, new, online in zip(before, sac.critic_target.params(), sac.critic.params(), strict=True):
        torch.testing.assert_close(new, 0.9 * old + 0.1 * online.detach())
    target, online = [torch.zeros(3)], [torch.ones(3)]
    polyak_update(target, online, 0.005)
    torch.testing.assert_close(target[0], torch.full((3,), 0.005))


@pytest.mark.parametrize(("target_entropy", "direction"), [(-10.0, -1), (10.0, 1)])
def test_temperature_falls_when_entropy_is_above_target(target_entropy: float, direction: int) -> None:
    sac = _sac(SACConfig(hidden=(3,), batch_size=8, learning_starts=0, target_entropy=target_entropy))
    before = sac.alpha
    for _ in range(3):
        out = sac.update(_batch())
    assert (out["sac/entropy"] > target_entropy) == (direction < 0)
    assert np.sign(sac.alpha - before) == direction


def test_default_target_entropy_and_settings() -> None:
    sac = SAC(LAYOUT, SACConfig())
    assert sac.target_entropy == -2.0
    c = SACConfig()
    assert (c.hidden, c.lr, c.batch_size, c.gamma, c.tau, c.updates_per_step, c.learning_starts, c.buffer_size) == (
        (256, 256), 3e-4, 256, 0.99, 0.005, 1.0, 100, 500_000
    )
    assert sac.spec.kind == "squashed_gaussian"
    assert sac.spec.activation == "relu"


def test_discrete_layout_is_rejected() -> None:
    with pytest.raises(ValueError, match="continuous"):
        SAC(HistoryLayout(obs_dim=4, action_dim=3, discrete=True), SACConfig())


def test_updates_due_follows_updates_per_step_after_learning_starts() -> None:
    sac = SAC(LAYOUT, SACConfig(hidden=(3,), learning_starts=100, updates_per_step=0.5, batch_size=8))
    assert sac.updates_due(100) == 0
    assert sac.updates_due(104) == 2
    sac.update(_batch())
    assert sac.updates_due(104) == 1
    assert sac.updates_due(110) == 4


def test_asymmetric_critic_reads_the_critic_inputs() -> None:
    sac = _sac(SACConfig(hidden=(3,), batch_size=8, learning_starts=0, critic_view="full"))
    batch = _batch()
    other = _batch(seed=9)
    mixed = batch._replace(critic_inputs=other.inputs, critic_next_inputs=other.next_inputs)
    q = hand_q(sac.critic, _np(other.inputs), _np(batch.actions))
    out = sac.update(mixed)
    assert out["sac/q_mean"] == pytest.approx(q.mean(), rel=1e-5, abs=1e-6)


def test_state_dict_round_trip_continues_identically() -> None:
    a, b = _sac(seed=0), _sac(seed=1)
    for _ in range(3):
        a.update(_batch())
    b.load_state_dict(a.state_dict())
    for _ in range(2):
        out_a, out_b = a.update(_batch(seed=5)), b.update(_batch(seed=5))
        assert out_a == out_b
    for x, y in zip(a.state_dict()["critic_target"].values(), b.state_dict()["critic_target"].values(), strict=True):
        torch.testing.assert_close(x, y, rtol=0, atol=0)
    assert a.num_updates == b.num_updates == 5


def test_fused_critic_equals_two_separate_mlps() -> None:
    torch.manual_seed(0)
    critic = QEnsemble(5, 2, (4, 4), "relu")
    x, a = torch.randn(6, 5), torch.randn(6, 2)
    w = critic.params()
    for i in range(2):
        h = torch.cat([x, a], 1)
        for k in range(3):
            h = h @ w[2 * k][i] + w[2 * k + 1][i]
            if k < 2:
                h = torch.relu(h)
        torch.testing.assert_close(critic(x, a)[i], h[:, 0])


def test_to_the_device_it_is_on_changes_nothing() -> None:
    a, b = _sac(seed=0), _sac(seed=0)
    a.update(_batch())
    b.update(_batch())
    assert b.to("cpu") is b
    assert a.update(_batch(seed=3)) == b.update(_batch(seed=3))

