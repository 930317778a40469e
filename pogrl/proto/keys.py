"""Every key expression of the protocol. No other module builds a topic string."""

from __future__ import annotations

import re
from dataclasses import dataclass

from pogrl.proto.messages import Role

ROOT = "pogrl"
_SEGMENT = re.compile(r"^[A-Za-z0-9_.\-]{1,64}$")


def _checked(segment: str) -> str:
    if not _SEGMENT.fullmatch(segment):  # not match(): "$" would allow a trailing newline
        raise ValueError(f"{segment!r} is not a valid key segment (letters, digits, _ . - only)")
    return segment


@dataclass(frozen=True)
class Keys:
    """Key expressions of one run: pogrl/<run>/..."""

    run_id: str

    def __post_init__(self) -> None:
        _checked(self.run_id)

    @property
    def prefix(self) -> str:
        return f"{ROOT}/{self.run_id}"

    def chunk(self, actor_id: str) -> str:
        return f"{self.prefix}/chunk/{_checked(actor_id)}"

    @property
    def all_chunks(self) -> str:
        return f"{self.prefix}/chunk/*"

    @property
    def mixing(self) -> str:
        return f"{self.prefix}/mixing"

    @property
    def weights(self) -> str:
        return f"{self.prefix}/weights"

    @property
    def report(self) -> str:
        return f"{self.prefix}/report"

    @property
    def learner_metrics(self) -> str:
        return f"{self.prefix}/metrics/learner"

    @property
    def command(self) -> str:
        return f"{self.prefix}/command"

    def stats(self, role: Role, process_id: str) -> str:
        return f"{self.prefix}/stats/{role}/{_checked(process_id)}"

    @property
    def all_stats(self) -> str:
        return f"{self.prefix}/stats/**"

    def alive(self, role: Role, process_id: str) -> str:
        return f"{self.prefix}/alive/{role}/{_checked(process_id)}"

    def all_alive(self, role: Role | None = None) -> str:
        return f"{self.prefix}/alive/{role}/*" if role else f"{self.prefix}/alive/**"

    @staticmethod
    def parse_alive(key: str) -> tuple[str, str]:
        """(role, process_id) of a liveliness key."""
        parts = key.split("/")
        if len(parts) != 5 or parts[0] != ROOT or parts[2] != "alive":
            raise ValueError(f"{key!r} is not a liveliness key")
        return parts[3], parts[4]
