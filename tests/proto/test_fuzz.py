"""Fuzzing every channel's Decoder: any input decodes to a valid message or raises ProtocolError.

Nothing else may escape (no ValueError, TypeError, OverflowError, IndexError...), because a bad
payload must be counted and dropped, never crash a service.
"""

from __future__ import annotations

import math
from typing import Any

import msgpack
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pogrl.proto import (
    Command,
    Decoder,
    Message,
    MixingState,
    PolicyWeights,
    ProtocolError,
    SampleReport,
    Stats,
    TrajectoryChunk,
    encode,
)
from tests.proto.golden_loader import load_golden

G = load_golden()

SEEDS: dict[type, Message] = {
    TrajectoryChunk: G.chunk(),
    MixingState: G.mixing_state(),
    PolicyWeights: G.policy_weights(),
    SampleReport: G.sample_report(),
    Command: G.command(),
    Stats: G.stats(),
}
CHANNELS = list(SEEDS)
# valid encodings to mutate: every channel's, plus the off-policy credit fields (nested maps)
MUTATED: dict[str, Message] = {
    **{t.__name__: m for t, m in SEEDS.items()},
    "MixingState-credits": G.mixing_state_with_credits(),
    "SampleReport-actors": G.sample_report_with_actors(),
}
FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)


def check(message_type: type, payload: bytes) -> None:
    """The property: a valid message of the channel's type, or a ProtocolError with a known reason."""
    decoder: Decoder[Any] = Decoder(message_type, max_bytes=1 << 20)
    reason: str | None
    try:
        message = decoder.decode(payload)
    except ProtocolError as error:
        reason = error.reason
    else:
        reason = None
    if reason is not None:
        assert reason in {"malformed", "schema", "version", "shape", "nonfinite", "oversized"}
        return
    # A message that got through is fully valid: it survives a re-encode and decodes equal.
    again = decoder.decode(encode(message))
    assert again == message
    assert type(message) is message_type


def _mutate(payload: bytes, flips: list[tuple[int, int]], cut: int | None, insert: tuple[int, bytes] | None) -> bytes:
    data = bytearray(payload)
    for position, bit in flips:
        data[position % len(data)] ^= 1 << bit
    if insert is not None:
        position, extra = insert
        data[position % (len(data) + 1) : position % (len(data) + 1)] = extra
    if cut is not None:
        data = data[: cut % (len(data) + 1)]
    return bytes(data)


mutations = st.tuples(
    st.lists(st.tuples(st.integers(min_value=0), st.integers(min_value=0, max_value=7)), max_size=4),
    st.none() | st.integers(min_value=0),
    st.none() | st.tuples(st.integers(min_value=0), st.binary(min_size=1, max_size=9)),
)

# Values a hostile or buggy sender might put in any field.
leaf = (
    st.none()
    | st.booleans()
    | st.integers(min_value=-(2**63), max_value=2**64 - 1)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8)
    | st.binary(max_size=24)
    | st.sampled_from(["float32", "float64", "int64", "int32", "uint8", "bool", "float16", "actor", "stop"])
)
values = st.recursive(
    leaf,
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children, max_size=4),
    max_leaves=6,
)
array_like = st.fixed_dictionaries(
    {
        "dtype": st.sampled_from(["float32", "float64", "int64", "int32", "uint8", "bool", "float16"]),
        "shape": st.lists(st.integers(min_value=-1, max_value=2**64 - 1) | st.integers(0, 5), max_size=4),
        "data": st.binary(max_size=64),
    }
)


@pytest.mark.parametrize("message_type", CHANNELS, ids=lambda t: t.__name__)
@FUZZ
@given(payload=st.binary(max_size=512))
def test_arbitrary_bytes(message_type: type, payload: bytes) -> None:
    check(message_type, payload)


@pytest.mark.parametrize("seed", list(MUTATED))
@FUZZ
@given(mutation=mutations)
def test_mutated_valid_encodings(seed: str, mutation: tuple[Any, Any, Any]) -> None:
    message = MUTATED[seed]
    check(type(message), _mutate(encode(message), *mutation))


@pytest.mark.parametrize("seed", list(MUTATED))
@FUZZ
@given(data=st.data())
def test_field_substitutions(seed: str, data: st.DataObject) -> None:
    """Valid maps with one to three fields replaced (arrays by array-like maps): reaches the checks."""
    message = MUTATED[seed]
    raw = msgpack.unpackb(encode(message))
    names = sorted(raw)
    for _ in range(data.draw(st.integers(1, 3))):
        name = data.draw(st.sampled_from([*names, "extra"]))
        if isinstance(raw.get(name), dict) and "dtype" in raw[name]:
            raw[name] = data.draw(array_like | values)
        elif data.draw(st.booleans()) and name in raw:
            del raw[name]
        else:
            raw[name] = data.draw(values)
    check(type(message), msgpack.packb(raw))


@FUZZ
@given(data=st.data())
def test_credit_line_substitutions(data: st.DataObject) -> None:
    """One actor's line of MixingState.credits or SampleReport.actors with fields replaced or removed."""
    message = data.draw(st.sampled_from([G.mixing_state_with_credits(), G.sample_report_with_actors()]))
    raw = msgpack.unpackb(encode(message))
    lines = raw["credits" if "credits" in raw else "actors"]
    line = lines[data.draw(st.sampled_from(sorted(lines)))]
    for _ in range(data.draw(st.integers(1, 2))):
        name = data.draw(st.sampled_from([*sorted(line), "extra"]))
        if data.draw(st.booleans()) and name in line:
            del line[name]
        else:
            line[name] = data.draw(values | st.integers(-5, 2**64 - 1))
    check(type(message), msgpack.packb(raw))


@FUZZ
@given(
    n_rows=st.integers(0, 4),
    n_context=st.integers(0, 4),
    first_step=st.integers(0, 4),
    obs_rows=st.integers(0, 6),
    flags=st.lists(st.booleans(), min_size=0, max_size=6),
    reward=st.floats(allow_nan=True, allow_infinity=True, width=32),
)
def test_chunk_row_arithmetic(
    n_rows: int, n_context: int, first_step: int, obs_rows: int, flags: list[bool], reward: float
) -> None:
    """Chunks with consistent dtypes but arbitrary row counts: accepted exactly when the rules hold."""
    import numpy as np

    def arr(dtype: str, shape: list[int], fill: object = 0) -> dict[str, Any]:
        return {
            "dtype": dtype,
            "shape": shape,
            "data": np.full(shape, fill, dtype=np.dtype(dtype).newbyteorder("<")).tobytes(),
        }

    terminated = (flags + [False] * n_rows)[:n_rows]
    raw = msgpack.unpackb(encode(G.chunk()))
    raw.update(
        n_context=n_context,
        first_step=first_step,
        full_obs=arr("float32", [obs_rows, 2]),
        partial_obs=arr("float32", [obs_rows, 2]),
        acted_partial=arr("bool", [obs_rows]),
        actions=arr("int64", [n_rows]),
        log_probs=arr("float32", [n_rows]),
        rewards=arr("float32", [n_rows], reward),
        terminated={"dtype": "bool", "shape": [n_rows], "data": bytes(terminated)},
        truncated=arr("bool", [n_rows]),
    )
    valid = (
        obs_rows == n_rows + 1
        and n_context < n_rows
        and n_context <= first_step
        and not any(terminated[:-1])
        and (n_rows == 0 or math.isfinite(reward))
    )
    try:
        chunk: TrajectoryChunk | None = Decoder(TrajectoryChunk).decode(msgpack.packb(raw))
        reason = None
    except ProtocolError as error:
        chunk, reason = None, error.reason
    assert (chunk is not None) == valid, reason
    if chunk is None:
        assert reason in {"shape", "nonfinite"}
    else:
        assert chunk.n_new == n_rows - n_context
