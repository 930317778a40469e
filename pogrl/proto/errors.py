"""The one error type a decoder raises."""

from __future__ import annotations

from typing import Literal

RejectReason = Literal[
    "malformed",  # not MessagePack
    "schema",  # not the channel's message type, wrong field types, missing fields
    "version",  # protocol major version differs from ours
    "shape",  # array sizes inconsistent with each other or with the declared shape
    "nonfinite",  # NaN or infinity in a float array or field
    "oversized",  # payload larger than the channel allows
    "unknown_run",  # addressed to another run
    "duplicate",  # a chunk already ingested
    "policy_lag",  # acted by a policy more than max_policy_lag versions behind the learner's (or ahead of it)
    "not_accepting",  # arrived while the learner took no samples (on-policy: batch full or budget spent)
]


class ProtocolError(Exception):
    """A message that cannot be accepted. `reason` is a short, countable label."""

    def __init__(self, reason: RejectReason, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason: RejectReason = reason
        self.detail = detail
