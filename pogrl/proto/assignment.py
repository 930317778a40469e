"""Which learner of a data-parallel group takes an actor's chunks, and the learner ids of a group.

Part of the wire contract: the scheduler grants an actor credit from the book of the learner that
takes its chunks, so both must agree. `actor-<i>` goes to rank `i % world`; any other id (a robot)
to the rank its CRC-32 picks, so the assignment is stable across restarts and processes.
"""

from __future__ import annotations

import re
import zlib

LEAD_LEARNER = "learner"  # rank 0's id: it publishes the weights, checkpoints and writes the summary
_INDEXED = re.compile(r"^actor-(\d{1,9})$")
_RANKED = re.compile(r"^learner-([1-9]\d{0,5})$")


def learner_id(rank: int) -> str:
    """The id rank `rank` reports under: `learner` for rank 0 (a one-learner run's id), else `learner-<rank>`."""
    if rank < 0:
        raise ValueError(f"rank must be >= 0, got {rank}")
    return LEAD_LEARNER if rank == 0 else f"learner-{rank}"


def learner_rank(learner: str) -> int | None:
    """The rank a learner id names; None for an id no group rank uses."""
    if learner == LEAD_LEARNER:
        return 0
    match = _RANKED.fullmatch(learner)
    return int(match.group(1)) if match else None


def actor_rank(actor_id: str, world: int) -> int:
    """The rank (0 .. world - 1) whose learner takes `actor_id`'s chunks."""
    if world < 1:
        raise ValueError(f"world must be >= 1, got {world}")
    match = _INDEXED.fullmatch(actor_id)
    key = int(match.group(1)) if match else zlib.crc32(actor_id.encode())
    return key % world
