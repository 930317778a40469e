"""Key expressions: every key of a run, liveliness parsing, invalid segments."""

from __future__ import annotations

import pytest

from pogrl.proto import Keys

ROLES = ["router", "scheduler", "learner", "actor", "api", "launcher"]
BAD_SEGMENTS = ["", "a/b", "*", "**", "run*", "a b", "a" * 65, "run\n", "\nrun", "ü", "a$b", "a?b", "a#b", "/"]


def test_every_key_of_a_run() -> None:
    keys = Keys("run-1")
    assert keys.prefix == "pogrl/run-1"
    assert keys.chunk("actor-0") == "pogrl/run-1/chunk/actor-0"
    assert keys.all_chunks == "pogrl/run-1/chunk/*"
    assert keys.mixing == "pogrl/run-1/mixing"
    assert keys.weights == "pogrl/run-1/weights"
    assert keys.report == "pogrl/run-1/report"
    assert keys.command == "pogrl/run-1/command"
    assert keys.stats("actor", "actor-0") == "pogrl/run-1/stats/actor/actor-0"
    assert keys.all_stats == "pogrl/run-1/stats/**"
    assert keys.alive("learner", "learner-0") == "pogrl/run-1/alive/learner/learner-0"
    assert keys.all_alive() == "pogrl/run-1/alive/**"
    assert keys.all_alive("actor") == "pogrl/run-1/alive/actor/*"


def test_runs_do_not_share_keys() -> None:
    a, b = Keys("a"), Keys("b")
    assert a.mixing != b.mixing
    assert not b.chunk("x").startswith(a.prefix + "/")


@pytest.mark.parametrize("role", ROLES)
@pytest.mark.parametrize("process_id", ["p", "actor-0", "host.1_x", "a" * 64])
def test_parse_alive_round_trip(role: str, process_id: str) -> None:
    keys = Keys("run-1")
    assert Keys.parse_alive(keys.alive(role, process_id)) == (role, process_id)  # type: ignore[arg-type]
    assert keys.stats(role, process_id).split("/")[-2:] == [role, process_id]  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "key",
    [
        "pogrl/run-1/alive/actor",
        "pogrl/run-1/alive/actor/a/b",
        "pogrl/run-1/stats/actor/a",
        "other/run-1/alive/actor/a",
        "pogrl/run-1/alive",
        "",
        "pogrl/run-1/chunk/a-0",
    ],
)
def test_parse_alive_rejects_other_keys(key: str) -> None:
    with pytest.raises(ValueError, match="not a liveliness key"):
        Keys.parse_alive(key)


@pytest.mark.parametrize("bad", BAD_SEGMENTS, ids=repr)
def test_invalid_run_id(bad: str) -> None:
    with pytest.raises(ValueError, match="not a valid key segment"):
        Keys(bad)


@pytest.mark.parametrize("bad", BAD_SEGMENTS, ids=repr)
def test_invalid_process_segments(bad: str) -> None:
    keys = Keys("run-1")
    with pytest.raises(ValueError, match="not a valid key segment"):
        keys.chunk(bad)
    with pytest.raises(ValueError, match="not a valid key segment"):
        keys.stats("actor", bad)
    with pytest.raises(ValueError, match="not a valid key segment"):
        keys.alive("actor", bad)


@pytest.mark.parametrize("good", ["a", "Z", "0", "run-1", "r.u_n-1", "a" * 64])
def test_valid_segments(good: str) -> None:
    assert Keys(good).chunk(good) == f"pogrl/{good}/chunk/{good}"
