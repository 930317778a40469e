"""Every implementation has each member of the vocabulary it stands for (pogrl/core.py), with the same
parameters: renaming a method or an argument on one side fails here, not in a run."""

from __future__ import annotations

import inspect
from typing import Any

import pytest

from pogrl import core
from pogrl.actor.core import ActorCore
from pogrl.learner.off_policy import OffPolicyLearner
from pogrl.learner.on_policy import OnPolicyLearner
from pogrl.scheduler import SchedulerCore
from pogrl.services.bus.memory import BoundedInbox, MemoryBus
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.roles.actor_service import ActorService
from pogrl.services.roles.api.server import ApiService
from pogrl.services.roles.learner_service import LearnerService
from pogrl.services.roles.robot_service import RobotService
from pogrl.services.roles.scheduler_service import SchedulerService

IMPLEMENTATIONS: list[tuple[type[Any], type[Any]]] = [
    (core.Actor, ActorCore),
    (core.Learner, OnPolicyLearner),
    (core.Learner, OffPolicyLearner),
    (core.Scheduler, SchedulerCore),
    (core.Bus, MemoryBus),
    (core.Bus, ZenohBus),
    (core.Inbox, BoundedInbox),
    *[(core.Service, service) for service in (ActorService, LearnerService, SchedulerService, RobotService,
                                               ApiService)],
]


def members(protocol: type[Any]) -> list[str]:
    return sorted(name for name in vars(protocol) if not name.startswith("_"))


def parameters(function: Any) -> list[str]:
    return [p.name for p in inspect.signature(function).parameters.values() if p.name != "self"]


@pytest.mark.parametrize(("protocol", "implementation"), IMPLEMENTATIONS,
                         ids=[f"{p.__name__}-{i.__name__}" for p, i in IMPLEMENTATIONS])
def test_the_implementation_has_every_member_of_its_protocol(protocol: type[Any], implementation: type[Any]) -> None:
    assert members(protocol)
    for name in members(protocol):
        wanted = vars(protocol)[name]
        assert hasattr(implementation, name), f"{implementation.__name__} lacks {name}"
        if inspect.isfunction(wanted):
            theirs = parameters(getattr(implementation, name))
            assert theirs[: len(parameters(wanted))] == parameters(wanted), f"{implementation.__name__}.{name}"


def test_a_missing_member_is_found() -> None:
    class Partial:
        def step(self, policy: Any, p_partial: float) -> list[Any]:
            return []

    assert set(members(core.Actor)) - {name for name in members(core.Actor) if hasattr(Partial, name)} == {
        "close", "flush"}
