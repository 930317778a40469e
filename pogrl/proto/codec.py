"""MessagePack encoding and the validating decoders, one per channel."""

from __future__ import annotations

from typing import Any, Generic, TypeVar

import msgspec

from pogrl.proto.errors import ProtocolError
from pogrl.proto.messages import ChunkMessage, Message
from pogrl.proto.version import PROTOCOL_MAJOR

M = TypeVar("M", bound=Message)

DEFAULT_MAX_BYTES = 64 * 1024 * 1024

_encoder = msgspec.msgpack.Encoder()


class _Head(msgspec.Struct):
    """Just the version, read when a message fails to decode, so a newer major is named as such."""

    v: int = PROTOCOL_MAJOR


def encode(message: Message) -> bytes:
    return _encoder.encode(message)


class Decoder(Generic[M]):
    """Decodes one message type; anything else raises ProtocolError with a reason."""

    def __init__(self, message_type: type[M], max_bytes: int = DEFAULT_MAX_BYTES) -> None:
        self.message_type = message_type
        self.max_bytes = max_bytes
        self._decoder = msgspec.msgpack.Decoder(message_type)

    def decode(self, payload: bytes, expected_run: str | None = None) -> M:
        if len(payload) > self.max_bytes:
            raise ProtocolError("oversized", f"{len(payload)} bytes > limit {self.max_bytes}")
        try:
            message = self._decoder.decode(payload)
        except msgspec.ValidationError as error:
            self._raise_if_other_version(payload)
            raise ProtocolError("schema", str(error)) from error
        except msgspec.DecodeError as error:
            raise ProtocolError("malformed", str(error)) from error
        except ProtocolError as error:
            if error.reason != "version":
                self._raise_if_other_version(payload)
            raise
        if expected_run is not None and message.run_id != expected_run:
            raise ProtocolError("unknown_run", f"message for run {message.run_id!r}, this is {expected_run!r}")
        return message

    @staticmethod
    def _raise_if_other_version(payload: bytes) -> None:
        try:
            version = msgspec.msgpack.decode(payload, type=_Head).v
        except (msgspec.ValidationError, msgspec.DecodeError):
            return
        if version != PROTOCOL_MAJOR:
            raise ProtocolError("version", f"protocol major {version}, this side speaks {PROTOCOL_MAJOR}")
def chunk_decoder(max_bytes: int = DEFAULT_MAX_BYTES) -> Decoder[Any]:
    """The chunk channel's decoder: TrajectoryChunk, and (minor 8) TrajectoryBulk, told apart by the tag."""
    return Decoder(ChunkMessage, max_bytes)  # type: ignore[arg-type]  # a union of message types


CONTROL_MAX_BYTES = 1024 * 1024  # mixing, report, command, stats and metrics messages: a 4096-actor map fits
