"""numpy arrays on the wire: dtype name, shape, little-endian bytes (C order)."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import msgspec
import numpy as np

from pogrl.proto.errors import ProtocolError

DType = Literal["float32", "float64", "int64", "int32", "uint8", "bool"]
_FLOAT_DTYPES = ("float32", "float64")


class NDArray(msgspec.Struct, frozen=True):
    """A dense array. `data` holds prod(shape) * itemsize bytes, little-endian, C order."""

    dtype: DType
    shape: list[Annotated[int, msgspec.Meta(ge=0)]]
    data: bytes

    def __post_init__(self) -> None:
        expected = math.prod(self.shape) * np.dtype(self.dtype).itemsize
        if len(self.data) != expected:
            raise ProtocolError(
                "shape", f"array of {self.dtype}{self.shape} needs {expected} bytes, got {len(self.data)}"
            )
        if self.dtype in _FLOAT_DTYPES and not np.isfinite(self.to_numpy()).all():
            raise ProtocolError("nonfinite", f"array {self.dtype}{self.shape} holds NaN or infinity")

    def to_numpy(self) -> np.ndarray:
        """A read-only view of the bytes (no copy)."""
        dtype = np.dtype(self.dtype).newbyteorder("<")
        return np.frombuffer(self.data, dtype=dtype).reshape(self.shape)

    @classmethod
    def from_numpy(cls, array: np.ndarray) -> NDArray:
        name = str(array.dtype)
        if name not in DType.__args__:  # type: ignore[attr-defined]
            raise TypeError(f"dtype {name} cannot travel; use one of {DType.__args__}")  # type: ignore[attr-defined]
        little = np.ascontiguousarray(array, dtype=array.dtype.newbyteorder("<"))
        return cls(dtype=name, shape=list(array.shape), data=little.tobytes())  # type: ignore[arg-type]
