"""Minor 6, PolicyWeights.epoch (the learner's incarnation): it round trips, is left out of the encoding
at 0 (a fresh run's weights are the bytes of minor 5), an older receiver ignores it, and it is a uint."""

from __future__ import annotations

import msgpack
import msgspec
import pytest

from pogrl.proto import PROTOCOL_MINOR, Decoder, PolicyWeights, ProtocolError, encode
from tests.proto.golden_loader import load_golden

G = load_golden()


def test_minor_version_has_the_epoch() -> None:
    assert PROTOCOL_MINOR >= 6


def test_epoch_round_trips() -> None:
    weights = msgspec.structs.replace(G.policy_weights(), epoch=3)
    assert Decoder(PolicyWeights).decode(encode(weights), G.RUN) == weights
    assert msgpack.unpackb(encode(weights))["epoch"] == 3


def test_epoch_0_is_not_encoded_and_a_payload_without_it_is_epoch_0() -> None:
    assert "epoch" not in msgpack.unpackb(encode(G.policy_weights()))
    assert Decoder(PolicyWeights).decode(encode(G.policy_weights())).epoch == 0


def test_an_older_receiver_ignores_the_epoch() -> None:
    class OldPolicyWeights(msgspec.Struct, tag_field="type", tag="PolicyWeights"):  # the minor-5 schema
        v: int
        run_id: str
        version: int
        iteration: int
        spec: dict[str, object]
        tensors: dict[str, object]

    old = msgspec.msgpack.decode(encode(msgspec.structs.replace(G.policy_weights(), epoch=2)), type=OldPolicyWeights)
    assert (old.version, old.iteration) == (6, 6)


@pytest.mark.parametrize("value", [-1, "1", 1.5, None])
def test_an_epoch_that_is_not_a_uint_is_schema(value: object) -> None:
    raw = msgpack.unpackb(encode(G.policy_weights()))
    raw["epoch"] = value
    with pytest.raises(ProtocolError) as info:
        Decoder(PolicyWeights).decode(msgpack.packb(raw))
    assert info.value.reason == "schema"
