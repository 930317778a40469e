"""RockSample(n, k) (Smith & Simmons 2004): our own vectorized implementation."""

from pogrl.actor.tasks.rocksample.env import DEFAULT_MAX_STEPS, DISCOUNT, RockSampleEnv
from pogrl.actor.tasks.rocksample.layout import CANONICAL, RockSampleLayout
from pogrl.actor.tasks.rocksample.vector import VectorRockSample, check_accuracy

__all__ = [
    "CANONICAL",
    "DEFAULT_MAX_STEPS",
    "DISCOUNT",
    "RockSampleEnv",
    "RockSampleLayout",
    "VectorRockSample",
    "check_accuracy",
]
