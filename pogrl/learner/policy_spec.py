"""The acting policy's spec of a run, from the history layout and the algorithm's settings alone.

Actors check every PolicyWeights against it: each size comes from the task and the run config,
never from the peer. It builds no learner; `tests/learner/test_policy_spec.py` pins it to the spec
each learner core publishes.
"""

from __future__ import annotations

from typing import Any, Protocol

from pogrl.learner import registry
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec


class AlgorithmSettings(Protocol):
    """The run config's algorithm and its section (RunConfig has them)."""

    @property
    def algo(self) -> str: ...

    @property
    def algo_settings(self) -> Any: ...


def expected_policy_spec(settings: AlgorithmSettings, layout: HistoryLayout) -> PolicySpec:
    """The spec of the policy the run's learner publishes; `layout` is the task's, at the run's policy
    history length (one frame for a recurrent policy). Raises ValueError for a layout the algorithm
    cannot act on (SAC on discrete actions) or an unknown algorithm."""
    return registry.get(settings.algo).policy_spec(settings.algo_settings, layout)
