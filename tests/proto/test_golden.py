"""Golden vectors: plain msgpack reads them as documented, our Decoder decodes them, and our
encoder reproduces them byte for byte. Also checks docs/protocol.md against the message types."""

from __future__ import annotations

import math
import re
import typing
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import msgpack
import msgspec
import numpy as np
import pytest
import torch

from pogrl.policy.acting import tensor_signature
from pogrl.policy.networks import PolicyNet, load_tensors
from pogrl.proto import (
    PROTOCOL_MAJOR,
    PROTOCOL_MINOR,
    ActorAccepted,
    ActorCredit,
    Command,
    Decoder,
    Keys,
    LearnerMetrics,
    Message,
    MixingState,
    NDArray,
    PolicySpec,
    PolicyWeights,
    SampleReport,
    ScheduleSpec,
    Stats,
    TrajectoryBulk,
    TrajectoryChunk,
    encode,
)
from tests.proto.golden_loader import load_golden

GOLDEN = Path(__file__).parent / "golden"
DOCS = Path(__file__).resolve().parents[2] / "docs" / "protocol.md"

G = load_golden()
EXPECTED: dict[str, Message] = G.golden_messages()
HEADER = ["type", "v", "run_id"]


def _doc_tables() -> dict[str, list[str]]:
    """Heading name -> the backticked names in the first column of the table under it."""
    tables: dict[str, list[str]] = {}
    current: str | None = None
    for line in DOCS.read_text(encoding="utf-8").splitlines():
        heading = re.match(r"^#{2,3} (\w+)", line)
        if heading:
            current = heading.group(1)
            continue
        cell = re.match(r"^\| `([a-z_0-9]+)` \|", line)
        if current and cell:
            tables.setdefault(current, []).append(cell.group(1))
    return tables


def _doc_type_cells() -> dict[str, dict[str, str]]:
    """Heading name -> field name -> the second cell (the type) of its row."""
    cells: dict[str, dict[str, str]] = {}
    current: str | None = None
    for line in DOCS.read_text(encoding="utf-8").splitlines():
        heading = re.match(r"^#{2,3} (\w+)", line)
        if heading:
            current = heading.group(1)
            continue
        cell = re.match(r"^\| `([a-z_0-9]+)` \|", line)
        if current and cell:
            cells.setdefault(current, {})[cell.group(1)] = re.split(r"(?<!\\)\|", line)[2].strip()
    return cells


def _doc_golden_rows() -> dict[str, str]:
    """File stem -> the message type named in its row of the golden-vector table."""
    text = DOCS.read_text(encoding="utf-8")
    table = text[text.index("## Golden vectors") :]
    return dict(re.findall(r"^\| `([a-z_0-9]+)\.msgpack` \| `(\w+)`", table, flags=re.MULTILINE))


DOC_TABLES = _doc_tables()
DOC_TYPES = _doc_type_cells()
MESSAGE_TYPES: tuple[type, ...] = typing.get_args(Message)


def _encoded(message: msgspec.Struct) -> list[str]:
    """The documented fields of the message's type that its encoding carries (optional ones left out at their
    default), in the documented order."""
    carried = set(msgspec.to_builtins(message))
    return [name for name in DOC_TABLES[type(message).__name__] if name in carried]


def _reachable(kind: Any, found: set[type[msgspec.Struct]]) -> set[type[msgspec.Struct]]:
    """Every struct type a decoder of `kind` (a msgspec.inspect type) can build, `kind`'s own included."""
    if isinstance(kind, msgspec.inspect.StructType):
        if kind.cls in found:
            return found
        found.add(kind.cls)
        children: list[Any] = [field.type for field in kind.fields]
    elif isinstance(kind, msgspec.inspect.DictType):
        children = [kind.key_type, kind.value_type]
    elif isinstance(kind, msgspec.inspect.ListType | msgspec.inspect.SetType | msgspec.inspect.VarTupleType):
        children = [kind.item_type]
    elif isinstance(kind, msgspec.inspect.UnionType):
        children = list(kind.types)
    else:
        children = []
    for child in children:
        _reachable(child, found)
    return found


def _structs_in(value: Any) -> Iterator[msgspec.Struct]:
    """Every struct instance inside a message, the message itself included."""
    if isinstance(value, msgspec.Struct):
        yield value
        for name in value.__struct_fields__:
            yield from _structs_in(getattr(value, name))
    elif isinstance(value, dict):
        for item in value.values():
            yield from _structs_in(item)
    elif isinstance(value, list):
        for item in value:
            yield from _structs_in(item)


REACHABLE: set[type[msgspec.Struct]] = set()
for _message_type in MESSAGE_TYPES:
    _reachable(msgspec.inspect.type_info(_message_type), REACHABLE)


def _raw(stem: str) -> dict[str, Any]:
    return msgpack.unpackb((GOLDEN / f"{stem}.msgpack").read_bytes(), raw=False, strict_map_key=True)


def _array(dtype: str, shape: list[int], values: object) -> dict[str, Any]:
    little = np.asarray(values, dtype=np.dtype(dtype).newbyteorder("<")).reshape(shape)
    return {"dtype": dtype, "shape": shape, "data": little.tobytes()}


# ---------------------------------------------------------------- the file set


def test_the_files_are_the_golden_messages() -> None:
    assert {path.stem for path in GOLDEN.glob("*.msgpack")} == set(EXPECTED)


def test_every_message_type_has_a_golden_file() -> None:
    assert {TrajectoryChunk, MixingState, PolicyWeights, SampleReport, Command, Stats, LearnerMetrics} <= set(
        MESSAGE_TYPES)  # the union is read; a type added to it needs a golden file
    missing = set(MESSAGE_TYPES) - {type(message) for message in EXPECTED.values()}
    assert not missing, f"message types without a golden vector: {sorted(t.__name__ for t in missing)}"


def test_every_reachable_type_and_field_is_in_a_golden_file() -> None:
    assert {ActorCredit, ActorAccepted, PolicySpec, ScheduleSpec, NDArray} <= REACHABLE  # the nested types
    carried: dict[type[msgspec.Struct], set[str]] = {}
    for message in EXPECTED.values():
        for struct in _structs_in(message):
            carried.setdefault(type(struct), set()).update(msgspec.to_builtins(struct))
    missing_types = REACHABLE - set(carried)
    assert not missing_types, f"types in no golden vector: {sorted(t.__name__ for t in missing_types)}"
    missing_fields = {t.__name__: sorted(set(t.__struct_fields__) - carried[t]) for t in REACHABLE}
    missing_fields = {name: fields for name, fields in missing_fields.items() if fields}
    assert not missing_fields, f"fields encoded by no golden vector: {missing_fields}"


def test_every_golden_file_has_a_row_in_the_docs() -> None:
    rows = _doc_golden_rows()
    assert sorted(rows) == sorted(EXPECTED)
    for stem, message in EXPECTED.items():
        assert rows[stem] == type(message).__name__, stem


def test_files_are_small() -> None:
    for stem in EXPECTED:
        assert (GOLDEN / f"{stem}.msgpack").stat().st_size < 2048, stem


def test_make_golden_check_passes() -> None:
    assert G.main(["--check"]) == 0


# ---------------------------------------------------------------- (c) byte for byte


@pytest.mark.parametrize("stem", sorted(EXPECTED))
def test_encoder_reproduces_file(stem: str) -> None:
    assert encode(EXPECTED[stem]) == (GOLDEN / f"{stem}.msgpack").read_bytes()


# ---------------------------------------------------------------- (b) our decoder


@pytest.mark.parametrize("stem", sorted(EXPECTED))
def test_decoder_reads_file(stem: str) -> None:
    expected = EXPECTED[stem]
    decoded = Decoder(type(expected)).decode((GOLDEN / f"{stem}.msgpack").read_bytes(), expected_run=G.RUN)
    assert decoded == expected


# ---------------------------------------------------------------- (a) plain msgpack, as documented


@pytest.mark.parametrize("stem", sorted(EXPECTED))
def test_plain_msgpack_field_names_follow_the_docs(stem: str) -> None:
    expected = EXPECTED[stem]
    name = type(expected).__name__
    raw = _raw(stem)
    assert list(raw) == HEADER + _encoded(expected)
    assert raw["type"] == name
    assert raw["v"] == PROTOCOL_MAJOR == 1
    assert raw["run_id"] == "run-1"


def test_plain_msgpack_chunk_discrete() -> None:
    raw = _raw("trajectory_chunk_discrete")
    assert raw["actor_id"] == "actor-0"
    assert (raw["env_index"], raw["episode_id"], raw["seq"], raw["policy_version"]) == (1, 7, 42, 3)
    assert (raw["first_step"], raw["n_context"]) == (5, 1)
    assert raw["full_obs"] == _array("float32", [4, 2], [0, 1, 10, 11, 20, 21, 30, 31])
    assert raw["partial_obs"] == _array("float32", [4, 2], [0, 0, 10, 0, 20, 0, 30, 0])
    assert raw["acted_partial"] == {"dtype": "bool", "shape": [4], "data": b"\x00\x01\x00\x01"}
    assert raw["actions"] == {
        "dtype": "int64",
        "shape": [3],
        "data": bytes.fromhex("00" * 8 + "01" + "00" * 7 + "02" + "00" * 7),
    }
    assert raw["log_probs"] == {"dtype": "float32", "shape": [3], "data": bytes.fromhex("000000bf 000080bf 0000c0bf")}
    assert raw["rewards"] == _array("float32", [3], [1.0, 1.5, 2.0])
    assert raw["terminated"] == {"dtype": "bool", "shape": [3], "data": b"\x00\x00\x01"}
    assert raw["truncated"] == {"dtype": "bool", "shape": [3], "data": b"\x00\x00\x00"}
    for value in raw.values():
        if isinstance(value, dict):
            assert list(value) == DOC_TABLES["Arrays"]
            assert isinstance(value["data"], bytes)


def test_plain_msgpack_chunk_continuous() -> None:
    raw = _raw("trajectory_chunk_continuous")
    assert raw["actions"] == _array("float32", [3, 2], [-0.5, -0.25, 0.0, 0.25, 0.5, 0.75])
    assert raw["terminated"]["data"] == b"\x00\x00\x00"


def test_plain_msgpack_mixing_state() -> None:
    raw = _raw("mixing_state")
    assert raw == {
        "type": "MixingState",
        "v": 1,
        "run_id": "run-1",
        "seq": 17,
        "global_samples": 12288,
        "target_samples": 1000000,
        "iteration": 6,
        "policy_version": 6,
        "p_partial": 0.25,
        "phase": "training",
        "paused": False,
        "accepting": True,
    }
    # float fields travel as float 64 (0xcb), p_partial = 0.25
    assert (
        bytes.fromhex("a9") + b"p_partial" + bytes.fromhex("cb 3fd0000000000000")
        in (GOLDEN / "mixing_state.msgpack").read_bytes()
    )


def test_plain_msgpack_mixing_state_schedules() -> None:
    assert _raw("mixing_state_schedule_step")["schedule"] == {"kind": "StepSchedule", "from_iteration": 7,
                                                              "n_mix": 500000, "levels": 4}
    assert _raw("mixing_state_schedule_exponential")["schedule"] == {"kind": "ExponentialSchedule",
                                                                     "from_iteration": 0, "n_mix": 500000,
                                                                     "rate": -2.5}
    assert _raw("mixing_state_schedule_table")["schedule"]["points"] == [[0, 0.0], [10000, 0.25], [500000, 1.0]]
    assert _raw("mixing_state_schedule_constant")["schedule"] == {"kind": "ConstantSchedule", "from_iteration": 3,
                                                                  "value": 1.0}
    assert "schedule" not in _raw("mixing_state")  # a scheduler older than minor 7


def test_plain_msgpack_policy_weights() -> None:
    raw = _raw("policy_weights")
    assert raw["version"] == 6
    assert raw["spec"] == {"kind": "categorical", "input_dim": 3, "action_dim": 2, "hidden": [4], "activation": "tanh"}
    assert list(raw["spec"]) == _encoded(G.policy_weights().spec)
    assert list(raw["tensors"]) == ["net.0.weight", "net.0.bias", "net.2.weight", "net.2.bias"]
    assert raw["tensors"]["net.2.bias"] == _array("float32", [2], [0.5, -0.5])
    assert raw["tensors"]["net.0.weight"]["shape"] == [4, 3]
    assert len(raw["tensors"]["net.0.weight"]["data"]) == 48


def test_map_header_counts_the_entries_written_and_its_width_the_entries_possible() -> None:
    # msgspec writes the count of the entries it wrote (optional fields at their default left out) in a header
    # as wide as the struct's largest count (its fields and the tag): fixmap up to 15 entries, else map16.
    for stem, message in EXPECTED.items():
        payload = (GOLDEN / f"{stem}.msgpack").read_bytes()
        possible = len(type(message).__struct_fields__) + 1
        if possible <= 15:
            assert 0x80 <= payload[0] <= 0x8F, stem
            count = payload[0] & 0x0F
        else:
            assert payload[0] == 0xDE, stem
            count = int.from_bytes(payload[1:3], "big")
        assert count == len(_raw(stem)) == len(msgspec.to_builtins(message)), stem
    assert (GOLDEN / "sample_report.msgpack").read_bytes()[:3] == bytes.fromhex("de000d")  # 13 of 17 possible


def test_plain_msgpack_chunk_recurrent() -> None:
    raw = _raw("trajectory_chunk_recurrent")
    assert list(raw)[-1] == "policy_state"
    assert raw["policy_state"] == _array("float32", [4, 2], [-0.5, -0.375, -0.25, -0.125, 0.0, 0.125, 0.25, 0.375])
    assert raw["n_context"] == 1


def test_plain_msgpack_mixing_state_credits() -> None:
    raw = _raw("mixing_state_credits")
    assert raw["credits"] == {
        "actor-0": {"granted": 12400, "accepted": 12200, "seen_below": 1700000000000042},
        "actor-1": {"granted": 96, "accepted": 88, "seen_below": 0},
    }


def test_plain_msgpack_sample_reports_with_optional_fields() -> None:
    actors = _raw("sample_report_actors")
    assert actors["sample_limit"] == 12400
    assert actors["actors"] == {"actor-0": {"accepted": 12200, "seen_below": 1700000000000042},
                                "actor-1": {"accepted": 88, "seen_below": 0}}
    resumed = _raw("sample_report_resumed")
    assert (resumed["accepted_samples"], resumed["iteration_start_samples"], resumed["epoch"]) == (12800, 12288, 2)
    assert "sample_limit" not in resumed
    assert "actors" not in resumed


def test_plain_msgpack_real_network_weights() -> None:
    squashed = _raw("policy_weights_squashed")
    assert squashed["epoch"] == 1
    assert squashed["spec"] == {"kind": "squashed_gaussian", "input_dim": 3, "action_dim": 1, "hidden": [4],
                                "activation": "relu"}
    assert squashed["tensors"]["action_scale"] == _array("float32", [1], [2.0])
    recurrent = _raw("policy_weights_recurrent")
    assert "epoch" not in recurrent
    assert recurrent["spec"] == {"kind": "categorical", "input_dim": 4, "action_dim": 2, "hidden": [],
                                 "activation": "tanh", "lstm_hidden": 2, "obs_norm": True, "critic_full": True}


@pytest.mark.parametrize("stem", ["policy_weights_squashed", "policy_weights_recurrent"])
def test_real_network_weights_have_the_networks_tensors(stem: str) -> None:
    # Names, order, dtypes and shapes as the learner's state_dict: what an actor of a real run accepts.
    weights = EXPECTED[stem]
    assert isinstance(weights, PolicyWeights)
    sent = {name: (array.dtype, tuple(array.shape)) for name, array in weights.tensors.items()}
    expected = tensor_signature(weights.spec)
    assert list(sent) == list(expected)
    assert sent == expected


def _documented_squashed_sample(tensors: dict[str, np.ndarray], x: np.ndarray, z: np.ndarray
                                ) -> tuple[np.ndarray, float]:
    """docs/protocol.md's squashed_gaussian row, in float64: the MLP, [mean, log_std] clamped to [-20, 2],
    tanh(u) * scale + bias, and the log-probability with log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))."""
    h = np.maximum(tensors["body.0.weight"] @ x + tensors["body.0.bias"], 0.0)
    out = tensors["body.2.weight"] @ h + tensors["body.2.bias"]
    mean, log_std = np.split(out, 2)
    log_std = np.clip(log_std, -20.0, 2.0)
    u = mean + np.exp(log_std) * z
    action = np.tanh(u) * tensors["action_scale"] + tensors["action_bias"]
    log_det = 2.0 * (math.log(2.0) - u - np.logaddexp(0.0, -2.0 * u))
    log_prob = np.sum(-z**2 / 2 - log_std - math.log(2 * math.pi) / 2 - log_det - np.log(tensors["action_scale"]))
    return action, float(log_prob)


@pytest.mark.parametrize(("x", "z", "action", "log_prob"), [
    ([0.0, 0.0, 0.0], [0.5], 1.991926, 1.459080),  # the worked example in the docs
    ([1.0, 1.0, 1.0], [-1.0], -1.995451, 1.282008),  # log std 7.25, clamped to 2
])
def test_squashed_gaussian_follows_the_docs(x: list[float], z: list[float], action: float, log_prob: float) -> None:
    weights = EXPECTED["policy_weights_squashed"]
    assert isinstance(weights, PolicyWeights)
    tensors = {name: array.to_numpy().astype(np.float64) for name, array in weights.tensors.items()}
    documented_action, documented_log_prob = _documented_squashed_sample(tensors, np.array(x), np.array(z))
    net = PolicyNet(weights.spec)
    load_tensors(net, weights.tensors)
    with torch.no_grad():
        actions, log_probs = net.squashed_sample(torch.tensor([x]), torch.tensor([z]))
    assert actions[0, 0].item() == pytest.approx(documented_action[0], abs=1e-5)
    assert log_probs[0].item() == pytest.approx(documented_log_prob, abs=1e-4)
    assert documented_action[0] == pytest.approx(action, abs=1e-5)
    assert documented_log_prob == pytest.approx(log_prob, abs=1e-5)


def test_plain_msgpack_sample_report() -> None:
    raw = _raw("sample_report")
    assert raw["learner_id"] == "learner-0"
    assert raw["return_last40"] == -12.5
    assert raw["dropped"] == {"stale": 2, "shape": 1}
    assert (raw["accepting"], raw["done"], raw["duplicates"]) == (True, False, 3)


def test_plain_msgpack_command() -> None:
    raw = _raw("command")
    assert raw == {
        "type": "Command",
        "v": 1,
        "run_id": "run-1",
        "command": "set_schedule",
        "args": {"schedule": "linear", "steps": 100000, "start": 1.0, "hold": True},
        "issued_by": "api",
    }
    assert len((GOLDEN / "command.msgpack").read_bytes()) == 119  # the worked example in the docs


def test_plain_msgpack_stats() -> None:
    raw = _raw("stats")
    assert (raw["role"], raw["process_id"], raw["host"], raw["pid"]) == ("actor", "actor-0", "node-a", 4242)
    assert raw["time"] == 1700000000.5
    assert raw["counters"] == {"chunks_sent": 64.0, "steps_per_s": 512.25}


def test_docs_hex_dump_matches_command_file() -> None:
    text = DOCS.read_text(encoding="utf-8")
    dump = text[text.index("Worked example, `command.msgpack`") :]
    dump = dump[dump.index("```") + 3 : dump.index("```", dump.index("```") + 3)]
    rebuilt = bytearray()
    for line in dump.strip().splitlines():
        for token in re.findall(r'"[^"]*"|\b[0-9a-f]{2}\b', line.split("map,")[0]):
            if token.startswith('"'):
                rebuilt += token[1:-1].encode()
            else:
                rebuilt.append(int(token, 16))
    assert bytes(rebuilt) == (GOLDEN / "command.msgpack").read_bytes()


# ---------------------------------------------------------------- docs follow the code


def _fields(struct: type) -> list[str]:
    return list(struct.__struct_fields__)  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    "struct", [TrajectoryChunk, TrajectoryBulk, MixingState, PolicyWeights, SampleReport, Command, Stats,
               LearnerMetrics]
)
def test_docs_list_every_message_field(struct: type) -> None:
    assert HEADER + DOC_TABLES[struct.__name__] == ["type", *_fields(struct)]


def test_docs_list_the_common_header_and_nested_types() -> None:
    assert DOC_TABLES["Messages"] == HEADER
    assert DOC_TABLES["PolicySpec"] == _fields(PolicySpec)
    assert DOC_TABLES["ActorCredit"] == _fields(ActorCredit)
    assert DOC_TABLES["ActorAccepted"] == _fields(ActorAccepted)
    assert DOC_TABLES["ScheduleSpec"] == _fields(ScheduleSpec)
    assert DOC_TABLES["Arrays"] == _fields(NDArray)


@pytest.mark.parametrize("struct", sorted(REACHABLE - {NDArray}, key=lambda t: t.__name__))
def test_docs_mark_the_fields_left_out_at_their_default(struct: type) -> None:
    omits = struct.__struct_config__.omit_defaults  # type: ignore[attr-defined]
    info = msgspec.inspect.type_info(struct)
    assert isinstance(info, msgspec.inspect.StructType)
    optional = {field.name for field in info.fields if not field.required}
    marked = {name for name, cell in DOC_TYPES[struct.__name__].items() if "omitted when" in cell}
    assert marked == (optional if omits else set())
    for name in optional:
        assert "optional" in DOC_TYPES[struct.__name__][name], name


def test_docs_name_the_code_version() -> None:
    text = DOCS.read_text(encoding="utf-8")
    assert text.startswith(f"# pogrl wire protocol (major {PROTOCOL_MAJOR}, minor {PROTOCOL_MINOR})\n")
    minors = {int(n) for n in re.findall(r"\bminor (\d+)", text, flags=re.IGNORECASE)}
    assert minors
    assert max(minors) == PROTOCOL_MINOR


def test_docs_list_every_rejection_reason() -> None:
    from pogrl.proto.errors import RejectReason

    assert sorted(DOC_TABLES["Validation"]) == sorted(RejectReason.__args__)  # type: ignore[attr-defined]


def test_docs_list_every_key_expression() -> None:
    text = DOCS.read_text(encoding="utf-8")
    keys = Keys("RUN")
    documented = [
        keys.chunk("ACTOR"),
        keys.all_chunks,
        keys.mixing,
        keys.weights,
        keys.report,
        keys.command,
        keys.stats("actor", "ID"),
        keys.all_stats,
        keys.alive("actor", "ID"),
        keys.all_alive(),
        keys.all_alive("actor"),
    ]
    for key in documented:
        templated = key.replace("RUN", "<run_id>").replace("ACTOR", "<actor_id>").replace("ID", "<id>")
        templated = templated.replace("/actor/", "/<role>/")
        assert f"`{templated}`" in text, templated


def test_tag_field_is_type() -> None:
    for message in EXPECTED.values():
        info = msgspec.inspect.type_info(type(message))
        assert isinstance(info, msgspec.inspect.StructType)
        assert info.tag_field == "type"
        assert info.tag == type(message).__name__
