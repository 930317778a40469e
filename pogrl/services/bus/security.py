"""Security settings of the bus (`bus.security` in a run config) and the access control of a run's roles.

Plain data only; pogrl/services/bus/zenoh_security.py turns them into Zenoh config inserts.
Secrets never live in the run config itself: it names files (mounted secrets), and the user and password
can also come from $POGRL_BUS_USER / $POGRL_BUS_PASSWORD.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, model_validator

from pogrl.proto import Keys

PASSWORD_ENV = "POGRL_BUS_PASSWORD"  # the password of this process's user, wins over any file
USER_ENV = "POGRL_BUS_USER"  # the user this process authenticates as, wins over its role's user

# The bus users of a run's services; each is also that service's process id (stats and liveliness keys).
# Every actor (robots and foreign clients included) is a user of its own, named by its actor id.
LEARNER_USER = "learner"
SCHEDULER_USER = "scheduler"
API_USER = "api"
CONTROL_USER = "control"  # operator tools on the bus: `pogrl train`'s launcher, `pogrl cluster up`
SERVICE_USERS = (LEARNER_USER, SCHEDULER_USER, API_USER, CONTROL_USER)


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", use_attribute_docstrings=True)


class TlsSettings(_Frozen):
    """Zenoh's TLS transport: certificates as files (mounted secrets)."""

    root_ca_certificate: Path
    """The CA that signed the router's certificate (and the clients' under mtls)."""
    certificate: Path | None = None
    """Listeners: their server certificate; connectors under mtls: their own."""
    private_key: Path | None = None
    """The key of `certificate`."""
    mtls: bool = False
    """Routers demand a client certificate signed by the CA."""
    verify_name_on_connect: bool = True
    """A client checks that the router's certificate names the host it dials."""
    required: bool = True
    """Refuse to open a session on any endpoint that is not tls/ or quic/."""

    @model_validator(mode="after")
    def _pair(self) -> TlsSettings:
        if (self.certificate is None) != (self.private_key is None):
            raise ValueError("tls.certificate and tls.private_key go together")
        return self


class UserPassword(_Frozen):
    """Zenoh's user/password authentication: the secrets as files, never in the run config."""

    user: str | None = None
    """The user this process authenticates as; a role's own process uses its role's user instead ($POGRL_BUS_USER wins
    over both)."""
    password_file: Path | None = None
    """A file holding its password ($POGRL_BUS_PASSWORD wins)."""
    credentials_file: Path | None = None
    """A file of `user:password` lines: the process takes its user's line (after password_file); one file serves
    replicas that cannot tell themselves apart (pogrl secrets init)."""
    dictionary_file: Path | None = None
    """Listeners (routers): the accepted users, one `user:password` a line."""


class BusSecurity(_Frozen):
    """The bus's TLS, authentication and access control (docs/security.md)."""

    tls: TlsSettings | None = None
    """Zenoh's TLS transport (endpoints tls/HOST:PORT)."""
    usrpwd: UserPassword | None = None
    """Zenoh's user/password authentication."""
    access_control: dict[str, Any] | None = None
    """Zenoh's `access_control` object, applied by routers."""
    access_control_file: Path | None = None
    """Or a JSON file holding that object (pogrl secrets init writes one)."""

    @model_validator(mode="after")
    def _one_access_control(self) -> BusSecurity:
        if self.access_control is not None and self.access_control_file is not None:
            raise ValueError("give access_control or access_control_file, not both")
        return self

    @property
    def enabled(self) -> bool:
        return any(part is not None for part in (self.tls, self.usrpwd, self.access_control,
                                                 self.access_control_file))

    def as_user(self, user: str | None) -> BusSecurity:
        """The same settings for a process that authenticates as `user` (its role's user)."""
        if user is None or self.usrpwd is None:
            return self
        return self.model_copy(update={"usrpwd": self.usrpwd.model_copy(update={"user": user})})

    def missing_guards(self) -> list[str]:
        """What a router reachable beyond loopback lacks to tell peers apart and hold each to its role."""
        missing = []
        if not ((self.usrpwd is not None and self.usrpwd.dictionary_file is not None)
                or (self.tls is not None and self.tls.mtls)):
            missing.append("authentication (bus.security.usrpwd.dictionary_file, or tls with mtls)")
        if self.access_control is None and self.access_control_file is None:
            missing.append("access control (bus.security.access_control_file)")
        return missing


def parse_credentials(text: str, source: str) -> dict[str, str]:
    """`user:password` lines (the router's dictionary format) -> {user: password}; blank lines and # skipped."""
    credentials: dict[str, str] = {}
    for number, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        user, colon, password = line.partition(":")
        if not colon or not user or not password:
            raise ValueError(f"{source}:{number} is not a `user:password` line")
        credentials[user] = password
    return credentials


def format_credentials(credentials: dict[str, str]) -> str:
    return "".join(f"{user}:{password}\n" for user, password in credentials.items())


# -- per-role access control --------------------------------------------------------------------------------

Identity = Literal["usernames", "cert_common_names"]


@dataclass(frozen=True)
class Grant:
    """What one role may do on the bus, as the key expressions of each bus verb (pogrl/services/bus/memory.py)."""

    publish: tuple[str, ...] = ()  # put
    subscribe: tuple[str, ...] = ()  # declare a subscriber and receive the puts
    serve: tuple[str, ...] = ()  # declare a queryable, receive the queries, reply
    query: tuple[str, ...] = ()  # query and receive the replies
    token: tuple[str, ...] = ()  # declare a liveliness token
    watch: tuple[str, ...] = ()  # liveliness subscribers and queries (who is alive)
    discover: tuple[str, ...] = ()  # learn which subscribers and queryables exist: a Zenoh client sends a put
    # (or a query) only once the router has told it of a match, and the declaration it is told of has the
    # subscriber's key expression (the learner's chunk/*), wider than the key the client may put


# (verb, messages, flow): ingress is what the router takes from the subject, egress what it sends it.
_VERBS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("publish", ("put",), "ingress"),
    ("subscribe", ("declare_subscriber",), "ingress"),
    ("subscribe", ("put",), "egress"),
    ("serve", ("declare_queryable", "reply"), "ingress"),
    ("serve", ("query",), "egress"),
    ("query", ("query",), "ingress"),
    ("query", ("reply",), "egress"),
    ("token", ("liveliness_token",), "ingress"),
    ("watch", ("declare_liveliness_subscriber", "liveliness_query"), "ingress"),
    ("watch", ("liveliness_token",), "egress"),
    ("discover", ("declare_subscriber", "declare_queryable"), "egress"),
)


def run_keys(keys: Keys) -> str:
    """Every key of the run."""
    return f"{keys.prefix}/**"


def role_grants(keys: Keys) -> dict[str, Grant]:
    """The run's service roles and what each really does (learner, scheduler and actor services, the API's
    feed and control router, the launcher's Watch and stop command, the containers' health checks)."""
    alive, run = (keys.all_alive(),), (run_keys(keys),)  # liveliness: membership and every health check
    return {
        LEARNER_USER: Grant(
            publish=(keys.weights, keys.report, keys.learner_metrics, keys.stats("learner", LEARNER_USER)),
            subscribe=(keys.all_chunks, keys.mixing, keys.command), serve=(keys.weights,),
            token=(keys.alive("learner", LEARNER_USER),), watch=alive, discover=run),
        SCHEDULER_USER: Grant(
            publish=(keys.mixing, keys.stats("scheduler", SCHEDULER_USER)), subscribe=(keys.report, keys.command),
            token=(keys.alive("scheduler", SCHEDULER_USER),), watch=alive, discover=run),
        API_USER: Grant(
            publish=(keys.command,),
            subscribe=(keys.mixing, keys.report, keys.all_stats, keys.command, keys.learner_metrics), watch=alive,
            discover=run),
        CONTROL_USER: Grant(publish=(keys.command,), subscribe=(keys.mixing, keys.report, keys.command),
                            watch=alive, discover=run),
    }


def actor_grants(keys: Keys, actor_id: str | None) -> tuple[Grant, Grant]:
    """(what every actor may do, what only this actor may do: put and declare under its own id; with
    `actor_id` None, under any actor id)."""
    shared = Grant(subscribe=(keys.weights, keys.mixing, keys.command), query=(keys.weights,),
                   watch=(keys.all_alive(),), discover=(run_keys(keys),))
    if actor_id is None:
        return shared, Grant(publish=(keys.all_chunks, f"{keys.prefix}/stats/actor/*"),
                             token=(keys.all_alive("actor"),))
    own = Grant(publish=(keys.chunk(actor_id), keys.stats("actor", actor_id)), token=(keys.alive("actor", actor_id),))
    return shared, own


def _rules(name: str, grant: Grant) -> list[dict[str, Any]]:
    rules = []
    for verb, messages, flow in _VERBS:
        key_exprs: tuple[str, ...] = getattr(grant, verb)
        if key_exprs:
            rules.append({"id": f"{name}/{verb}/{flow}", "messages": list(messages), "flows": [flow],
                          "permission": "allow", "key_exprs": list(key_exprs)})
    return rules


def check_actor_ids(actors: Iterable[str]) -> tuple[str, ...]:
    """The actor ids, each a valid key segment, distinct, and none a service's user."""
    ids = tuple(actors)
    for actor_id in ids:
        Keys("run").chunk(actor_id)  # raises ValueError for an invalid key segment
        if actor_id in SERVICE_USERS:
            raise ValueError(f"actor id {actor_id!r} is the bus user of a service")
    duplicates = sorted({a for a in ids if ids.count(a) > 1})
    if duplicates:
        raise ValueError(f"actor ids given twice: {', '.join(duplicates)}")
    return ids


def role_access_control(run_id: str, actors: Sequence[str], identity: Identity = "usernames",
                        any_actor: Sequence[str] = ()) -> dict[str, Any]:
    """The router's access_control for one run: each service user may do what its role does, each actor user
    (named by its actor id) may put chunks and stats under its own id only; everything else is denied.
    `identity`: subjects match Zenoh usernames, or the common names of mTLS client certificates.
    `any_actor`: users that may act as an actor of any id (a local run's attach user, for a robot whose id
    was not known when the run started; only the run's own OS user can read its password)."""
    keys = Keys(run_id)
    ids = check_actor_ids([*actors, *any_actor])[:len(actors)]
    rules: list[dict[str, Any]] = []
    subjects: list[dict[str, Any]] = []
    policies: list[dict[str, Any]] = []

    def add(name: str, users: list[str], grant: Grant) -> None:
        own = _rules(name, grant)
        rules.extend(own)
        subjects.append({"id": name, identity: users})
        policies.append({"id": name, "rules": [r["id"] for r in own], "subjects": [name]})

    for user, grant in role_grants(keys).items():
        add(user, [user], grant)
    if ids or any_actor:
        add("actors", [*ids, *any_actor], actor_grants(keys, None)[0])
    for actor_id in ids:
        add(f"actor:{actor_id}", [actor_id], actor_grants(keys, actor_id)[1])
    if any_actor:
        add("any-actor", list(any_actor), actor_grants(keys, None)[1])
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}
