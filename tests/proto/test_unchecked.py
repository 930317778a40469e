"""Unchecked construction: the same messages as the checked constructors, and the receiver still checks."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pogrl.proto import PROTOCOL_MAJOR, Decoder, NDArray, ProtocolError, TrajectoryChunk, encode
from pogrl.proto.unchecked import unchecked_array, unchecked_chunk

SAMPLES = [
    np.arange(6, dtype=np.float32).reshape(2, 3),
    np.arange(3, dtype=np.float64),
    np.arange(4, dtype=np.int64)[::2],
    np.array([1, 2], np.int32),
    np.arange(5, dtype=np.uint8),
    np.array([True, False, True]),
    np.zeros((0, 4), np.float32),
    np.float32(2.5) * np.ones(()),
]


@pytest.mark.parametrize("array", SAMPLES, ids=lambda a: f"{a.dtype}{list(a.shape)}")
def test_unchecked_array_is_from_numpy(array: np.ndarray) -> None:
    assert unchecked_array(array) == NDArray.from_numpy(array)
    assert encode(unchecked_array(array)) == encode(NDArray.from_numpy(array))  # type: ignore[arg-type]


def test_unchecked_array_refuses_dtypes_that_cannot_travel() -> None:
    with pytest.raises(TypeError):
        unchecked_array(np.zeros(2, np.float16))


def fields(rows: int = 3, **changes: Any) -> dict[str, Any]:
    rng = np.random.default_rng(rows)
    obs = rng.normal(size=(rows + 1, 2)).astype(np.float32)
    terminated = np.zeros(rows, bool)
    terminated[-1] = True
    values: dict[str, Any] = {
        "v": PROTOCOL_MAJOR, "run_id": "run", "actor_id": "actor-0", "env_index": 2, "episode_id": 9, "seq": 4,
        "policy_version": 1, "first_step": 1, "n_context": 1, "full_obs": obs, "partial_obs": obs * 0,
        "acted_partial": np.ones(rows + 1, bool), "actions": rng.normal(size=(rows, 2)).astype(np.float32),
        "log_probs": rng.normal(size=rows).astype(np.float32), "rewards": np.ones(rows, np.float32),
        "terminated": terminated, "truncated": np.zeros(rows, bool),
        "policy_state": rng.normal(size=(4, 3)).astype(np.float32),
    }
    values.update(changes)
    return values


def build(values: dict[str, Any], wire: Any) -> dict[str, Any]:
    return {k: wire(v) if isinstance(v, np.ndarray) else v for k, v in values.items()}


def test_unchecked_chunk_is_the_checked_chunk() -> None:
    for values in (fields(), fields(policy_state=None), fields(rows=1, n_context=0, first_step=0)):
        checked = TrajectoryChunk(**build(values, NDArray.from_numpy))
        unchecked = unchecked_chunk(**build(values, unchecked_array))
        assert unchecked == checked
        assert encode(unchecked) == encode(checked)
        assert Decoder(TrajectoryChunk).decode(encode(unchecked)) == checked


def test_unchecked_chunk_needs_every_field() -> None:
    values = build(fields(), unchecked_array)
    del values["policy_state"]
    with pytest.raises(TypeError, match="exactly the fields"):
        unchecked_chunk(**values)
    with pytest.raises(TypeError, match="exactly the fields"):
        unchecked_chunk(**build(fields(), unchecked_array), extra=1)


@pytest.mark.parametrize(
    ("changes", "reason"),
    [
        ({"rewards": np.array([1.0, np.nan, 1.0], np.float32)}, "nonfinite"),
        ({"full_obs": np.full((4, 2), np.inf, np.float32)}, "nonfinite"),
        ({"log_probs": np.zeros(2, np.float32)}, "shape"),
        ({"terminated": np.ones(3, bool)}, "shape"),
        ({"n_context": 3}, "shape"),
        ({"policy_state": np.zeros((3, 3), np.float32)}, "shape"),
        ({"v": PROTOCOL_MAJOR + 1}, "version"),
    ],
)
def test_a_broken_unchecked_chunk_is_sent_but_rejected_on_decode(changes: dict[str, Any], reason: str) -> None:
    values = fields(**changes)
    with pytest.raises(ProtocolError) as checked:
        TrajectoryChunk(**build(values, NDArray.from_numpy))
    assert checked.value.reason == reason
    payload = encode(unchecked_chunk(**build(values, unchecked_array)))  # the sender's checks are skipped
    with pytest.raises(ProtocolError) as received:
        Decoder(TrajectoryChunk).decode(payload)
    assert received.value.reason == reason
