"""From the compatible natural gradient w to the inputs of the COPOS dual.

w = F^-1 g (computed in trust_region.natural_gradient on the compatible parameters [beta, theta])
defines the compatible value function F_w(s, a) = w^T grad log pi(a|s); the dual needs it in a
closed form per action space.
"""

from __future__ import annotations

from functools import partial

import torch

from pogrl.learner.copos.dual import DualFn, GaussianTerms, discrete_dual, gaussian_dual, gaussian_eta_floor
from pogrl.learner.copos.networks import DiscreteCompatible, GaussianCompatible
from pogrl.learner.trust_region.natural_gradient import TrustProblem


def discrete_dual_fn(comp: DiscreteCompatible, problem: TrustProblem, w: torch.Tensor, eps: float,
                     beta_h: float) -> tuple[DualFn, float]:
    """The softmax dual on the batch: F_w over every action (a JVP of the logits), log pi_old."""
    f_w = comp.compatible_values(problem.x0, problem.inputs, w).double().numpy()
    with torch.no_grad():
        log_pi = torch.log_softmax(comp.logits(problem.x0, problem.inputs), dim=1).double().numpy()
    fn = partial(discrete_dual, f_w=f_w, log_pi=log_pi, old_entropy=problem.old_entropy, eps=eps, beta_h=beta_h)
    return fn, 1e-12


def gaussian_terms(comp: GaussianCompatible, x0: torch.Tensor, inputs: torch.Tensor, w: torch.Tensor
                   ) -> GaussianTerms:
    theta0, beta0 = comp.split(x0)
    w_theta, w_beta = comp.split(w)
    prec, ktprec = comp.natural(theta0)
    w_prec, w_ktprec = comp.natural(w_theta)
    with torch.no_grad():
        phi = comp.padded_features(beta0, inputs)
    f_beta = comp.feature_jvp(beta0, inputs, w_beta)  # d phi / d beta w_beta, no constant column
    wa = f_beta @ ktprec[:-1]
    return GaussianTerms(
        phi=phi.double(), kt=(ktprec / prec).double(), prec=prec.double(), w_prec=w_prec.double(),
        w_ktprec=w_ktprec.double(), wa=wa.double(),
    )


def gaussian_dual_fn(comp: GaussianCompatible, problem: TrustProblem, w: torch.Tensor, eps: float,
                     beta_h: float) -> tuple[DualFn, float]:
    """The Gaussian dual on the batch and the eta floor that keeps the new precision positive."""
    terms = gaussian_terms(comp, problem.x0, problem.inputs, w)
    fn = partial(gaussian_dual, t=terms, old_entropy=problem.old_entropy, eps=eps, beta_h=beta_h)
    return fn, gaussian_eta_floor(terms)
