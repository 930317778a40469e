"""Observation models that make the partial view from the full observation."""

from pogrl.actor.observation.base import ObservationModel, Stage
from pogrl.actor.observation.blind import Band, BlindRegion
from pogrl.actor.observation.compose import Compose
from pogrl.actor.observation.freeze import RandomFreeze
from pogrl.actor.observation.mask import Mask, parse_dims
from pogrl.actor.observation.noise import GaussianNoise
from pogrl.actor.observation.spec import ObservationSpec, load_observation_spec, parse_observation_spec

__all__ = [
    "Band",
    "BlindRegion",
    "Compose",
    "GaussianNoise",
    "Mask",
    "ObservationModel",
    "ObservationSpec",
    "RandomFreeze",
    "Stage",
    "load_observation_spec",
    "parse_dims",
    "parse_observation_spec",
]
