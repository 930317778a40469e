"""Minor 7, MixingState.schedule (ScheduleSpec): every number bounded, exactly its kind's parameters, and an
older receiver (no such field) decodes the message all the same."""

from __future__ import annotations

import math
from typing import Any

import msgpack
import msgspec
import pytest

from pogrl.proto import PROTOCOL_MINOR, Decoder, MixingState, ProtocolError, encode
from pogrl.proto.messages import MAX_SCHEDULE_COUNT, MAX_SCHEDULE_POINTS
from tests.proto.golden_loader import load_golden

G = load_golden()


def _with_schedule(schedule: dict[str, Any]) -> bytes:
    """The golden MixingState's bytes with `schedule` as a peer could put it, unchecked by our encoder."""
    raw = msgpack.unpackb(encode(G.mixing_state()))
    return msgpack.packb({**raw, "schedule": schedule})


def test_minor_version_has_the_schedule() -> None:
    assert PROTOCOL_MINOR >= 7


@pytest.mark.parametrize("kind", sorted(G.SCHEDULES))
def test_a_schedule_round_trips(kind: str) -> None:
    state = G.mixing_state_with_schedule(kind)
    assert Decoder(MixingState).decode(encode(state), G.RUN) == state


@pytest.mark.parametrize(("schedule", "why"), [
    ({"kind": "LinearSchedule", "from_iteration": 0, "n_mix": 0}, "n_mix below 1"),
    ({"kind": "LinearSchedule", "from_iteration": 0, "n_mix": MAX_SCHEDULE_COUNT + 1}, "n_mix beyond any run"),
    ({"kind": "LinearSchedule", "from_iteration": 2**63, "n_mix": 10}, "from_iteration beyond any run"),
    ({"kind": "LinearSchedule", "from_iteration": -1, "n_mix": 10}, "a negative iteration"),
    ({"kind": "StepSchedule", "from_iteration": 0, "n_mix": 10, "levels": 10**9}, "a billion stairs"),
    ({"kind": "ExponentialSchedule", "from_iteration": 0, "n_mix": 10, "rate": 1000.0}, "exp(rate) overflows"),
    ({"kind": "ExponentialSchedule", "from_iteration": 0, "n_mix": 10, "rate": math.nan}, "a NaN rate"),
    ({"kind": "ExponentialSchedule", "from_iteration": 0, "n_mix": 10, "rate": 0.0}, "rate 0"),
    ({"kind": "ConstantSchedule", "from_iteration": 0, "value": 1.5}, "p above 1"),
    ({"kind": "TableSchedule", "from_iteration": 0, "points": []}, "an empty table"),
    ({"kind": "TableSchedule", "from_iteration": 0, "points": [[5, 0.5], [5, 1.0]]}, "samples not increasing"),
    ({"kind": "TableSchedule", "from_iteration": 0, "points": [[0, -0.5]]}, "p below 0"),
    ({"kind": "TableSchedule", "from_iteration": 0, "points": [[i, 0.5] for i in range(MAX_SCHEDULE_POINTS + 1)]},
     "too many points"),
    ({"kind": "LinearSchedule", "from_iteration": 0, "n_mix": 10, "rate": 2.0}, "another kind's parameter"),
    ({"kind": "StepSchedule", "from_iteration": 0, "n_mix": 10}, "a missing parameter"),
    ({"kind": "SneakySchedule", "from_iteration": 0, "n_mix": 10}, "an unknown kind"),
    ({"kind": "LinearSchedule", "n_mix": 10}, "no from_iteration"),
])
def test_an_absurd_schedule_fails_decoding(schedule: dict[str, Any], why: str) -> None:
    with pytest.raises(ProtocolError) as error:
        Decoder(MixingState).decode(_with_schedule(schedule), G.RUN)
    assert error.value.reason == "schema", why


def test_the_largest_bounded_values_decode() -> None:
    schedule = {"kind": "TableSchedule", "from_iteration": MAX_SCHEDULE_COUNT,
                "points": [[MAX_SCHEDULE_COUNT - 1, 0.0], [MAX_SCHEDULE_COUNT, 1.0]]}
    state = Decoder(MixingState).decode(_with_schedule(schedule), G.RUN)
    assert state.schedule is not None
    assert state.schedule.from_iteration == MAX_SCHEDULE_COUNT


def test_an_older_receiver_ignores_the_schedule_and_a_newer_one_decodes_its_absence() -> None:
    class OlderMixingState(msgspec.Struct, tag_field="type", tag="MixingState"):  # minor 6: no schedule field
        v: int
        run_id: str
        seq: int
        global_samples: int
        p_partial: float

    old = msgspec.msgpack.decode(encode(G.mixing_state_with_schedule("table")), type=OlderMixingState)
    assert (old.seq, old.global_samples, old.p_partial) == (17, 12288, 0.25)
    assert Decoder(MixingState).decode(encode(G.mixing_state()), G.RUN).schedule is None
