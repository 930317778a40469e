"""The update's fast formulation against the plain one, and its bfloat16 matmuls against float32."""

from __future__ import annotations

import pytest
import torch

from pogrl.learner.replay import ReplayBatch
from pogrl.learner.sac import SAC, QEnsemble, SACConfig, actor_loss, critic_loss, critic_target
from pogrl.learner.sac.networks import float32_layer
from pogrl.policy.history import HistoryLayout

LAYOUT = HistoryLayout(obs_dim=5, action_dim=2, discrete=False, length=2)  # input_dim 14
CONFIG = SACConfig(hidden=(32, 32), batch_size=64, learning_starts=0)


def _batch(n: int = 64, seed: int = 3) -> ReplayBatch:
    g = torch.Generator().manual_seed(seed)
    inputs, next_inputs = torch.randn(n, LAYOUT.input_dim, generator=g), torch.randn(n, LAYOUT.input_dim, generator=g)
    actions = torch.rand(n, 2, generator=g) * 2 - 1
    terminated = (torch.rand(n, generator=g) < 0.2).float()
    return ReplayBatch(inputs, actions, torch.randn(n, generator=g), next_inputs, terminated,
                       torch.zeros(n, dtype=torch.bool), inputs, next_inputs)


def plain_q(critic: QEnsemble, inputs: torch.Tensor, actions: torch.Tensor, params: list[torch.Tensor]) -> torch.Tensor:
    """The textbook ensemble: [history, action] concatenated, every layer one baddbmm, bias inside."""
    x = torch.cat([inputs, actions], -1).expand(critic.members, -1, -1)
    for i in range(len(params) // 2):
        x = torch.baddbmm(params[2 * i + 1], torch.relu(x) if i else x, params[2 * i])
    return x.squeeze(-1)


def plain_grads(sac: SAC, batch: ReplayBatch, noise: torch.Tensor) -> list[torch.Tensor]:
    """Gradients of both losses with Q(s, a) and Q(s, pi(s)) evaluated separately, from scratch."""
    n, alpha = len(batch), sac.log_alpha.detach().exp()
    target = critic_target(sac.policy, sac.critic_target, batch.next_inputs, batch.next_inputs, batch.rewards,
                           batch.terminated, alpha, sac.config.gamma, noise[n:])
    online = sac.critic.params()
    q = plain_q(sac.critic, batch.inputs, batch.actions, online)
    pi_actions, log_probs = sac.policy.squashed_sample(batch.inputs, noise[:n])
    q_pi = plain_q(sac.critic, batch.inputs, pi_actions, [t.detach() for t in online])
    params = [*sac.policy.parameters(), *online]
    return list(torch.autograd.grad(critic_loss(q, target) + actor_loss(log_probs, q_pi, alpha), params))


def _grads(sac: SAC, batch: ReplayBatch, noise: torch.Tensor) -> list[torch.Tensor]:
    sac._losses_and_grads(batch, noise, sac.log_alpha.detach().exp())
    return [p.grad.clone() for p in [*sac.policy.parameters(), *sac.critic.params()] if p.grad is not None]


def test_shared_features_and_bias_after_the_matmul_give_the_plain_gradients() -> None:
    torch.manual_seed(0)
    sac, batch = SAC(LAYOUT, CONFIG), _batch()
    noise = torch.randn(2 * len(batch), 2)
    got, want = _grads(sac, batch, noise), plain_grads(sac, batch, noise)
    assert len(got) == len(want) == 12  # every policy and critic tensor has its gradient
    for g, w in zip(got, want, strict=True):
        torch.testing.assert_close(g, w, rtol=1e-5, atol=1e-6)
    assert any(g.abs().sum() > 0 for g in got[:6])  # the policy's
    assert any(g.abs().sum() > 0 for g in got[6:])  # the critics'


def test_bfloat16_matmuls_stay_near_float32() -> None:
    torch.manual_seed(0)
    sac32 = SAC(LAYOUT, CONFIG)
    sac16 = SAC(LAYOUT, SACConfig(hidden=(32, 32), batch_size=64, learning_starts=0, matmul_dtype="bfloat16"))
    sac16.load_state_dict(sac32.state_dict())
    batch = _batch()
    out32, out16 = sac32.update(batch), sac16.update(batch)  # same seed: the same noise
    for name, value in out32.items():
        assert out16[name] == pytest.approx(value, rel=2e-2, abs=2e-3), name
    for a, b in zip(sac32.optimizer.param_groups[0]["params"], sac16.optimizer.param_groups[0]["params"], strict=True):
        assert a.dtype == b.dtype == torch.float32  # master weights and optimiser state stay float32
        cosine = torch.nn.functional.cosine_similarity(a.grad.flatten(), b.grad.flatten(), 0)
        assert cosine > 0.99
    assert not all(torch.equal(a.grad, b.grad) for a, b in zip(sac32.critic.parameters(), sac16.critic.parameters(),
                                                               strict=True))  # bfloat16 did run


def test_q_values_of_hundreds_keep_float32_resolution_under_bfloat16() -> None:
    torch.manual_seed(0)
    critic = QEnsemble(LAYOUT.input_dim, 2, (32, 32), "relu")
    with torch.no_grad():
        critic.biases[-1].fill_(300.0)  # bfloat16 spaces values 2 apart here
    inputs, actions = torch.randn(64, LAYOUT.input_dim), torch.rand(64, 2)
    exact = critic(inputs, actions)
    with torch.autocast("cpu", torch.bfloat16):
        q = critic(inputs, actions)
    assert q.dtype == torch.float32
    assert (q - exact).abs().max() < 0.25  # a bfloat16 output layer would be off by up to 1
    assert exact.std() < 2.0  # the spread lies below bfloat16's spacing: rounding would have shown


def test_float32_layer_ignores_the_autocast() -> None:
    x, w, b = torch.randn(2, 4, 8), torch.randn(2, 8, 1), torch.randn(2, 1, 1)
    with torch.autocast("cpu", torch.bfloat16):
        assert torch.baddbmm(b, x, w).dtype == torch.bfloat16
        out = float32_layer(b, x.bfloat16(), w)
    assert out.dtype == torch.float32
    torch.testing.assert_close(out, torch.baddbmm(b, x.bfloat16().float(), w))


def test_unknown_matmul_dtype_is_rejected() -> None:
    with pytest.raises(ValueError, match="matmul_dtype"):
        SACConfig(matmul_dtype="float16")  # type: ignore[arg-type]
