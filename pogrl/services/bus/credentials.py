"""A run's bus credentials: one user per role with a random password, the router's user dictionary and
per-role access control, an API token and (for deployments) a CA and the router's certificate (openssl).

Two entry points: `write_embedded_secrets` (every `pogrl train`, into RUN_DIR/secrets/, user/password and
access control on loopback, no TLS) and `init_deployment` (`pogrl secrets init DIR`, for compose, k8s and
several machines). Secret files are owner-only (0600) in an owner-only directory (0700).
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import subprocess
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from ipaddress import ip_address
from pathlib import Path
from typing import Any

import yaml

from pogrl.actor.robot.config import RobotConfig
from pogrl.services.bus.security import (
    PASSWORD_ENV,
    SERVICE_USERS,
    USER_ENV,
    BusSecurity,
    TlsSettings,
    UserPassword,
    check_actor_ids,
    format_credentials,
    parse_credentials,
    role_access_control,
)
from pogrl.services.config.settings import BusSettings, RunConfig
from pogrl.services.roles.api.settings import TOKEN_ENV

SECRETS_DIR = "secrets"  # under a run directory
USERS_FILE = "users"  # the router's dictionary: every user's `user:password` line
ACTORS_FILE = "actors"  # every actor's line, for replica sets that cannot tell their replicas apart
CREDENTIALS_DIR = "credentials"  # one file per user holding its own line
ACL_FILE = "access_control.json"  # the router's access_control
API_TOKEN_FILE = "api_token"  # the API's bearer token
API_URL_FILE = "api_url"  # RUN_DIR/api_url: where a local run serves its API (pogrl status/control --run-dir)
SECURITY_FILE = "bus-security.yaml"  # a run config fragment that uses the files of this directory
CA_CERT, CA_KEY, ROUTER_CERT, ROUTER_KEY = "ca.pem", "ca.key", "router.pem", "router.key"
DEFAULT_ROBOTS = (str(RobotConfig.model_fields["actor_id"].default),)  # `pogrl robot` without --robot
ATTACH_USER = "attach"  # a local run's user for actors attaching with an id it did not know (pogrl robot)
DEFAULT_HOSTS = ("router", "pogrl-router", "localhost", "127.0.0.1")  # compose, k8s, health checks
PASSWORD_BYTES = 24
CERT_DAYS = 825


class SecretsError(RuntimeError):
    """Credentials that cannot be written (the message says why)."""


def actor_user(index: int) -> str:
    """The actor id, and bus user, of local actor number `index` (`pogrl actor --index`)."""
    return f"actor-{index}"


@dataclass(frozen=True)
class RunCredentials:
    """The bus users of one run and their passwords: the service roles, and each actor by its id."""

    run_id: str
    actors: tuple[str, ...]
    passwords: Mapping[str, str]
    any_actor: tuple[str, ...] = ()  # users that may act as an actor of any id

    @classmethod
    def generate(cls, run_id: str, actors: Iterable[str], any_actor: Sequence[str] = ()) -> RunCredentials:
        ids = check_actor_ids(actors)
        users = (*SERVICE_USERS, *ids, *any_actor)
        return cls(run_id, ids, {user: secrets.token_urlsafe(PASSWORD_BYTES) for user in users}, tuple(any_actor))

    def lines(self, users: Iterable[str] | None = None) -> str:
        chosen = self.passwords if users is None else {u: self.passwords[u] for u in users}
        return format_credentials(dict(chosen))

    def access_control(self) -> dict[str, Any]:
        return role_access_control(self.run_id, self.actors, any_actor=self.any_actor)

    def env(self, user: str) -> dict[str, str]:
        """The environment that makes a child process authenticate as `user`."""
        return {USER_ENV: user, PASSWORD_ENV: self.passwords[user]}


def private_dir(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    path.chmod(0o700)
    return path


def write_secret(path: Path, text: str, mode: int = 0o600) -> Path:
    """Write `text` to `path` with `mode` from its first byte on (a new file, then renamed over the old)."""
    temporary = path.with_name(f".{path.name}.{secrets.token_hex(4)}")
    descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
    try:
        with os.fdopen(descriptor, "w") as handle:
            handle.write(text)
        temporary.chmod(mode)  # the umask may have narrowed it
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return path


# -- the embedded default (`pogrl train`) --------------------------------------------------------------------

@dataclass(frozen=True)
class EmbeddedSecrets:
    """RUN_DIR/secrets/ of a `pogrl train`: made afresh at every start, so a process of an earlier start
    (or anyone who read an earlier file) can no longer join."""

    directory: Path
    credentials: RunCredentials
    api_token: str | None  # generated when the run serves its API and $POGRL_API_TOKEN is unset

    @property
    def security(self) -> BusSecurity:
        users = self.directory / USERS_FILE
        return BusSecurity(usrpwd=UserPassword(credentials_file=users, dictionary_file=users),
                           access_control_file=self.directory / ACL_FILE)

    def secured(self, config: RunConfig) -> RunConfig:
        """The run config with this run's bus security (what RUN_DIR/config.yaml records)."""
        return config.model_copy(update={"bus": config.bus.model_copy(update={"security": self.security})})

    def client(self, endpoint: str, user: str) -> BusSettings:
        return BusSettings(mode="client", connect=[endpoint], security=self.security.as_user(user))

    def child_env(self, name: str) -> dict[str, str]:
        """The environment of the launcher's child `name` (router, scheduler, api, learner, actor-N): its
        own user and password; the API also its token."""
        env = self.credentials.env(name) if name in self.credentials.passwords else {}
        if name == "api" and self.api_token is not None:
            env[TOKEN_ENV] = self.api_token
        return env


def write_embedded_secrets(run_dir: Path, config: RunConfig, api_port: int | None,
                           environ: Mapping[str, str] | None = None) -> EmbeddedSecrets:
    """Fresh credentials for a local run's roles (its actors, the default robot, the attach user) in
    RUN_DIR/secrets/, and (with `api_port`) the API's token and address for `pogrl status/control --run-dir`."""
    env = os.environ if environ is None else environ
    directory = private_dir(run_dir / SECRETS_DIR)
    actors = [*(actor_user(i) for i in range(config.actors)), *DEFAULT_ROBOTS]
    credentials = RunCredentials.generate(config.run_id, actors, any_actor=(ATTACH_USER,))
    write_secret(directory / USERS_FILE, credentials.lines())
    write_secret(directory / ACL_FILE, json.dumps(credentials.access_control(), indent=1) + "\n")
    token = None
    if api_port is not None and not env.get(TOKEN_ENV, "").strip():
        token = secrets.token_urlsafe(32)
        write_secret(directory / API_TOKEN_FILE, token + "\n")
    else:
        (directory / API_TOKEN_FILE).unlink(missing_ok=True)  # an earlier start's token no longer opens anything
    write_api_url(run_dir, config.api.host, api_port)
    return EmbeddedSecrets(directory, credentials, token)


def write_api_url(run_dir: Path, host: str, port: int | None) -> None:
    path = run_dir / API_URL_FILE
    if not port:  # no API, or an ephemeral port nobody knows yet
        path.unlink(missing_ok=True)
        return
    dial = "127.0.0.1" if host in ("0.0.0.0", "::", "[::]") else host
    path.write_text(f"http://{f'[{dial}]' if ':' in dial else dial}:{port}\n")


def attach_user(security: BusSecurity, actor_id: str) -> str:
    """The bus user of an actor that attaches to a run (`pogrl robot`): its own id when the run's credentials
    name it, else a local run's attach user."""
    usrpwd = security.usrpwd
    if usrpwd is None or usrpwd.credentials_file is None:
        return actor_id
    try:
        users = parse_credentials(usrpwd.credentials_file.read_text(), str(usrpwd.credentials_file))
    except (OSError, ValueError):
        return actor_id  # opening the session reports what is wrong with the file
    return ATTACH_USER if actor_id not in users and ATTACH_USER in users else actor_id


def read_api_token(run_dir: Path) -> str | None:
    """The API token a local run generated, None when it has none."""
    return _read_or_none(run_dir / SECRETS_DIR / API_TOKEN_FILE)


def read_api_url(run_dir: Path) -> str | None:
    """Where a local run serves its API, None when it serves none."""
    return _read_or_none(run_dir / API_URL_FILE)


def _read_or_none(path: Path) -> str | None:
    try:
        return path.read_text().strip() or None
    except FileNotFoundError:
        return None


# -- deployments (`pogrl secrets init`) ---------------------------------------------------------------------

def _san(hosts: Sequence[str]) -> str:
    entries = []
    for host in hosts:
        try:
            entries.append(f"IP:{ip_address(host)}")
        except ValueError:
            entries.append(f"DNS:{host}")
    return ",".join(entries)


def _openssl(*args: str, cwd: Path) -> None:
    try:
        subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)
    except subprocess.CalledProcessError as error:
        raise SecretsError(f"openssl {args[0]} failed: {error.stderr.decode(errors='replace').strip()}") from error


def make_certificates(directory: Path, run_id: str, hosts: Sequence[str], key_mode: int) -> list[Path]:
    """A private CA (EC P-256) and the router's certificate naming every host clients dial, as
    deploy/zenoh/gen-certs.sh makes them. The CA key stays owner-only whatever `key_mode` is."""
    if shutil.which("openssl") is None:
        raise SecretsError("openssl is not installed: install it, or give --no-tls")
    curve = ("-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes")
    with tempfile.TemporaryDirectory(dir=directory) as work_dir:
        work = Path(work_dir)  # inside the 0700 directory: keys are never readable by others, even briefly
        _openssl("req", "-x509", *curve, "-days", str(CERT_DAYS), "-keyout", CA_KEY, "-out", CA_CERT,
                 "-subj", f"/CN=pogrl CA {run_id}", "-addext", "basicConstraints=critical,CA:TRUE",
                 "-addext", "keyUsage=critical,keyCertSign,cRLSign", cwd=work)
        _openssl("req", *curve, "-keyout", ROUTER_KEY, "-out", "router.csr", "-subj", f"/CN={hosts[0]}", cwd=work)
        (work / "router.ext").write_text(f"subjectAltName={_san(hosts)}\nbasicConstraints=critical,CA:FALSE\n"
                                         "keyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth\n")
        _openssl("x509", "-req", "-in", "router.csr", "-CA", CA_CERT, "-CAkey", CA_KEY, "-set_serial",
                 f"0x{secrets.token_hex(16)}", "-days", str(CERT_DAYS), "-out", ROUTER_CERT, "-extfile", "router.ext",
                 cwd=work)
        written = []
        for name, mode in ((CA_CERT, 0o644), (CA_KEY, 0o600), (ROUTER_CERT, 0o644), (ROUTER_KEY, key_mode)):
            (work / name).chmod(mode)
            written.append(Path(shutil.move(work / name, directory / name)))
    return written


def deployment_security(directory: Path, tls: bool) -> BusSecurity:
    """The bus security of a run config that uses the files `init_deployment` wrote to `directory`
    (on the router's host: there `users` holds every user's password)."""
    users = directory / USERS_FILE
    tls_settings = TlsSettings(root_ca_certificate=directory / CA_CERT, certificate=directory / ROUTER_CERT,
                               private_key=directory / ROUTER_KEY) if tls else None
    return BusSecurity(tls=tls_settings, usrpwd=UserPassword(credentials_file=users, dictionary_file=users),
                       access_control_file=directory / ACL_FILE)


def security_fragment(run_id: str, security: BusSecurity) -> str:
    body = {"bus": {"security": security.model_dump(mode="json", exclude_none=True)}}
    return (f"# pogrl secrets init --run-id {run_id}: the bus section of the run config (docs/security.md).\n"
            "# Endpoints become tls/HOST:7447 with tls; processes on other hosts point credentials_file at\n"
            "# their own file (credentials/USER, or actors for a set of actor replicas).\n"
            + yaml.safe_dump(body, sort_keys=False))


def init_deployment(directory: Path, run_id: str, actors: int, robots: Sequence[str] = DEFAULT_ROBOTS,
                    hosts: Sequence[str] = DEFAULT_HOSTS, tls: bool = True, container_readable: bool = False,
                    force: bool = False) -> list[Path]:
    """Write a deployment's credentials to `directory`; the paths written. `container_readable`: secret
    files 0644 (the directory stays 0700), for compose, whose file secrets keep the host file's mode."""
    if (directory / USERS_FILE).exists() and not force:
        raise SecretsError(f"{directory / USERS_FILE} exists: a running deployment uses it (--force replaces "
                           "every credential)")
    if actors < 0:
        raise SecretsError("--actors must be 0 or more")
    credentials = RunCredentials.generate(run_id, [*(actor_user(i) for i in range(actors)), *robots])
    mode = 0o644 if container_readable else 0o600
    private_dir(directory)
    own = private_dir(directory / CREDENTIALS_DIR)
    written = [write_secret(directory / USERS_FILE, credentials.lines(), mode),
               write_secret(directory / ACTORS_FILE, credentials.lines(credentials.actors), mode)]
    written += [write_secret(own / user, credentials.lines([user]), mode) for user in credentials.passwords]
    written.append(write_secret(directory / ACL_FILE, json.dumps(credentials.access_control(), indent=1) + "\n",
                                mode))
    written.append(write_secret(directory / API_TOKEN_FILE, secrets.token_urlsafe(32) + "\n", mode))
    if tls:
        written += make_certificates(directory, run_id, [*hosts, *(h for h in DEFAULT_HOSTS if h not in hosts)],
                                     mode)
    security = deployment_security(directory.resolve(), tls)
    written.append(write_secret(directory / SECURITY_FILE, security_fragment(run_id, security), 0o644))
    return written
