"""Pieces shared by the trust-region methods (TRPO, COPOS): CG, Fisher-vector products, flat
parameters (over torch.nn.utils.parameters_to_vector / vector_to_parameters), line search and
value-function fitting."""

from pogrl.learner.trust_region.cg import conjugate_gradient
from pogrl.learner.trust_region.fisher import fisher_vector_product
from pogrl.learner.trust_region.flat import unflatten
from pogrl.learner.trust_region.functional import FlatPolicy
from pogrl.learner.trust_region.line_search import LineSearchResult, backtracking_line_search
from pogrl.learner.trust_region.objectives import mean_kl, old_distribution, standardize, surrogate
from pogrl.learner.trust_region.value import fit_value

__all__ = [
    "FlatPolicy",
    "LineSearchResult",
    "backtracking_line_search",
    "conjugate_gradient",
    "fisher_vector_product",
    "fit_value",
    "mean_kl",
    "old_distribution",
    "standardize",
    "surrogate",
    "unflatten",
]
