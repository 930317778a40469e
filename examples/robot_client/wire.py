"""MessagePack messages of the pogrl protocol (docs/protocol.md), with numpy arrays as NDArray maps."""

from __future__ import annotations

from typing import Any

import msgpack
import numpy as np

PROTOCOL_MAJOR = 1
DTYPES = ("float32", "float64", "int64", "int32", "uint8", "bool")


class WireError(ValueError):
    """A payload this client cannot use (it is skipped, not fatal)."""


def pack_array(array: np.ndarray) -> dict[str, Any]:
    """An NDArray map: dtype name, shape, little-endian C-order bytes."""
    name = str(array.dtype)
    if name not in DTYPES:
        raise WireError(f"dtype {name} cannot travel")
    little = np.ascontiguousarray(array, dtype=array.dtype.newbyteorder("<"))
    return {"dtype": name, "shape": list(array.shape), "data": little.tobytes()}


def unpack_array(value: Any) -> np.ndarray:
    try:
        dtype = np.dtype(value["dtype"]).newbyteorder("<")
        return np.frombuffer(value["data"], dtype=dtype).reshape(value["shape"]).astype(value["dtype"])
    except (KeyError, TypeError, ValueError) as error:
        raise WireError(f"not an NDArray: {error}") from error


def encode(message_type: str, run_id: str, **fields: Any) -> bytes:
    """A message map: type, v and run_id first, then the fields."""
    return msgpack.packb({"type": message_type, "v": PROTOCOL_MAJOR, "run_id": run_id, **fields}, use_bin_type=True)


def decode(payload: bytes, message_type: str, run_id: str) -> dict[str, Any]:
    """The message map, checked for its type tag, version and run."""
    try:
        message = msgpack.unpackb(payload, raw=False)
    except (ValueError, msgpack.exceptions.ExtraData) as error:
        raise WireError(f"malformed payload: {error}") from error
    if not isinstance(message, dict):
        raise WireError("not a map")
    if message.get("type", message_type) != message_type:
        raise WireError(f"expected {message_type}, got {message.get('type')}")
    if message.get("v") != PROTOCOL_MAJOR or message.get("run_id") != run_id:
        raise WireError(f"version {message.get('v')} / run {message.get('run_id')!r} is not ours")
    return message
