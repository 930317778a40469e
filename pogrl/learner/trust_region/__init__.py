"""Pieces shared by the trust-region methods (TRPO, COPOS): CG, Fisher-vector products, flat
parameters (over torch.nn.utils.parameters_to_vector / vector_to_parameters), line search and
value-function fitting."""

from typing import TYPE_CHECKING

from pogrl.learner.lazy import lazy_exports

if TYPE_CHECKING:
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

__getattr__ = lazy_exports(__name__, {
    "conjugate_gradient": "pogrl.learner.trust_region.cg",
    "fisher_vector_product": "pogrl.learner.trust_region.fisher",
    "unflatten": "pogrl.learner.trust_region.flat",
    "FlatPolicy": "pogrl.learner.trust_region.functional",
    "LineSearchResult": "pogrl.learner.trust_region.line_search",
    "backtracking_line_search": "pogrl.learner.trust_region.line_search",
    "mean_kl": "pogrl.learner.trust_region.objectives",
    "old_distribution": "pogrl.learner.trust_region.objectives",
    "standardize": "pogrl.learner.trust_region.objectives",
    "surrogate": "pogrl.learner.trust_region.objectives",
    "fit_value": "pogrl.learner.trust_region.value",
})
