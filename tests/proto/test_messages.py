"""Messages and the Decoder: round trips of every type and every rejection reason."""

from __future__ import annotations

import math
from typing import Any

import msgpack
import numpy as np
import pytest

from pogrl.proto import (
    PROTOCOL_MAJOR,
    Command,
    Decoder,
    Message,
    MixingState,
    NDArray,
    PolicyWeights,
    ProtocolError,
    SampleReport,
    Stats,
    TrajectoryChunk,
    encode,
)
from tests.proto.golden_loader import load_golden

G = load_golden()
RUN = G.RUN


def raw(message: Message) -> dict[str, Any]:
    """The message as the plain dict a foreign sender would build."""
    return msgpack.unpackb(encode(message))


def pack(value: object) -> bytes:
    return msgpack.packb(value)


def reason(message_type: type, payload: bytes, **decode_kwargs: Any) -> str:
    with pytest.raises(ProtocolError) as info:
        Decoder(message_type).decode(payload, **decode_kwargs)
    return info.value.reason


def f32(values: object) -> bytes:
    return np.asarray(values, dtype="<f4").tobytes()


# ---------------------------------------------------------------- round trips


def _round_trip(message: Message) -> Message:
    decoded = Decoder(type(message)).decode(encode(message), expected_run=RUN)
    assert decoded == message
    assert type(decoded) is type(message)
    assert encode(decoded) == encode(message)
    return decoded


def test_chunk_discrete_round_trip() -> None:
    chunk = G.chunk()
    decoded = _round_trip(chunk)
    assert isinstance(decoded, TrajectoryChunk)
    assert decoded.n_rows == 3
    assert decoded.n_new == 2
    actions = decoded.actions.to_numpy()
    assert actions.dtype == np.int64
    assert actions.shape == (3,)
    np.testing.assert_array_equal(actions, [0, 1, 2])
    assert decoded.full_obs.to_numpy().shape == (4, 2)
    np.testing.assert_array_equal(decoded.full_obs.to_numpy()[3], [30.0, 31.0])
    assert decoded.terminated.to_numpy().tolist() == [False, False, True]


def test_chunk_continuous_round_trip() -> None:
    chunk = G.chunk(continuous=True, action_dim=3, n_rows=4, n_context=0, first_step=0)
    decoded = _round_trip(chunk)
    assert isinstance(decoded, TrajectoryChunk)
    actions = decoded.actions.to_numpy()
    assert actions.dtype == np.float32
    assert actions.shape == (4, 3)
    np.testing.assert_array_equal(actions, np.arange(12, dtype=np.float32).reshape(4, 3) * 0.25 - 0.5)
    assert decoded.n_new == 4


def test_chunk_single_new_row_without_end_is_valid() -> None:
    _round_trip(G.chunk(n_rows=1, n_context=0, first_step=0, terminated_last=False))


def test_chunk_truncated_last_row_is_valid() -> None:
    chunk = G.chunk(terminated_last=False)
    data = raw(chunk)
    data["truncated"]["data"] = b"\x00\x00\x01"
    decoded = Decoder(TrajectoryChunk).decode(pack(data))
    assert decoded.truncated.to_numpy().tolist() == [False, False, True]


def test_mixing_state_round_trip() -> None:
    state = _round_trip(G.mixing_state())
    assert isinstance(state, MixingState)
    assert state.p_partial == 0.25
    for p in (0.0, 1.0):
        _round_trip(MixingState(**{**msgpack_fields(G.mixing_state()), "p_partial": p}))
    for phase in ("waiting", "training", "done"):
        _round_trip(MixingState(**{**msgpack_fields(G.mixing_state()), "phase": phase}))


def msgpack_fields(message: Message) -> dict[str, Any]:
    return {name: getattr(message, name) for name in message.__struct_fields__}


def test_policy_weights_round_trip() -> None:
    weights = _round_trip(G.policy_weights())
    assert isinstance(weights, PolicyWeights)
    assert weights.spec.kind == "categorical"
    assert weights.spec.hidden == [4]
    assert list(weights.tensors) == ["net.0.weight", "net.0.bias", "net.2.weight", "net.2.bias"]
    assert weights.tensors["net.0.weight"].to_numpy().shape == (4, 3)
    gaussian = PolicyWeights(
        v=1,
        run_id=RUN,
        version=0,
        iteration=0,
        spec=G.PolicySpec(kind="gaussian", input_dim=8, action_dim=2, hidden=[16, 16], activation="relu"),
        tensors={"log_std": NDArray.from_numpy(np.zeros(2, dtype=np.float32))},
    )
    _round_trip(gaussian)


def test_sample_report_round_trip() -> None:
    report = _round_trip(G.sample_report())
    assert isinstance(report, SampleReport)
    assert report.dropped == {"stale": 2, "shape": 1}
    empty = _round_trip(G.sample_report(return_last40=None))
    assert isinstance(empty, SampleReport)
    assert empty.return_last40 is None


def test_command_round_trip_and_defaults() -> None:
    command = _round_trip(G.command())
    assert isinstance(command, Command)
    assert command.args == {"schedule": "linear", "steps": 100000, "start": 1.0, "hold": True}
    assert type(command.args["steps"]) is int
    assert type(command.args["start"]) is float
    assert type(command.args["hold"]) is bool
    for name in ("pause", "resume", "checkpoint", "stop", "set_schedule"):
        _round_trip(Command(v=1, run_id=RUN, command=name))
    minimal = Decoder(Command).decode(pack({"type": "Command", "v": 1, "run_id": RUN, "command": "stop"}))
    assert minimal.args == {}
    assert minimal.issued_by == ""


def test_stats_round_trip() -> None:
    stats = _round_trip(G.stats())
    assert isinstance(stats, Stats)
    assert stats.counters == {"chunks_sent": 64.0, "steps_per_s": 512.25}
    for role in ("router", "scheduler", "learner", "actor", "api", "launcher"):
        _round_trip(Stats(**{**msgpack_fields(G.stats()), "role": role}))


def test_key_order_is_not_significant() -> None:
    data = raw(G.chunk())
    reversed_payload = pack(dict(reversed(list(data.items()))))
    assert Decoder(TrajectoryChunk).decode(reversed_payload) == G.chunk()


def test_unknown_fields_are_ignored() -> None:
    # A minor-version addition: an old receiver ignores the new key, wherever it is nested.
    data = raw(G.policy_weights())
    data["future_field"] = {"nested": [1, 2.5, None]}
    data["spec"]["future_spec_field"] = "x"
    assert Decoder(PolicyWeights).decode(pack(data)) == G.policy_weights()


def test_float_fields_accept_ints_and_float32() -> None:
    data = raw(G.stats())
    data["time"] = 1700000000
    data["counters"] = {"n": 3}
    stats = Decoder(Stats).decode(pack(data))
    assert stats.time == 1700000000.0
    assert stats.counters == {"n": 3.0}
    single = Decoder(MixingState).decode(msgpack.packb(raw(G.mixing_state()), use_single_float=True))
    assert single.p_partial == 0.25


def test_large_counters_fit() -> None:
    data = raw(G.mixing_state())
    data["global_samples"] = 2**64 - 1
    assert Decoder(MixingState).decode(pack(data)).global_samples == 2**64 - 1


# ---------------------------------------------------------------- malformed


@pytest.mark.parametrize(
    "payload",
    [b"", b"\xc1", b"\xc1\xc1\xc1\xc1", b"\xc1garbage\x00\xff", b"\x86\xa4type", b"\xdf\xff\xff\xff\xff"],
    ids=["empty", "c1", "c1s", "garbage", "cut-map", "huge-map-header"],
)
@pytest.mark.parametrize("message_type", [TrajectoryChunk, MixingState, PolicyWeights, SampleReport, Command, Stats])
def test_garbage_bytes_are_malformed(message_type: type, payload: bytes) -> None:
    assert reason(message_type, payload) == "malformed"


@pytest.mark.parametrize("stem", ["command", "mixing_state", "trajectory_chunk_discrete", "policy_weights"])
def test_every_truncation_is_malformed(stem: str) -> None:
    payload = encode(G.golden_messages()[stem])
    message_type = type(G.golden_messages()[stem])
    for cut in range(len(payload)):
        assert reason(message_type, payload[:cut]) == "malformed", cut


def test_trailing_bytes_are_malformed() -> None:
    payload = encode(G.command())
    assert reason(Command, payload + b"\x00") == "malformed"
    assert reason(Command, payload + payload) == "malformed"


# ---------------------------------------------------------------- schema


@pytest.mark.parametrize(
    ("message", "other_type"),
    [
        (G.mixing_state(), Command),
        (G.command(), MixingState),
        (G.stats(), SampleReport),
        (G.sample_report(), Stats),
        (G.chunk(), PolicyWeights),
        (G.policy_weights(), TrajectoryChunk),
    ],
    ids=lambda x: type(x).__name__ if not isinstance(x, type) else x.__name__,
)
def test_wrong_message_type_on_a_channel(message: Message, other_type: type) -> None:
    assert reason(other_type, encode(message)) == "schema"


def test_wrong_type_tag_with_right_fields() -> None:
    data = raw(G.command())
    data["type"] = "Stats"
    assert reason(Command, pack(data)) == "schema"
    data["type"] = "command"
    assert reason(Command, pack(data)) == "schema"


@pytest.mark.parametrize("value", [1, [1, 2], "Command", None, True, 1.5, b"bin"], ids=repr)
def test_not_a_map_is_schema(value: object) -> None:
    assert reason(Command, pack(value)) == "schema"


@pytest.mark.parametrize(
    "stem", ["trajectory_chunk_discrete", "trajectory_bulk", "mixing_state", "policy_weights", "sample_report",
             "command", "stats"]
)
def test_missing_required_field(stem: str) -> None:
    message = G.golden_messages()[stem]
    optional = {"args", "issued_by", "counters", "policy_state", "credits", "sample_limit", "actors",
                "iteration_start_samples", "epoch", "schedule", "minor"}
    for field in message.__struct_fields__:
        if field in optional:
            continue
        data = raw(message)
        del data[field]
        assert reason(type(message), pack(data)) == "schema", field


@pytest.mark.parametrize(
    ("stem", "field", "value"),
    [
        ("mixing_state", "seq", -1),
        ("mixing_state", "seq", "1"),
        ("mixing_state", "seq", 1.0),
        ("mixing_state", "p_partial", 1.5),
        ("mixing_state", "p_partial", -0.1),
        ("mixing_state", "p_partial", math.nan),
        ("mixing_state", "phase", "running"),
        ("mixing_state", "paused", 0),
        ("mixing_state", "accepting", None),
        ("mixing_state", "v", "1"),
        ("command", "command", "reboot"),
        ("command", "args", {"nested": {"a": 1}}),
        ("command", "args", {"list": [1]}),
        ("command", "args", {"none": None}),
        ("command", "args", {1: "int key"}),
        ("command", "issued_by", 3),
        ("stats", "role", "robot"),
        ("stats", "pid", -5),
        ("stats", "counters", {"x": "fast"}),
        ("sample_report", "dropped", {"shape": -1}),
        ("sample_report", "return_last40", "high"),
        (
            "policy_weights",
            "spec",
            {"kind": "beta", "input_dim": 1, "action_dim": 1, "hidden": [], "activation": "tanh"},
        ),
        (
            "policy_weights",
            "spec",
            {"kind": "gaussian", "input_dim": 0, "action_dim": 1, "hidden": [], "activation": "tanh"},
        ),
        (
            "policy_weights",
            "spec",
            {"kind": "gaussian", "input_dim": 1, "action_dim": 1, "hidden": [0], "activation": "tanh"},
        ),
        (
            "policy_weights",
            "spec",
            {"kind": "gaussian", "input_dim": 1, "action_dim": 1, "hidden": [], "activation": "gelu"},
        ),
        ("policy_weights", "tensors", {"w": {"dtype": "float32", "shape": [1]}}),
        ("trajectory_chunk_discrete", "env_index", -1),
        ("trajectory_chunk_discrete", "rewards", [1.0, 2.0, 3.0]),
    ],
)
def test_wrong_field_type_or_constraint_is_schema(stem: str, field: str, value: object) -> None:
    message = G.golden_messages()[stem]
    data = raw(message)
    data[field] = value
    assert reason(type(message), pack(data)) == "schema"


@pytest.mark.parametrize(
    "bad",
    ["a/b", "run*", "*", "**", "", "a" * 65, "run 1", "run\n", "ü", "a$b", "a?b", "a#b"],
    ids=repr,
)
@pytest.mark.parametrize(
    ("stem", "field"),
    [
        ("command", "run_id"),
        ("trajectory_chunk_discrete", "run_id"),
        ("trajectory_chunk_discrete", "actor_id"),
        ("sample_report", "learner_id"),
        ("stats", "process_id"),
    ],
)
def test_invalid_identifiers_rejected(stem: str, field: str, bad: str) -> None:
    message = G.golden_messages()[stem]
    data = raw(message)
    data[field] = bad
    assert reason(type(message), pack(data)) == "schema"


@pytest.mark.parametrize("good", ["a", "A-Z_0.9", "a" * 64, "run-2024.01_x"])
def test_valid_identifiers_accepted(good: str) -> None:
    data = raw(G.command())
    data["run_id"] = good
    assert Decoder(Command).decode(pack(data)).run_id == good


# ---------------------------------------------------------------- version


@pytest.mark.parametrize("v", [0, PROTOCOL_MAJOR + 1, 99, -1])
@pytest.mark.parametrize(
    "stem", ["trajectory_chunk_discrete", "mixing_state", "policy_weights", "sample_report", "command", "stats"]
)
def test_wrong_major_version(stem: str, v: int) -> None:
    message = G.golden_messages()[stem]
    data = raw(message)
    data["v"] = v
    assert reason(type(message), pack(data)) == "version"


def test_version_checked_on_construction_too() -> None:
    with pytest.raises(ProtocolError) as info:
        Command(v=2, run_id=RUN, command="stop")
    assert info.value.reason == "version"


# ---------------------------------------------------------------- shape


def _chunk_with(**changes: Any) -> bytes:
    data = raw(G.chunk())
    for name, value in changes.items():
        data[name] = value
    return pack(data)


def _arr(dtype: str, shape: list[int], values: object = None) -> dict[str, object]:
    count = math.prod(shape)
    array = np.zeros(count) if values is None else np.asarray(values)
    return {"dtype": dtype, "shape": shape, "data": array.astype(np.dtype(dtype).newbyteorder("<")).tobytes()}


@pytest.mark.parametrize(
    "changes",
    [
        {"actions": _arr("int64", [2])},
        {"log_probs": _arr("float32", [4])},
        {"terminated": _arr("bool", [2])},
        {"truncated": _arr("bool", [4])},
        {"full_obs": _arr("float32", [3, 2])},
        {"partial_obs": _arr("float32", [4, 3])},
        {"partial_obs": _arr("float64", [4, 2])},
        {"acted_partial": _arr("bool", [3])},
        {"acted_partial": _arr("uint8", [4])},
        {"actions": _arr("int32", [3])},
        {"actions": _arr("float32", [3])},
        {"actions": _arr("int64", [3, 1])},
        {"log_probs": _arr("float64", [3])},
        {"rewards": _arr("float32", [3, 1])},
        {"terminated": _arr("uint8", [3])},
        {"full_obs": _arr("float32", [4])},
        {"full_obs": _arr("float64", [4, 2]), "partial_obs": _arr("float64", [4, 2])},
        {"rewards": _arr("float32", [])},
        {"n_context": 3},
        {"n_context": 4},
        {"n_context": 6, "first_step": 5},
        {"n_context": 1, "first_step": 0},
    ],
    ids=lambda changes: ",".join(
        f"{k}={v['dtype'] + str(v['shape']) if isinstance(v, dict) else v}" for k, v in changes.items()
    ),
)
def test_inconsistent_chunk_shapes(changes: dict[str, Any]) -> None:
    assert reason(TrajectoryChunk, _chunk_with(**changes)) == "shape"


def test_empty_chunk_is_rejected() -> None:
    payload = _chunk_with(
        n_context=0,
        full_obs=_arr("float32", [1, 2]),
        partial_obs=_arr("float32", [1, 2]),
        acted_partial=_arr("bool", [1]),
        actions=_arr("int64", [0]),
        log_probs=_arr("float32", [0]),
        rewards=_arr("float32", [0]),
        terminated=_arr("bool", [0]),
        truncated=_arr("bool", [0]),
    )
    assert reason(TrajectoryChunk, payload) == "shape"


@pytest.mark.parametrize("field", ["terminated", "truncated"])
@pytest.mark.parametrize("row", [0, 1])
def test_episode_end_before_last_row(field: str, row: int) -> None:
    flags = [False, False, False]
    flags[row] = True
    changes: dict[str, Any] = {field: _arr("bool", [3], flags)}
    if field == "truncated":
        changes["terminated"] = _arr("bool", [3])
    assert reason(TrajectoryChunk, _chunk_with(**changes)) == "shape"


def test_chunk_shape_checked_on_construction_too() -> None:
    good = G.chunk()
    with pytest.raises(ProtocolError) as info:
        TrajectoryChunk(**{**msgpack_fields(good), "rewards": NDArray.from_numpy(np.zeros(2, dtype=np.float32))})
    assert info.value.reason == "shape"


def test_array_length_mismatch_inside_a_message() -> None:
    bad = {"dtype": "float32", "shape": [3], "data": f32([1, 2])}
    assert reason(TrajectoryChunk, _chunk_with(rewards=bad)) == "shape"
    data = raw(G.policy_weights())
    data["tensors"]["net.0.bias"]["data"] = b"\x00" * 15
    assert reason(PolicyWeights, pack(data)) == "shape"


# ---------------------------------------------------------------- nonfinite


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("field", ["rewards", "log_probs"])
def test_nonfinite_in_chunk_arrays(field: str, bad: float) -> None:
    array = {"dtype": "float32", "shape": [3], "data": f32([0.0, bad, 1.0])}
    assert reason(TrajectoryChunk, _chunk_with(**{field: array})) == "nonfinite"


def test_nonfinite_in_observations_and_weights() -> None:
    obs = np.zeros((4, 2), dtype="<f4")
    obs[3, 1] = np.nan
    assert (
        reason(TrajectoryChunk, _chunk_with(full_obs={"dtype": "float32", "shape": [4, 2], "data": obs.tobytes()}))
        == "nonfinite"
    )
    data = raw(G.policy_weights())
    data["tensors"]["net.2.bias"]["data"] = f32([0.0, math.inf])
    assert reason(PolicyWeights, pack(data)) == "nonfinite"


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_return_last40(bad: float) -> None:
    data = raw(G.sample_report())
    data["return_last40"] = bad
    assert reason(SampleReport, pack(data)) == "nonfinite"
    with pytest.raises(ProtocolError) as info:
        G.sample_report(return_last40=bad)
    assert info.value.reason == "nonfinite"


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_stats(bad: float) -> None:
    data = raw(G.stats())
    data["counters"] = {"ok": 1.0, "bad": bad}
    assert reason(Stats, pack(data)) == "nonfinite"
    data = raw(G.stats())
    data["time"] = bad
    assert reason(Stats, pack(data)) == "nonfinite"


# ---------------------------------------------------------------- oversized, unknown_run


def test_oversized_payload() -> None:
    payload = encode(G.chunk())
    assert Decoder(TrajectoryChunk, max_bytes=len(payload)).decode(payload) == G.chunk()
    with pytest.raises(ProtocolError) as info:
        Decoder(TrajectoryChunk, max_bytes=len(payload) - 1).decode(payload)
    assert info.value.reason == "oversized"
    # Checked before parsing: even garbage is oversized, not malformed.
    with pytest.raises(ProtocolError) as garbage:
        Decoder(Command, max_bytes=8).decode(b"\xc1" * 9)
    assert garbage.value.reason == "oversized"


def test_default_limit_is_64_mib() -> None:
    assert Decoder(Command).max_bytes == 64 * 1024 * 1024


def test_unknown_run() -> None:
    payload = encode(G.mixing_state())
    assert Decoder(MixingState).decode(payload, expected_run=RUN).run_id == RUN
    assert reason(MixingState, payload, expected_run="run-2") == "unknown_run"
    assert reason(MixingState, payload, expected_run="RUN-1") == "unknown_run"


def test_error_carries_reason_and_detail() -> None:
    error = ProtocolError("shape", "rows differ")
    assert error.reason == "shape"
    assert error.detail == "rows differ"
    assert str(error) == "shape: rows differ"
