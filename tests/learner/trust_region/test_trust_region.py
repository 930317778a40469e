"""Known answers for the shared trust-region pieces: CG, the Fisher-vector product, flat vectors,
the backtracking line search and value fitting."""

from __future__ import annotations

import pytest
import torch
from torch.nn.utils import parameters_to_vector, vector_to_parameters

from pogrl.learner.trust_region import (
    FlatPolicy,
    backtracking_line_search,
    conjugate_gradient,
    fisher_vector_product,
    fit_value,
    mean_kl,
    old_distribution,
    standardize,
    unflatten,
)
from pogrl.policy.networks import PolicyNet, ValueNet
from pogrl.proto import PolicySpec


def _policy(kind: str, seed: int = 0, hidden: tuple[int, ...] = (4,)) -> PolicyNet:
    torch.manual_seed(seed)
    policy = PolicyNet(PolicySpec(kind=kind, input_dim=3, action_dim=2, hidden=list(hidden), activation="tanh"))
    with torch.no_grad():  # move away from the near-uniform initialisation so the KL has curvature everywhere
        policy.body[-1].weight.normal_(0.0, 0.5)
        if kind == "gaussian":
            policy.log_std.copy_(torch.tensor([-0.3, 0.2]))
    return policy


def test_conjugate_gradient_solves_an_spd_system() -> None:
    gen = torch.Generator().manual_seed(0)
    a = torch.randn(6, 6, generator=gen, dtype=torch.float64)
    matrix = a @ a.T + 0.5 * torch.eye(6, dtype=torch.float64)
    b = torch.randn(6, generator=gen, dtype=torch.float64)
    x = conjugate_gradient(lambda v: matrix @ v, b, iters=6)
    torch.testing.assert_close(x, torch.linalg.solve(matrix, b), atol=1e-8, rtol=1e-8)


def test_conjugate_gradient_stops_at_a_zero_residual() -> None:
    x = conjugate_gradient(lambda v: 2.0 * v, torch.zeros(3, dtype=torch.float64), iters=10)
    assert torch.equal(x, torch.zeros(3, dtype=torch.float64))


@pytest.mark.parametrize("kind", ["categorical", "gaussian"])
def test_fisher_vector_product_is_the_kl_hessian_times_v_plus_damping(kind: str) -> None:
    policy = _policy(kind)
    flat = FlatPolicy(policy)
    inputs = torch.randn(20, 3, generator=torch.Generator().manual_seed(1))
    x0 = flat.get()
    with torch.no_grad():
        old = old_distribution(flat.distribution(x0, inputs))

    def kl(x: torch.Tensor) -> torch.Tensor:
        return mean_kl(old, flat.distribution(x, inputs))

    hessian = torch.autograd.functional.hessian(kl, x0)
    v = torch.randn(x0.numel(), generator=torch.Generator().manual_seed(2))
    product = fisher_vector_product(kl, x0, damping=0.1)
    torch.testing.assert_close(product(v), hessian @ v + 0.1 * v, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(product(2.0 * v), 2.0 * (hessian @ v + 0.1 * v), atol=1e-5, rtol=1e-4)  # reusable


@pytest.mark.parametrize("kind", ["categorical", "gaussian"])
def test_flat_policy_is_the_policy_net_as_a_function_of_one_vector(kind: str) -> None:
    policy = _policy(kind)
    flat = FlatPolicy(policy)
    inputs = torch.randn(5, 3)
    dist, same = policy.distribution(inputs), flat.distribution(flat.get(), inputs)
    actions = dist.sample()
    torch.testing.assert_close(same.log_prob(actions), dist.log_prob(actions))
    shifted = flat.get() + 0.1
    flat.set(shifted)
    torch.testing.assert_close(flat.get(), shifted)
    assert [name for name, _ in policy.named_parameters()] == flat.names


def test_flat_policy_set_copies_the_vector() -> None:
    """vector_to_parameters makes the parameters views of the vector it gets: set hands it a copy."""
    flat = FlatPolicy(_policy("gaussian"))
    vector = flat.get() + 0.1
    flat.set(vector)
    vector.zero_()
    assert flat.get().abs().min() > 0


def test_unflatten_is_the_inverse_of_torchs_flat_vectors() -> None:
    params = [torch.nn.Parameter(torch.randn(2, 3)), torch.nn.Parameter(torch.randn(4))]
    vector = parameters_to_vector(params).detach()
    assert vector.shape == (10,)
    parts = unflatten(vector * 2, [p.shape for p in params])
    assert [p.shape for p in parts] == [torch.Size([2, 3]), torch.Size([4])]
    for part, param in zip(parts, params, strict=True):
        torch.testing.assert_close(part, param.detach() * 2)
    vector_to_parameters(vector * 2, params)
    torch.testing.assert_close(parameters_to_vector(params), vector * 2)
    with pytest.raises(ValueError, match="entries"):
        unflatten(torch.zeros(9), [p.shape for p in params])


def test_standardize() -> None:
    out = standardize(torch.tensor([1.0, 2.0, 3.0, 6.0]))
    assert abs(out.mean().item()) < 1e-6
    assert abs(out.std().item() - 1.0) < 1e-5


def _quadratic(x: torch.Tensor) -> tuple[float, float]:
    """surrogate x_0, KL |x|^2 / 2."""
    return float(x[0]), float(0.5 * (x * x).sum())


def test_backtracking_accepts_the_first_step_inside_the_bound() -> None:
    start, full = torch.zeros(2), torch.tensor([1.0, 0.0])
    result = backtracking_line_search(_quadratic, start, full, 0.0, max_kl=0.02, max_steps=10)
    # KL of the k-th try (fraction 0.5^(k-1)) is 0.5 * 0.25^(k-1): 0.5, 0.125, 0.03125, 0.0078125
    assert result.steps == 4
    assert result.params is not None
    torch.testing.assert_close(result.params, torch.tensor([0.125, 0.0]))


def test_backtracking_rejects_when_the_surrogate_never_improves() -> None:
    result = backtracking_line_search(_quadratic, torch.zeros(2), torch.tensor([-1.0, 0.0]), 0.0, max_kl=10.0)
    assert result.params is None
    assert result.steps == 10


def test_fit_value_reduces_the_regression_error() -> None:
    torch.manual_seed(0)
    value = ValueNet(3, (16,), "tanh")
    gen = torch.Generator().manual_seed(0)
    inputs = torch.randn(256, 3, generator=gen)
    targets = inputs @ torch.tensor([1.0, -2.0, 0.5])
    before = (value(inputs) - targets).pow(2).mean().item()
    optimizer = torch.optim.Adam(value.parameters(), lr=1e-2)
    fit_value(value, optimizer, inputs, targets, epochs=20, minibatch=64, generator=gen)
    after = (value(inputs) - targets).pow(2).mean().item()
    assert after < 0.2 * before
