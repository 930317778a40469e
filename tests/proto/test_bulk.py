"""TrajectoryBulk: round trips through the wire, the split back to chunks, and the vectorized checks that
reject forged fields with a reason (never any other exception)."""

from __future__ import annotations

from typing import Any

import msgpack
import msgspec
import numpy as np
import pytest

from pogrl.proto import ChunkMessage, Decoder, ProtocolError, TrajectoryBulk, TrajectoryChunk, encode
from pogrl.proto.bulk import bulk_of, split
from tests.proto.golden_loader import load_golden

G = load_golden()
CHUNKS: Decoder[Any] = Decoder(TrajectoryChunk | TrajectoryBulk)  # type: ignore[arg-type]  # the learner's decoder


def chunks() -> list[TrajectoryChunk]:
    """Three chunks of one actor and version: an episode's end, a whole episode, and a piece of an open one."""
    return [
        G.chunk(),
        msgspec.structs.replace(G.chunk(n_rows=2, n_context=0, first_step=0), env_index=2, episode_id=8),
        msgspec.structs.replace(G.chunk(n_rows=6, n_context=4, first_step=9, terminated_last=False), env_index=3,
                                episode_id=5),
    ]


def raw_bulk() -> dict[str, Any]:
    return msgpack.unpackb(encode(bulk_of(chunks(), seq=7)))


def ints(values: list[int], dtype: str = "int64") -> dict[str, Any]:
    array = np.asarray(values, dtype=np.dtype(dtype).newbyteorder("<"))
    return {"dtype": dtype, "shape": list(array.shape), "data": array.tobytes()}


def reason(payload: bytes, max_bytes: int | None = None) -> str:
    decoder = CHUNKS if max_bytes is None else Decoder(TrajectoryChunk | TrajectoryBulk,  # type: ignore[arg-type]
                                                       max_bytes=max_bytes)
    with pytest.raises(ProtocolError) as info:
        decoder.decode(payload)
    return info.value.reason


def test_a_bulk_round_trips_and_splits_into_its_chunks() -> None:
    bulk = bulk_of(chunks(), seq=7)
    back = CHUNKS.decode(encode(bulk))
    assert isinstance(back, TrajectoryBulk)
    assert back == bulk
    assert (back.segments, back.n_rows, back.n_new) == (3, 11, 6)  # rows 3 + 2 + 6, of them 1 + 0 + 4 context
    assert back.offsets.to_numpy().tolist() == [0, 3, 5, 11]
    parts = split(back, seq=20)
    assert [p.seq for p in parts] == [20, 21, 22]
    for part, original in zip(parts, chunks(), strict=True):
        assert encode(part) == encode(msgspec.structs.replace(original, seq=part.seq))
        assert CHUNKS.decode(encode(part)) == part  # the unchecked split passes every chunk check


def test_a_recurrent_bulk_carries_each_segments_state() -> None:
    recurrent = G.recurrent_chunk()
    bulk = bulk_of([recurrent, msgspec.structs.replace(recurrent, env_index=4)], seq=1)
    back = CHUNKS.decode(encode(bulk))
    assert isinstance(back, TrajectoryBulk)
    assert back.policy_state is not None
    assert back.policy_state.shape == [2, 4, 2]
    assert [encode(p) for p in split(back)] == [encode(msgspec.structs.replace(c, seq=1)) for c in
                                                (recurrent, msgspec.structs.replace(recurrent, env_index=4))]


def test_the_channel_decoder_still_takes_plain_chunks() -> None:
    assert CHUNKS.decode(encode(G.chunk())) == G.chunk()


def test_bulk_of_refuses_mixed_versions() -> None:
    with pytest.raises(ValueError, match="one policy version"):
        bulk_of([G.chunk(), msgspec.structs.replace(G.chunk(), policy_version=4)], seq=0)


def _forged(**fields: Any) -> bytes:
    data = raw_bulk()
    data.update(fields)
    return msgpack.packb(data)


def _obs_rows(rows: int, width: int = 2, value: float = 0.0, dtype: str = "float32") -> dict[str, Any]:
    array = np.full((rows, width), value, dtype=np.dtype(dtype).newbyteorder("<"))
    return {"dtype": dtype, "shape": [rows, width], "data": array.tobytes()}


@pytest.mark.parametrize(("name", "fields", "expected"), [
    ("a negative length (offsets going back)", {"offsets": ints([0, 5, 3, 11])}, "shape"),
    ("a segment of no rows", {"offsets": ints([0, 3, 3, 11])}, "shape"),
    ("offsets past the end", {"offsets": ints([0, 3, 5, 14])}, "shape"),
    ("offsets short of the end", {"offsets": ints([0, 3, 5, 10])}, "shape"),
    ("offsets not from 0", {"offsets": ints([1, 3, 5, 11])}, "shape"),
    ("offsets of the wrong count", {"offsets": ints([0, 3, 11])}, "shape"),
    ("float offsets", {"offsets": {"dtype": "float64", "shape": [4], "data": np.zeros(4).tobytes()}}, "shape"),
    ("int32 env_index", {"env_index": ints([1, 2, 3], "int32")}, "shape"),
    ("a negative episode id", {"episode_id": ints([7, -1, 5])}, "shape"),
    ("per-segment arrays of another count", {"first_step": ints([5, 0])}, "shape"),
    ("no segment at all", {"env_index": ints([]), "episode_id": ints([]), "first_step": ints([]),
                           "n_context": ints([]), "offsets": ints([0])}, "shape"),
    ("context rows as many as the rows", {"n_context": ints([3, 0, 6])}, "shape"),
    ("context rows before the episode's start", {"n_context": ints([1, 1, 4])}, "shape"),
    ("NaN in an observation", {"full_obs": _obs_rows(14, value=float("nan"))}, "nonfinite"),
    ("float64 observations", {"full_obs": _obs_rows(14, dtype="float64"),
                              "partial_obs": _obs_rows(14, dtype="float64")}, "shape"),
    ("observations without the bootstrap rows", {"full_obs": _obs_rows(11), "partial_obs": _obs_rows(11)}, "shape"),
    ("a byte count unlike the shape", {"rewards": {"dtype": "float32", "shape": [11], "data": b"\x00" * 8}}, "shape"),
    ("a policy state of the wrong shape", {"policy_state": _obs_rows(3, width=8)}, "shape"),
    ("a string seq", {"seq": "7"}, "schema"),
])
def test_forged_fields_are_rejected_with_a_reason(name: str, fields: dict[str, Any], expected: str) -> None:
    assert reason(_forged(**fields)) == expected, name


def test_an_episode_end_inside_a_segment_is_rejected() -> None:
    terminated = np.zeros(11, bool)
    terminated[0] = True  # row 0 of segment 0, whose last row is 2
    assert reason(_forged(terminated={"dtype": "bool", "shape": [11], "data": terminated.tobytes()})) == "shape"


def test_an_end_on_every_segments_last_row_is_accepted() -> None:
    terminated = np.zeros(11, bool)
    terminated[[2, 4, 10]] = True
    bulk = CHUNKS.decode(_forged(terminated={"dtype": "bool", "shape": [11], "data": terminated.tobytes()}))
    assert isinstance(bulk, TrajectoryBulk)


def test_an_oversized_bulk_is_refused_before_it_is_parsed() -> None:
    payload = encode(bulk_of(chunks(), seq=7))
    assert reason(payload, max_bytes=len(payload) - 1) == "oversized"


def test_garbage_is_malformed_and_a_truncated_bulk_never_raises_otherwise() -> None:
    payload = encode(bulk_of(chunks(), seq=7))
    assert reason(b"\xc1") == "malformed"
    for cut in range(1, len(payload), 37):
        assert reason(payload[:cut]) in ("malformed", "schema", "shape")


def test_the_chunk_message_alias_names_both_forms() -> None:
    assert set(ChunkMessage.__args__) == {TrajectoryChunk, TrajectoryBulk}  # type: ignore[attr-defined]
