"""The services of one run and their commands: one description for the local launcher, `pogrl cluster up`,
deploy/compose.yml and deploy/k8s (tests/deploy checks that all of them agree).

Placement (where the config file lies, which endpoint the router listens on and the others dial, where
run directories go, how the API binds) is the only thing that differs between them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

SERVICES = ("router", "scheduler", "api", "learner", "actor")  # start order; the router first, actors last
CORE = ("router", "scheduler", "learner")  # a run fails when one of these exits
ENVIRONMENT = {"OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}  # every service (one torch thread per core)
ROUTER_PORT = 7447


@dataclass(frozen=True)
class Placement:
    config: str  # the run config file every service reads
    connect: str  # the endpoint every service dials, e.g. tcp/router:7447
    listen: str  # the endpoint the router listens on, e.g. tcp/0.0.0.0:7447
    run_dir: str  # the learner's run directory
    api_port: int = 8000
    api_host: str | None = None  # None: the config's api.host (127.0.0.1 by default)
    api_token_file: str | None = None  # a mounted secret holding the API token
    router_config: bool = False  # pass --config to the router (needed for bus.security)
    resume: bool = False
    scheduler_state: bool = False  # the scheduler keeps its state file in run_dir (local processes)
    # Containers restart in place (compose, k8s): the learner resumes from a checkpoint when there is one, the
    # scheduler from its state file in `scheduler_dir` (its own volume there) when there is one.
    restart_in_place: bool = False
    scheduler_dir: str | None = None  # with restart_in_place; None: run_dir


@dataclass(frozen=True)
class Service:
    name: str  # compose service name; actors are actor-0, actor-1, ... locally
    role: str  # the `pogrl ROLE` subcommand
    args: tuple[str, ...]  # the whole command after `pogrl`, role first
    environment: dict[str, str] = field(default_factory=lambda: dict(ENVIRONMENT))


def local_placement(config: str, endpoint: str, run_dir: str, api_port: int = 8000) -> Placement:
    """One machine: the router listens on the endpoint everyone dials (tcp/127.0.0.1:PORT)."""
    return Placement(config=config, connect=endpoint, listen=endpoint, run_dir=run_dir, api_port=api_port,
                     scheduler_state=True)


def service_args(role: str, placement: Placement, index: int | None = None) -> tuple[str, ...]:
    """The command line of one role (for actors without `index`: the replica template, index added per replica)."""
    p = placement
    common = ("--config", p.config, "--connect", p.connect)
    if role == "router":
        return ("router", "--listen", p.listen, *(("--config", p.config) if p.router_config else ()))
    if role == "scheduler":
        if p.restart_in_place:
            return ("scheduler", *common, "--run-dir", p.scheduler_dir or p.run_dir, "--resume")
        state = ("--run-dir", p.run_dir, *(("--resume",) if p.resume else ())) if p.scheduler_state else ()
        return ("scheduler", *common, *state)
    if role == "api":
        extra = (*(("--host", p.api_host) if p.api_host else ()),
                 *(("--token-file", p.api_token_file) if p.api_token_file else ()))
        return ("api", *common, "--api-port", str(p.api_port), *extra)
    if role == "learner":
        resume = ("--resume",) if p.resume else ("--resume-if-present",) if p.restart_in_place else ()
        return ("learner", *common, "--run-dir", p.run_dir, *resume)
    if role == "actor":
        return ("actor", *common, *(("--index", str(index)) if index is not None else ()))
    raise ValueError(f"unknown role {role!r}; one of {', '.join(SERVICES)}")


def services(placement: Placement, actors: int, api: bool = True, only: tuple[str, ...] | None = None) -> list[Service]:
    """The run's processes in start order: router, scheduler, (api), learner, actor-0 .. actor-(N-1).
    `only` keeps some roles (one host of a multi-host run)."""
    chosen = [r for r in SERVICES if (api or r != "api") and (only is None or r in only)]
    out: list[Service] = []
    for role in chosen:
        if role == "actor":
            out += [Service(f"actor-{i}", "actor", service_args("actor", placement, i)) for i in range(actors)]
        else:
            out.append(Service(role, role, service_args(role, placement)))
    return out
