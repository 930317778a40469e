"""The COPOS dual over eta (KL multiplier) and omega (entropy multiplier), and its minimisation.

For the problem  max_pi E_s E_pi[F_w(s, a)]  s.t.  E_s KL(pi || pi_old) <= eps,
E_s H(pi) >= H_old - beta_h,  the maximiser is pi ∝ pi_old^(eta/(eta+omega)) exp(F_w/(eta+omega))
and the dual is  g(eta, omega) = eta eps + omega (beta_h - H_old) + E_s[(eta+omega) log Z(s)].
Its gradient is (eps - KL(pi*||pi_old), beta_h - H_old + H(pi*)) (envelope theorem).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import torch

DualFn = Callable[[np.ndarray], tuple[float, np.ndarray]]
_INVALID = (1e6, np.zeros(2))  # the reference's answer for an invalid (eta, omega)


def discrete_dual(x: np.ndarray, f_w: np.ndarray, log_pi: np.ndarray, old_entropy: float, eps: float,
                  beta_h: float) -> tuple[float, np.ndarray]:
    """Value and analytic gradient for a softmax policy; f_w (F_w(s, a)) and log_pi are [n, A] (float64)."""
    eta, omega = float(x[0]), float(x[1])
    tau = eta + omega
    if eta <= 0 or tau <= 0:
        return _INVALID
    z = (eta * log_pi + f_w) / tau
    top = z.max(axis=1, keepdims=True)
    e = np.exp(z - top)
    total = e.sum(axis=1)
    lse = top[:, 0] + np.log(total)
    p = e / total[:, None]
    expected_z = np.einsum("ij,ij->i", p, z)
    value = eta * eps + omega * (beta_h - old_entropy) + tau * lse.mean()
    d_eta = eps + (lse + np.einsum("ij,ij->i", p, log_pi) - expected_z).mean()
    d_omega = beta_h - old_entropy + (lse - expected_z).mean()
    return float(value), np.array([d_eta, d_omega])


@dataclass(frozen=True)
class GaussianTerms:
    """What the Gaussian dual needs, float64 (h' = features + 1 for the constant feature).

    F_w(s, a) = -a^T Waa a / 2 + a^T (Wsa^T phi(s) + wa(s)) + c(s) with Waa = diag(w_prec).
    """

    phi: torch.Tensor  # [n, h'] features [phi_beta(s), 1]
    kt: torch.Tensor  # [h', a] mean matrix K^T (mean = phi K^T)
    prec: torch.Tensor  # [a] precision diagonal
    w_prec: torch.Tensor  # [a] the precision part of w_theta
    w_ktprec: torch.Tensor  # [h', a] the K^T precision part of w_theta (Wsa)
    wa: torch.Tensor  # [n, a] (d phi / d beta w_beta) K^T precision


def gaussian_dual_value(eta: torch.Tensor, omega: torch.Tensor, t: GaussianTerms, old_entropy: float, eps: float,
                        beta_h: float) -> torch.Tensor:
    """The dual after completing the square in a (the reference's eta_omega_dual, diagonal case)."""
    tau = eta + omega
    phikt = t.phi @ t.kt  # old means [n, a]
    ha = t.phi @ (eta * t.kt * t.prec + t.w_ktprec) + t.wa  # linear term of the exponent (times tau)
    hss = eta * (phikt * phikt * t.prec).sum(dim=1)
    haa = eta * t.prec + t.w_prec  # quadratic term (times tau), diagonal
    two_pi = 2.0 * torch.pi
    term_old = -0.5 * eta * torch.log(two_pi / t.prec).sum()  # normaliser of pi_old^eta
    term_new = 0.5 * tau * torch.log(two_pi * tau / haa).sum()  # normaliser after completing the square
    quad = 0.5 * ((ha * ha / haa).sum(dim=1) - hss)
    return eta * eps + omega * (beta_h - old_entropy) + term_old + term_new + quad.mean()


def gaussian_dual(x: np.ndarray, t: GaussianTerms, old_entropy: float, eps: float, beta_h: float
                  ) -> tuple[float, np.ndarray]:
    """Value and autograd gradient; invalid where eta + w_prec/prec leaves the precision non-positive."""
    eta = torch.tensor(float(x[0]), dtype=torch.float64, requires_grad=True)
    omega = torch.tensor(float(x[1]), dtype=torch.float64, requires_grad=True)
    if eta.item() <= 0 or (eta + omega).item() <= 0 or bool((eta * t.prec + t.w_prec <= 0).any()):
        return _INVALID
    value = gaussian_dual_value(eta, omega, t, old_entropy, eps, beta_h)
    d_eta, d_omega = torch.autograd.grad(value, (eta, omega))
    return float(value.detach()), np.array([d_eta.item(), d_omega.item()])


def gaussian_eta_floor(t: GaussianTerms) -> float:
    """The smallest eta keeping eta * prec + w_prec positive (the new precision), with a margin."""
    floor = float((-t.w_prec / t.prec).max().clamp(min=0.0))
    return floor * (1.0 + 1e-6) + 1e-8


def solve_dual(fn: DualFn, start: tuple[float, float], eta_floor: float = 1e-12, fixed_eta: float | None = None,
               with_omega: bool = True, omega_min: float = 0.0) -> tuple[float, float]:
    """Minimise the dual with SLSQP: bounds eta > eta_floor, omega >= omega_min.

    `fixed_eta` holds eta and fits omega only (the reference's omega re-fit after the eta line
    search); `with_omega=False` (no entropy bound) holds omega at 0 and fits eta only. A negative
    `omega_min` turns the entropy bound into an equality wherever the unconstrained step would keep
    more entropy (the reference's Gaussian dual); eta + omega stays positive.
    """
    eta0 = max(start[0], 2.0 * eta_floor)
    omega0 = start[1] if with_omega else 0.0

    def guarded(x: np.ndarray) -> tuple[float, np.ndarray]:
        value, grad = fn(x)
        return (value, grad) if np.isfinite(value) and np.all(np.isfinite(grad)) else _INVALID

    if fixed_eta is not None:
        if not with_omega:
            return fixed_eta, 0.0

        def of_omega(y: np.ndarray) -> tuple[float, np.ndarray]:
            value, grad = guarded(np.array([fixed_eta, y[0]]))
            return value, grad[1:]

        res = scipy.optimize.minimize(of_omega, [omega0], method="SLSQP", jac=True, bounds=[(omega_min, None)],
                                      options={"ftol": 1e-16})
        return fixed_eta, _keep_tau_positive(fixed_eta, float(res.x[0]))
    if not with_omega:

        def of_eta(y: np.ndarray) -> tuple[float, np.ndarray]:
            value, grad = guarded(np.array([y[0], 0.0]))
            return value, grad[:1]

        res = scipy.optimize.minimize(of_eta, [eta0], method="SLSQP", jac=True, bounds=[(eta_floor, None)],
                                      options={"ftol": 1e-12})
        return float(res.x[0]), 0.0
    res = scipy.optimize.minimize(guarded, [eta0, omega0], method="SLSQP", jac=True,
                                  bounds=[(eta_floor, None), (omega_min, None)], options={"ftol": 1e-12})
    return float(res.x[0]), _keep_tau_positive(float(res.x[0]), float(res.x[1]))


def _keep_tau_positive(eta: float, omega: float) -> float:
    """omega, raised where eta + omega <= 0 (the reference: omega = 1e-6 - eta)."""
    return omega if eta + omega > 0 else 1e-6 - eta
