"""The wire contract: message types, key expressions, codec, array packing."""

from pogrl.proto.arrays import NDArray
from pogrl.proto.codec import Decoder, encode
from pogrl.proto.errors import ProtocolError, RejectReason
from pogrl.proto.keys import Keys
from pogrl.proto.messages import (
    MAX_ACTORS,
    ActorAccepted,
    ActorCredit,
    ChunkMessage,
    Command,
    LearnerMetrics,
    Message,
    MixingState,
    PolicySpec,
    PolicyWeights,
    SampleReport,
    ScheduleSpec,
    Stats,
    TrajectoryBulk,
    TrajectoryChunk,
)
from pogrl.proto.version import PROTOCOL_MAJOR, PROTOCOL_MINOR

__all__ = [
    "MAX_ACTORS",
    "PROTOCOL_MAJOR",
    "PROTOCOL_MINOR",
    "ActorAccepted",
    "ActorCredit",
    "ChunkMessage",
    "Command",
    "Decoder",
    "Keys",
    "LearnerMetrics",
    "Message",
    "MixingState",
    "NDArray",
    "PolicySpec",
    "PolicyWeights",
    "ProtocolError",
    "RejectReason",
    "SampleReport",
    "ScheduleSpec",
    "Stats",
    "TrajectoryBulk",
    "TrajectoryChunk",
    "encode",
]
