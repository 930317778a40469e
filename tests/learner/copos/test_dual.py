"""The COPOS dual: analytic gradients against finite differences, convexity, and the SLSQP solution
meeting the KL bound tightly (and the entropy bound) at the closed-form maximiser."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.special import log_softmax, softmax

from pogrl.learner.copos.dual import GaussianTerms, discrete_dual, gaussian_dual, gaussian_eta_floor, solve_dual

EPS = 0.01


def _discrete_sample(seed: int = 0, n: int = 40, actions: int = 4, scale: float = 1.0
                     ) -> tuple[np.ndarray, np.ndarray, float]:
    rng = np.random.default_rng(seed)
    log_pi = log_softmax(rng.normal(size=(n, actions)), axis=1)
    f_w = scale * rng.normal(size=(n, actions))
    entropy = float(-(np.exp(log_pi) * log_pi).sum(axis=1).mean())
    return f_w, log_pi, entropy


def _discrete_solution(f_w: np.ndarray, log_pi: np.ndarray, eta: float, omega: float) -> np.ndarray:
    return softmax((eta * log_pi + f_w) / (eta + omega), axis=1)


def _finite_difference(fn, x: np.ndarray, h: float = 1e-6) -> np.ndarray:  # type: ignore[no-untyped-def]
    return np.array([(fn(x + h * e)[0] - fn(x - h * e)[0]) / (2 * h) for e in np.eye(len(x))])


@pytest.mark.parametrize("point", [(0.7, 0.3), (2.0, 0.0), (0.05, 1.5)])
def test_discrete_dual_gradient_matches_finite_differences(point: tuple[float, float]) -> None:
    f_w, log_pi, entropy = _discrete_sample()
    fn = lambda x: discrete_dual(x, f_w, log_pi, entropy, EPS, 0.01)  # noqa: E731
    x = np.array(point)
    np.testing.assert_allclose(fn(x)[1], _finite_difference(fn, x), rtol=1e-5, atol=1e-7)


def test_discrete_dual_is_convex_on_a_grid() -> None:
    f_w, log_pi, entropy = _discrete_sample(seed=1)
    grid = np.linspace(0.05, 3.0, 12)
    values = np.array([[discrete_dual(np.array([e, o]), f_w, log_pi, entropy, EPS, 0.01)[0] for o in grid - 0.05]
                       for e in grid])
    h = grid[1] - grid[0]
    d2_eta = values[2:, 1:-1] - 2 * values[1:-1, 1:-1] + values[:-2, 1:-1]
    d2_omega = values[1:-1, 2:] - 2 * values[1:-1, 1:-1] + values[1:-1, :-2]
    cross = (values[2:, 2:] - values[2:, :-2] - values[:-2, 2:] + values[:-2, :-2]) / 4
    assert (d2_eta >= -1e-10).all()
    assert (d2_omega >= -1e-10).all()
    assert (d2_eta * d2_omega - cross**2 >= -1e-8 * h**2).all()  # the finite-difference Hessian is PSD


def test_discrete_solution_meets_the_kl_bound_tightly() -> None:
    f_w, log_pi, entropy = _discrete_sample(seed=2)
    beta_h = 1.0  # loose: only the KL bound is active
    eta, omega = solve_dual(lambda x: discrete_dual(x, f_w, log_pi, entropy, EPS, beta_h), (1.0, 0.5))
    p = _discrete_solution(f_w, log_pi, eta, omega)
    kl = (p * (np.log(p) - log_pi)).sum(axis=1).mean()
    assert omega == pytest.approx(0.0, abs=1e-8)
    assert kl == pytest.approx(EPS, rel=1e-3)


def test_discrete_solution_meets_an_active_entropy_bound() -> None:
    f_w, log_pi, entropy = _discrete_sample(seed=3, scale=0.2)
    beta_h = 0.002  # tight: the entropy bound binds before the KL bound
    eta, omega = solve_dual(lambda x: discrete_dual(x, f_w, log_pi, entropy, EPS, beta_h), (1.0, 0.5))
    p = _discrete_solution(f_w, log_pi, eta, omega)
    new_entropy = -(p * np.log(p)).sum(axis=1).mean()
    kl = (p * (np.log(p) - log_pi)).sum(axis=1).mean()
    assert omega > 0
    assert new_entropy == pytest.approx(entropy - beta_h, abs=1e-5)
    assert kl <= EPS * (1 + 1e-3)


def test_fixed_eta_refits_only_omega() -> None:
    f_w, log_pi, entropy = _discrete_sample(seed=3, scale=0.2)
    fn = lambda x: discrete_dual(x, f_w, log_pi, entropy, EPS, 0.002)  # noqa: E731
    eta, omega = solve_dual(fn, (1.0, 0.5), fixed_eta=0.3)
    assert eta == 0.3
    assert abs(fn(np.array([eta, omega]))[1][1]) < 1e-5 or omega == 0.0  # d/d omega = 0 at the refit
    assert solve_dual(fn, (1.0, 0.5), with_omega=False)[1] == 0.0


def _gaussian_terms(seed: int = 0, n: int = 30, features: int = 3, actions: int = 2, beta_part: bool = True
                    ) -> GaussianTerms:
    gen = torch.Generator().manual_seed(seed)
    d = torch.float64
    phi = torch.cat([torch.randn(n, features, generator=gen, dtype=d).tanh(), torch.ones(n, 1, dtype=d)], dim=1)
    prec = torch.tensor([1.5, 0.7], dtype=d)[:actions]
    kt = 0.3 * torch.randn(features + 1, actions, generator=gen, dtype=d)
    w_prec = 0.2 * torch.randn(actions, generator=gen, dtype=d)
    w_ktprec = 0.5 * torch.randn(features + 1, actions, generator=gen, dtype=d)
    wa = 0.3 * torch.randn(n, actions, generator=gen, dtype=d) if beta_part else torch.zeros(n, actions, dtype=d)
    return GaussianTerms(phi=phi, kt=kt, prec=prec, w_prec=w_prec, w_ktprec=w_ktprec, wa=wa)


def _gaussian_entropy(prec: torch.Tensor) -> float:
    return float((0.5 * torch.log(2 * torch.pi * torch.e / prec)).sum())


@pytest.mark.parametrize("point", [(0.8, 0.4), (3.0, 0.0)])
def test_gaussian_dual_gradient_matches_finite_differences(point: tuple[float, float]) -> None:
    terms = _gaussian_terms()
    entropy = _gaussian_entropy(terms.prec)
    fn = lambda x: gaussian_dual(x, terms, entropy, EPS, 0.05)  # noqa: E731
    x = np.array(point)
    np.testing.assert_allclose(fn(x)[1], _finite_difference(fn, x), rtol=1e-5, atol=1e-7)


def test_gaussian_solution_is_the_closed_form_maximiser_on_the_kl_bound() -> None:
    """pi*(a|s) ∝ pi_old^(eta/tau) exp(F_w/tau): precision Haa/tau, mean Haa^-1 ha(s)."""
    terms = _gaussian_terms(seed=1)
    entropy = _gaussian_entropy(terms.prec)
    beta_h = 5.0  # loose
    floor = gaussian_eta_floor(terms)
    eta, omega = solve_dual(lambda x: gaussian_dual(x, terms, entropy, EPS, beta_h), (0.5, 2.0), floor)
    tau = eta + omega
    haa = eta * terms.prec + terms.w_prec
    ha = terms.phi @ (eta * terms.kt * terms.prec + terms.w_ktprec) + terms.wa
    new_prec, new_mean = haa / tau, ha / haa
    old_mean = terms.phi @ terms.kt
    kl = 0.5 * (terms.prec / new_prec - 1 + torch.log(new_prec / terms.prec)).sum() + 0.5 * (
        (new_mean - old_mean) ** 2 * terms.prec).sum(dim=1).mean()  # KL(new || old), diagonal
    assert float(kl) == pytest.approx(EPS, rel=1e-3)


def test_gaussian_solution_meets_an_active_entropy_bound() -> None:
    terms = _gaussian_terms(seed=2)
    terms = GaussianTerms(terms.phi, terms.kt, terms.prec, terms.prec * 0.5, terms.w_ktprec * 0.01, terms.wa * 0.01)
    entropy = _gaussian_entropy(terms.prec)  # w_prec > 0 shrinks the variance: the entropy bound binds
    beta_h = 0.001
    eta, omega = solve_dual(lambda x: gaussian_dual(x, terms, entropy, EPS, beta_h), (0.5, 2.0),
                            gaussian_eta_floor(terms))
    new_prec = (eta * terms.prec + terms.w_prec) / (eta + omega)
    assert omega > 0
    assert _gaussian_entropy(new_prec) == pytest.approx(entropy - beta_h, abs=1e-5)


def test_gaussian_dual_refuses_a_non_positive_precision() -> None:
    terms = _gaussian_terms()
    terms = GaussianTerms(terms.phi, terms.kt, terms.prec, -terms.prec, terms.w_ktprec, terms.wa)
    assert gaussian_eta_floor(terms) > 1.0
    value, grad = gaussian_dual(np.array([0.5, 0.1]), terms, 1.0, EPS, 0.01)
    assert value == 1e6
    assert not grad.any()


def _variance_growing_terms() -> GaussianTerms:
    """w_prec < 0: the unconstrained step widens the policy, so an inequality bound is slack."""
    terms = _gaussian_terms(seed=3)
    return GaussianTerms(terms.phi, terms.kt, terms.prec, -0.2 * terms.prec, terms.w_ktprec * 0.01, terms.wa * 0.01)


def test_a_slack_entropy_bound_leaves_omega_at_zero() -> None:
    terms = _variance_growing_terms()
    entropy, beta_h = _gaussian_entropy(terms.prec), 0.05
    eta, omega = solve_dual(lambda x: gaussian_dual(x, terms, entropy, EPS, beta_h), (0.5, 2.0),
                            gaussian_eta_floor(terms))
    new_prec = (eta * terms.prec + terms.w_prec) / (eta + omega)
    assert omega == pytest.approx(0.0, abs=1e-8)
    assert _gaussian_entropy(new_prec) > entropy - beta_h + 1e-3


def test_an_exact_entropy_target_pushes_the_entropy_down_by_beta() -> None:
    """The reference's omega >= -100: a negative omega sharpens the policy to H_old - beta_h."""
    terms = _variance_growing_terms()
    entropy, beta_h = _gaussian_entropy(terms.prec), 0.05
    fn = lambda x: gaussian_dual(x, terms, entropy, EPS, beta_h)  # noqa: E731
    eta, omega = solve_dual(fn, (0.5, 2.0), gaussian_eta_floor(terms), omega_min=-100.0)
    new_prec = (eta * terms.prec + terms.w_prec) / (eta + omega)
    assert omega < 0 < eta + omega
    assert _gaussian_entropy(new_prec) == pytest.approx(entropy - beta_h, abs=1e-5)
    held, refit = solve_dual(fn, (0.5, 2.0), gaussian_eta_floor(terms), fixed_eta=eta, omega_min=-100.0)
    assert held == eta
    assert refit == pytest.approx(omega, rel=1e-4)
