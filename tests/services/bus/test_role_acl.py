"""Per-role access control (bus_security.role_access_control) against a real Zenoh router on loopback: each
role's user can do what its service does, and what a role may not put never reaches any subscriber.

A negative is proven, not waited for: after its forged messages the forger puts a message it may put, and an
observer that receives everything of the run sees that control message arrive with nothing forged before it
(one session, one link, one priority: Zenoh keeps their order).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from pogrl.core import Inbox
from pogrl.proto import Keys
from pogrl.services.bus.security import (
    API_USER,
    CONTROL_USER,
    LEARNER_USER,
    SCHEDULER_USER,
    BusSecurity,
    UserPassword,
    format_credentials,
    role_access_control,
)
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings

RUN = "acl"
KEYS = Keys(RUN)
ACTORS = ("actor-0", "actor-1", "robot-0")
ATTACH = "attach"  # may act as an actor of any id (a local run's robots)
OBSERVER = "observer"  # test-only: may receive everything of the run, put nothing
DEADLINE_S = 10.0


def _with_observer(acl: dict) -> dict:
    """The run's access control plus a subject that may subscribe to (and liveliness-watch) all of the run."""
    everything = f"{KEYS.prefix}/**"
    rules = [{"id": "observer/in", "messages": ["declare_subscriber", "declare_liveliness_subscriber",
                                                "liveliness_query"], "flows": ["ingress"], "permission": "allow",
              "key_exprs": [everything]},
             {"id": "observer/out", "messages": ["put", "liveliness_token"], "flows": ["egress"],
              "permission": "allow", "key_exprs": [everything]}]
    return {**acl, "rules": [*acl["rules"], *rules], "subjects": [*acl["subjects"], {"id": OBSERVER,
                                                                                    "usernames": [OBSERVER]}],
            "policies": [*acl["policies"], {"id": OBSERVER, "rules": ["observer/in", "observer/out"],
                                            "subjects": [OBSERVER]}]}


@pytest.fixture(scope="module")
def bus(tmp_path_factory: pytest.TempPathFactory, free_port: Callable[[], int]) -> Iterator[dict[str, ZenohBus]]:
    """A router with the run's access control, and one session per user (name -> session)."""
    directory = tmp_path_factory.mktemp("acl")
    users = [LEARNER_USER, SCHEDULER_USER, API_USER, CONTROL_USER, *ACTORS, ATTACH, OBSERVER]
    credentials = directory / "users"
    credentials.write_text(format_credentials({u: f"pw-{u}-0123456789" for u in users}))
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    acl = _with_observer(role_access_control(RUN, ACTORS, any_actor=[ATTACH]))
    opened = [ZenohBus(BusSettings(mode="router", listen=[endpoint], security=BusSecurity(
        usrpwd=UserPassword(dictionary_file=credentials), access_control=acl)))]
    sessions: dict[str, ZenohBus] = {}
    try:
        for user in users:
            security = BusSecurity(usrpwd=UserPassword(user=user, credentials_file=credentials))
            sessions[user] = ZenohBus(BusSettings(mode="client", connect=[endpoint], security=security))
            opened.append(sessions[user])
        yield sessions
    finally:
        for session in reversed(opened):
            session.close()


def _until(inbox: Inbox, payload: bytes, resend: Callable[[], None] | None = None) -> list[bytes]:
    """The payloads `inbox` receives up to and including `payload` (re-sent while it has not come)."""
    seen: list[bytes] = []
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        if resend is not None:
            resend()
        sample = inbox.get(timeout=0.05)
        while sample is not None:
            seen.append(sample.payload)
            if sample.payload == payload:
                return seen
            sample = inbox.get(timeout=0.01)
    raise AssertionError(f"{payload!r} never arrived (saw {seen[:5]})")


def _delivers(bus: dict[str, ZenohBus], publisher: str, key: str, subscribers: list[str]) -> None:
    payload = f"{publisher}->{key}".encode()
    inboxes = {name: bus[name].subscribe(key).inbox for name in subscribers}
    for name, inbox in inboxes.items():
        _until(inbox, payload, lambda: bus[publisher].publish(key, payload, reliable=True))
        assert name  # reached


@pytest.mark.parametrize(("publisher", "key", "subscribers"), [
    ("actor-0", KEYS.chunk("actor-0"), [LEARNER_USER]),
    ("robot-0", KEYS.chunk("robot-0"), [LEARNER_USER]),
    (ATTACH, KEYS.chunk("wam-0"), [LEARNER_USER]),
    (ATTACH, KEYS.stats("actor", "wam-0"), [API_USER]),
    ("actor-1", KEYS.stats("actor", "actor-1"), [API_USER]),
    (LEARNER_USER, KEYS.weights, ["actor-0", "robot-0"]),
    (LEARNER_USER, KEYS.report, [SCHEDULER_USER, API_USER, CONTROL_USER]),
    (LEARNER_USER, KEYS.learner_metrics, [API_USER]),
    (LEARNER_USER, KEYS.stats("learner", LEARNER_USER), [API_USER]),
    (SCHEDULER_USER, KEYS.mixing, ["actor-1", LEARNER_USER, API_USER, CONTROL_USER]),  # the learner: the schedule
    (SCHEDULER_USER, KEYS.stats("scheduler", SCHEDULER_USER), [API_USER]),
    (API_USER, KEYS.command, [LEARNER_USER, SCHEDULER_USER, "actor-0", CONTROL_USER]),
    (CONTROL_USER, KEYS.command, [LEARNER_USER, SCHEDULER_USER, "robot-0", API_USER]),
])
def test_each_role_reaches_the_roles_that_read_it(bus: dict[str, ZenohBus], publisher: str, key: str,
                                                  subscribers: list[str]) -> None:
    _delivers(bus, publisher, key, subscribers)


def test_actors_get_the_learners_weights_from_its_queryable(bus: dict[str, ZenohBus]) -> None:
    served = bus[LEARNER_USER].serve(KEYS.weights, lambda: b"weights-v1")
    try:
        deadline = time.monotonic() + DEADLINE_S
        replies: list[bytes] = []
        while not replies and time.monotonic() < deadline:
            replies = bus["actor-1"].query(KEYS.weights, timeout=1.0)
        assert replies == [b"weights-v1"]
    finally:
        served.close()


def test_liveliness_tokens_of_each_role_are_seen_by_those_who_watch(bus: dict[str, ZenohBus]) -> None:
    tokens = [bus["actor-0"].token(KEYS.alive("actor", "actor-0")),
              bus[LEARNER_USER].token(KEYS.alive("learner", LEARNER_USER)),
              bus[SCHEDULER_USER].token(KEYS.alive("scheduler", SCHEDULER_USER))]
    expected = {KEYS.alive("actor", "actor-0"), KEYS.alive("learner", LEARNER_USER),
                KEYS.alive("scheduler", SCHEDULER_USER)}
    try:
        for watcher in (SCHEDULER_USER, API_USER, "actor-1", CONTROL_USER, LEARNER_USER):  # health checks too
            deadline = time.monotonic() + DEADLINE_S
            seen: set[str] = set()
            while not expected <= seen and time.monotonic() < deadline:
                seen = set(bus[watcher].alive(KEYS.all_alive()))
            assert expected <= seen, watcher
    finally:
        for token in tokens:
            token.close()


# Forged puts: (forger, the keys it must not put, a key it may put as the control message)
FORGERIES = [
    ("actor-0", [KEYS.weights, KEYS.report, KEYS.mixing, KEYS.command, KEYS.learner_metrics, KEYS.chunk("actor-1"),
                 KEYS.chunk("robot-0"), KEYS.stats("actor", "actor-1"), KEYS.stats("learner", LEARNER_USER),
                 f"{KEYS.prefix}/chunk/*"], KEYS.chunk("actor-0")),
    ("robot-0", [KEYS.weights, KEYS.command, KEYS.chunk("actor-0")], KEYS.chunk("robot-0")),
    (ATTACH, [KEYS.weights, KEYS.report, KEYS.mixing, KEYS.command, KEYS.stats("learner", LEARNER_USER)],
     KEYS.chunk("wam-0")),
    (LEARNER_USER, [KEYS.mixing, KEYS.command, KEYS.chunk("actor-0")], KEYS.report),
    (SCHEDULER_USER, [KEYS.weights, KEYS.report, KEYS.command], KEYS.mixing),
    (API_USER, [KEYS.weights, KEYS.mixing, KEYS.report, KEYS.chunk("actor-0")], KEYS.command),
    (CONTROL_USER, [KEYS.weights, KEYS.mixing, KEYS.report], KEYS.command),
]


@pytest.mark.parametrize(("forger", "forbidden", "allowed"), FORGERIES, ids=[f[0] for f in FORGERIES])
def test_what_a_role_may_not_put_never_reaches_a_subscriber(bus: dict[str, ZenohBus], forger: str,
                                                            forbidden: list[str], allowed: str) -> None:
    observer = bus[OBSERVER].subscribe(f"{KEYS.prefix}/**").inbox
    # the run's receivers on the forbidden keys (not the forger: a session delivers its own puts to itself)
    real = [bus[name].subscribe(key).inbox for key in forbidden if "*" not in key
            for name in (LEARNER_USER, API_USER, "actor-1") if name != forger]
    _until(observer, b"ready", lambda: bus[forger].publish(allowed, b"ready", reliable=True))  # observer in place
    for key in forbidden:
        bus[forger].publish(key, b"forged", reliable=True)
    bus[forger].publish(allowed, b"after", reliable=True)  # after the forged ones, on the same link
    assert b"forged" not in _until(observer, b"after")
    assert all(b"forged" not in [s.payload for s in inbox.drain()] for inbox in real)


def test_an_actor_can_serve_no_weights_nor_declare_another_ones_token(bus: dict[str, ZenohBus]) -> None:
    served = bus[LEARNER_USER].serve(KEYS.weights, lambda: b"true-weights")
    forged = bus["actor-0"].serve(KEYS.weights, lambda: b"forged-weights")
    tokens = [bus["actor-0"].token(KEYS.alive("actor", "actor-1")),
              bus["actor-0"].token(KEYS.alive("learner", "learner-2"))]
    try:
        # the router takes the forger's declarations before this put of the same session
        _until(bus[OBSERVER].subscribe(KEYS.chunk("actor-0")).inbox, b"declared",
               lambda: bus["actor-0"].publish(KEYS.chunk("actor-0"), b"declared", reliable=True))
        replies: list[bytes] = []
        deadline = time.monotonic() + DEADLINE_S
        while len(replies) < 5 and time.monotonic() < deadline:
            replies += bus["actor-1"].query(KEYS.weights, timeout=1.0)
        assert replies
        assert set(replies) == {b"true-weights"}
        alive = set(bus[OBSERVER].alive(KEYS.all_alive()))
        assert not {KEYS.alive("actor", "actor-1"), KEYS.alive("learner", "learner-2")} & alive
    finally:
        for handle in (served, forged, *tokens):
            handle.close()


def test_a_role_reads_only_what_its_service_reads(bus: dict[str, ZenohBus]) -> None:
    """Chunks go to the learner only: an actor, the API or the control user subscribing to them gets nothing."""
    snoopers = {name: bus[name].subscribe(KEYS.all_chunks).inbox for name in ("actor-1", API_USER, CONTROL_USER)}
    commands = {name: bus[name].subscribe(KEYS.command).inbox for name in snoopers}

    def round_trip(word: str) -> None:
        """A command each snooper may receive: the router has processed all it did before, in order."""
        for name, inbox in commands.items():
            payload = f"{word}-{name}".encode()
            _until(inbox, payload, lambda p=payload: bus[API_USER].publish(KEYS.command, p, reliable=True))

    round_trip("ready")  # the snooping subscriptions were declared before these
    learner = bus[LEARNER_USER].subscribe(KEYS.all_chunks).inbox
    _until(learner, b"chunk", lambda: bus["actor-0"].publish(KEYS.chunk("actor-0"), b"chunk", reliable=True))
    round_trip("after")  # routed after the chunk, so queued behind it had the chunk been allowed
    assert {name: inbox.drain() for name, inbox in snoopers.items()} == {name: [] for name in snoopers}


def test_the_access_control_is_default_deny_and_names_every_actor() -> None:
    acl = role_access_control(RUN, ACTORS)
    assert acl["enabled"] is True
    assert acl["default_permission"] == "deny"
    assert all(rule["permission"] == "allow" for rule in acl["rules"])
    own = {s["id"]: s["usernames"] for s in acl["subjects"] if s["id"].startswith("actor:")}
    assert own == {f"actor:{a}": [a] for a in ACTORS}
    puts = {k for r in acl["rules"] if r["id"] == "actor:robot-0/publish/ingress" for k in r["key_exprs"]}
    assert puts == {KEYS.chunk("robot-0"), KEYS.stats("actor", "robot-0")}
    with pytest.raises(ValueError, match="bus user of a service"):
        role_access_control(RUN, ["learner"])
    with pytest.raises(ValueError, match="given twice"):
        role_access_control(RUN, ["a", "a"])
    with pytest.raises(ValueError, match="valid key segment"):
        role_access_control(RUN, ["a/b"])
    by_certificate = role_access_control(RUN, ACTORS, identity="cert_common_names")
    assert {"id": "actor:actor-0", "cert_common_names": ["actor-0"]} in by_certificate["subjects"]


def test_a_missing_credentials_file_is_named_before_any_session(tmp_path: Path) -> None:
    from pogrl.services.bus.zenoh_security import BusSecurityError, security_values

    security = BusSecurity(usrpwd=UserPassword(user="actor-0", credentials_file=tmp_path / "missing"))
    with pytest.raises(BusSecurityError, match="credentials_file"):
        security_values(BusSettings(mode="client", connect=["tcp/127.0.0.1:1"], security=security), {})
