"""How a data-parallel learner group splits a run among its ranks (torch-free: the config checks it).

Each rank's budget is `steps / N`; an on-policy batch is split among the ranks (each rank's share is
`ceil(batch_steps / N)` samples, and an update runs when every rank's share is full: the gradient
all-reduce waits for the last one); SAC's batch, replay, `learning_starts` and pacing window are split
the same way and each rank runs `updates_per_step * N` updates per own sample, so the group runs as many
updates as one learner would, each on a batch of the same size (pogrl.learner.group runs the ranks).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from pogrl.core import Schedule
from pogrl.learner.registry import Family


@dataclass(frozen=True)
class GroupSchedule:
    """A rank's view of the run's schedule: the global count is the rank's own count times the group size
    (every rank takes the same share of the budget, in lockstep)."""

    inner: Schedule
    world: int

    def p_partial(self, samples: int) -> float:
        return self.inner.p_partial(samples * self.world)


def shard_steps(steps: int, world: int) -> int:
    """One rank's share of the budget (RunConfig makes `steps` a multiple of the group size)."""
    if steps % world:
        raise ValueError(f"steps {steps} is not a multiple of learners {world}")
    return steps // world


def shard_section(section: Any, family: Family, world: int) -> Any:
    """An algorithm's settings for one rank of `world`: its share of each batch (see the module's note).
    ValueError for settings that cannot be split (not a dataclass, or a share below what they require)."""
    if world == 1:
        return section
    if not dataclasses.is_dataclass(section) or isinstance(section, type):
        raise ValueError(f"learners > 1 needs an algorithm section that is a dataclass, got {type(section).__name__}")
    s: Any = section
    if family == "on-policy":
        return dataclasses.replace(s, batch_steps=-(-s.batch_steps // world))
    return dataclasses.replace(
        s, batch_size=-(-s.batch_size // world), buffer_size=-(-s.buffer_size // world),
        learning_starts=s.learning_starts // world, updates_per_step=s.updates_per_step * world,
        max_ahead_steps=max(1, s.max_ahead_steps // world))
