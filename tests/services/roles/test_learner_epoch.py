"""A learner service resumed from its run directory publishes weights of the next epoch."""

from __future__ import annotations

from pathlib import Path

from pogrl.proto import Decoder, PolicyWeights
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.roles.learner_service import LearnerService

CONFIG = build_config({"task": "cartpole", "mask": "1,3", "ppo": {"hidden": [8]}})


def published(service: LearnerService) -> PolicyWeights:
    """The weights the service broadcasts and serves."""
    return Decoder(PolicyWeights).decode(service._weights, CONFIG.run_id)


def test_every_resume_publishes_the_next_epoch(tmp_path: Path) -> None:
    bus = MemoryBus(MemoryHub())
    try:
        fresh = LearnerService(bus, CONFIG, tmp_path)
        assert published(fresh).epoch == 0
        fresh.checkpoint()
        first = LearnerService(bus, CONFIG, tmp_path, resume=True)
        assert (published(first).epoch, published(first).version) == (1, 0)
        first.checkpoint()
        assert published(LearnerService(bus, CONFIG, tmp_path, resume=True)).epoch == 2
    finally:
        bus.close()
