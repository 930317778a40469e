"""Messages built without their checks, for a sender that builds them from arrays it made itself.

`NDArray(...)` and `TrajectoryChunk(...)` run `__post_init__`: the byte count, a finiteness pass
over every float array and the chunk's row rules, about 90 µs for a 6-row chunk. An actor's chunks
hold those rules by construction (the adder slices its own row arrays), so it builds them here, a
copy of a template with each field set (`msgspec.structs.force_setattr`), for about a quarter of
that. Nothing on the receiving side changes: msgspec runs `__post_init__` on every decode, so a
learner still rejects and counts a chunk that breaks a rule. A sender using this checks what it
cannot know by construction itself (the adder checks finiteness once per vector step).
"""

from __future__ import annotations

from typing import Any

import msgspec
import numpy as np

from pogrl.proto.arrays import NDArray, wire_fields
from pogrl.proto.messages import TrajectoryChunk
from pogrl.proto.version import PROTOCOL_MAJOR

_set = msgspec.structs.force_setattr
_ARRAY = NDArray(dtype="bool", shape=[1], data=b"\x00")
_ONE_ROW = NDArray(dtype="float32", shape=[1], data=bytes(4))
_TWO_ROWS = NDArray(dtype="float32", shape=[2, 1], data=bytes(8))
_CHUNK = TrajectoryChunk(  # one row and its bootstrap row; every field is replaced
    v=PROTOCOL_MAJOR, run_id="template", actor_id="template", env_index=0, episode_id=0, seq=0, policy_version=0,
    first_step=0, n_context=0, full_obs=_TWO_ROWS, partial_obs=_TWO_ROWS,
    acted_partial=NDArray(dtype="bool", shape=[2], data=bytes(2)),
    actions=NDArray(dtype="int64", shape=[1], data=bytes(8)),
    log_probs=_ONE_ROW, rewards=_ONE_ROW, terminated=_ARRAY, truncated=_ARRAY,
)
CHUNK_FIELDS = frozenset(msgspec.structs.asdict(_CHUNK))
_copy_array = _ARRAY.__copy__  # type: ignore[attr-defined]  # shallow copies (msgspec generates __copy__,
_copy_chunk = _CHUNK.__copy__  # type: ignore[attr-defined]  # its stubs omit it); every field is then replaced


def unchecked_array(array: np.ndarray) -> NDArray:
    """`NDArray.from_numpy` without the finiteness pass (the byte count holds by construction)."""
    name, shape, data = wire_fields(array)
    wire = _copy_array()
    _set(wire, "dtype", name)
    _set(wire, "shape", shape)
    _set(wire, "data", data)
    return wire


def unchecked_chunk(**fields: Any) -> TrajectoryChunk:
    """A TrajectoryChunk of exactly these fields (every one named, `policy_state` included) without its
    row rules checked: the sender vouches for them, the receiver's decode checks them."""
    if fields.keys() != CHUNK_FIELDS:
        raise TypeError(f"a chunk needs exactly the fields {sorted(CHUNK_FIELDS)}, got {sorted(fields)}")
    chunk = _copy_chunk()
    for name, value in fields.items():
        _set(chunk, name, value)
    return chunk
