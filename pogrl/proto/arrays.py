"""numpy arrays on the wire: dtype name, shape, little-endian bytes (C order)."""

from __future__ import annotations

import math
import sys
from typing import Annotated, Literal

import msgspec
import numpy as np

from pogrl.proto.errors import ProtocolError

DType = Literal["float32", "float64", "int64", "int32", "uint8", "bool"]
_FLOAT_DTYPES = ("float32", "float64")
_WIRE: dict[str, np.dtype] = {name: np.dtype(name).newbyteorder("<") for name in DType.__args__}  # type: ignore[attr-defined]
_NAMES: dict[np.dtype, str] = {np.dtype(name): name for name in DType.__args__}  # type: ignore[attr-defined]
_LITTLE = sys.byteorder == "little"  # native arrays already are the wire layout


class NDArray(msgspec.Struct, frozen=True):
    """A dense array. `data` holds prod(shape) * itemsize bytes, little-endian, C order."""

    dtype: DType
    shape: list[Annotated[int, msgspec.Meta(ge=0)]]
    data: bytes

    def __post_init__(self) -> None:
        expected = math.prod(self.shape) * _WIRE[self.dtype].itemsize
        if len(self.data) != expected:
            raise ProtocolError(
                "shape", f"array of {self.dtype}{self.shape} needs {expected} bytes, got {len(self.data)}"
            )
        if self.dtype in _FLOAT_DTYPES and not np.isfinite(self.to_numpy()).all():  # to_numpy: numpy refuses bad shapes
            raise ProtocolError("nonfinite", f"array {self.dtype}{self.shape} holds NaN or infinity")

    def to_numpy(self) -> np.ndarray:
        """A read-only view of the bytes (no copy)."""
        return np.frombuffer(self.data, dtype=_WIRE[self.dtype]).reshape(self.shape)

    @classmethod
    def from_numpy(cls, array: np.ndarray) -> NDArray:
        name, shape, data = wire_fields(array)
        return cls(dtype=name, shape=shape, data=data)


def wire_fields(array: np.ndarray) -> tuple[DType, list[int], bytes]:
    """An array's dtype name, shape and little-endian C-order bytes."""
    name = _NAMES.get(array.dtype)  # a dtype lookup: str(dtype) costs more than the copy of a small array
    if name is None:
        raise TypeError(f"dtype {array.dtype} cannot travel; use one of {DType.__args__}")  # type: ignore[attr-defined]
    data = array.tobytes() if _LITTLE else np.ascontiguousarray(array, dtype=_WIRE[name]).tobytes()
    return name, list(array.shape), data  # type: ignore[return-value]
