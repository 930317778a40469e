"""NDArray: round trips over every dtype, the byte layout, and rejections."""

from __future__ import annotations

from pathlib import Path

import msgpack
import msgspec
import numpy as np
import pytest

from pogrl.proto import Decoder, NDArray, ProtocolError, TrajectoryChunk

GOLDEN = Path(__file__).parent / "golden"

DTYPES = ["float32", "float64", "int64", "int32", "uint8", "bool"]
SHAPES = [[], [0], [3], [2, 3], [0, 4], [4, 0], [2, 0, 3], [1, 1, 1, 2]]
ITEMSIZE = {"float32": 4, "float64": 8, "int64": 8, "int32": 4, "uint8": 1, "bool": 1}

_array_decoder = msgspec.msgpack.Decoder(NDArray)


def _sample(dtype: str, shape: list[int]) -> np.ndarray:
    n = int(np.prod(shape))
    if dtype == "bool":
        return (np.arange(n) % 3 == 0).reshape(shape)
    values = np.arange(n) - n // 2
    if dtype.startswith("float"):
        return (values * 0.75).astype(dtype).reshape(shape)
    if dtype == "uint8":
        return (np.arange(n) * 37 % 256).astype(dtype).reshape(shape)
    return (values * 1_000_003).astype(dtype).reshape(shape)


def test_dtype_list_is_the_documented_one() -> None:
    from pogrl.proto.arrays import DType

    assert list(DType.__args__) == DTYPES  # type: ignore[attr-defined]


@pytest.mark.parametrize("shape", SHAPES, ids=str)
@pytest.mark.parametrize("dtype", DTYPES)
def test_round_trip(dtype: str, shape: list[int]) -> None:
    original = _sample(dtype, shape)
    wire = NDArray.from_numpy(original)
    assert wire.dtype == dtype
    assert wire.shape == shape
    assert len(wire.data) == int(np.prod(shape)) * ITEMSIZE[dtype]
    assert wire.data == original.astype(np.dtype(dtype).newbyteorder("<")).tobytes()
    decoded = _array_decoder.decode(msgspec.msgpack.encode(wire))
    assert decoded == wire
    back = decoded.to_numpy()
    assert back.dtype == original.dtype
    assert back.shape == original.shape
    np.testing.assert_array_equal(back, original)


def test_wire_layout_is_a_plain_map_little_endian() -> None:
    wire = NDArray.from_numpy(np.array([[1, 2], [3, 4]], dtype=np.float32))
    raw = msgpack.unpackb(msgspec.msgpack.encode(wire))
    assert raw == {
        "dtype": "float32",
        "shape": [2, 2],
        "data": bytes.fromhex("0000803f 00000040 00004040 00008040"),
    }
    wide = NDArray.from_numpy(np.array([1, -2], dtype=np.int64))
    assert wide.data == bytes.fromhex("0100000000000000 feffffffffffffff")


def test_strided_inputs_are_copied_to_c_order() -> None:
    # A non-contiguous view is copied to C order.
    base = np.arange(12, dtype=np.int32).reshape(3, 4)
    view = base[:, ::2]
    wire = NDArray.from_numpy(view)
    assert wire.shape == [3, 2]
    np.testing.assert_array_equal(wire.to_numpy(), view)
    transposed = NDArray.from_numpy(base.T)
    np.testing.assert_array_equal(transposed.to_numpy(), base.T)


def test_to_numpy_is_a_read_only_view() -> None:
    array = NDArray.from_numpy(np.ones(3, dtype=np.float32)).to_numpy()
    assert not array.flags.writeable


@pytest.mark.parametrize("dtype", [np.float16, np.int16, np.uint32, np.complex64, np.object_])
def test_untravelled_dtype_is_refused_by_the_sender(dtype: type) -> None:
    with pytest.raises(TypeError):
        NDArray.from_numpy(np.zeros(2, dtype=dtype))


@pytest.mark.parametrize(
    ("dtype", "shape", "n_bytes"),
    [
        ("float32", [3], 8),
        ("float32", [3], 16),
        ("int64", [2, 2], 31),
        ("bool", [0], 1),
        ("uint8", [], 0),
        ("float64", [0, 3], 8),
    ],
)
def test_data_length_must_match_shape(dtype: str, shape: list[int], n_bytes: int) -> None:
    with pytest.raises(ProtocolError) as info:
        NDArray(dtype=dtype, shape=shape, data=bytes(n_bytes))  # type: ignore[arg-type]
    assert info.value.reason == "shape"
    payload = msgpack.packb({"dtype": dtype, "shape": shape, "data": bytes(n_bytes)})
    with pytest.raises(ProtocolError) as decoded:
        _array_decoder.decode(payload)
    assert decoded.value.reason == "shape"


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_nonfinite_floats_rejected(dtype: str, bad: float) -> None:
    values = np.array([1.0, bad, 2.0], dtype=dtype)
    with pytest.raises(ProtocolError) as info:
        NDArray.from_numpy(values)
    assert info.value.reason == "nonfinite"
    payload = msgpack.packb(
        {"dtype": dtype, "shape": [3], "data": values.astype(np.dtype(dtype).newbyteorder("<")).tobytes()}
    )
    with pytest.raises(ProtocolError) as decoded:
        _array_decoder.decode(payload)
    assert decoded.value.reason == "nonfinite"


def test_integer_arrays_may_hold_any_bit_pattern() -> None:
    # The NaN bit pattern is only special for float dtypes.
    data = np.array([np.nan], dtype=np.float32).tobytes()
    assert NDArray(dtype="int32", shape=[1], data=data).to_numpy().shape == (1,)


@pytest.mark.parametrize(
    "raw",
    [
        {"dtype": "float16", "shape": [1], "data": b"\x00\x00"},
        {"dtype": "float32", "shape": [-1], "data": b""},
        {"dtype": "float32", "shape": 3, "data": bytes(12)},
        {"dtype": "float32", "shape": [3], "data": "abcdefghijkl"},
        {"dtype": "float32", "shape": [3]},
        {"dtype": "float32", "shape": [0, 2**64 - 1], "data": b""},
        {"dtype": "float32", "shape": [0] * 65, "data": b""},
        {"dtype": "float32", "shape": [0, 2**62, 2**62], "data": b""},
    ],
    ids=["dtype", "negative-dim", "shape-not-list", "data-as-str", "no-data", "huge-dim", "65-dims", "too-big"],
)
def test_schema_rejections(raw: dict[str, object]) -> None:
    # Through a real channel: the Decoder maps msgspec's errors (and numpy's refusals) to "schema".
    chunk = msgpack.unpackb((GOLDEN / "trajectory_chunk_discrete.msgpack").read_bytes())
    chunk["rewards"] = raw
    with pytest.raises(ProtocolError) as info:
        Decoder(TrajectoryChunk).decode(msgpack.packb(chunk))
    assert info.value.reason == "schema"
