"""Imported once by a launcher's warm interpreter (warm.py) before it forks learners and actors: what every
such role imports before its first step. Torch reads OMP_NUM_THREADS on import, so it is set first, as it is
for a spawned role. `torch._dynamo` is imported by the first optimizer a learner builds (seconds)."""

import os

os.environ["OMP_NUM_THREADS"] = "1"

import gymnasium  # noqa: F401
import torch
import torch._dynamo  # noqa: F401

import pogrl.services.roles.actor_service
import pogrl.services.roles.learner_service  # noqa: F401
