"""A Zenoh router process: the rendezvous of every session of a run.

A router that listens beyond loopback must authenticate its peers and hold each to its role (access
control); without that it refuses to start unless told `insecure`, and then warns on every start.
"""

from __future__ import annotations

import logging
import threading

from pogrl.services.bus.security import BusSecurity
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings
from pogrl.services.roles.api.settings import is_loopback

log = logging.getLogger("pogrl")


class InsecureRouterError(ValueError):
    """A router asked to listen beyond loopback on an open bus."""


def endpoint_host(endpoint: str) -> str | None:
    """The host of a Zenoh endpoint (tcp/HOST:PORT, tls/[::1]:PORT#iface=...), None for a unix socket."""
    scheme, _, address = endpoint.partition("/")
    if scheme.startswith("unixsock"):
        return None  # a file on this machine: reachable by local users only
    address = address.split("?")[0].split("#")[0]
    host = address.rsplit(":", 1)[0] if ":" in address else address
    return host.strip("[]")


def exposed(listen: list[str]) -> list[str]:
    """The endpoints reachable from other machines (any host but 127.0.0.0/8, ::1 and localhost)."""
    return [e for e in listen if (host := endpoint_host(e)) is not None and not is_loopback(host)]


def check_router(listen: list[str], security: BusSecurity, insecure: bool = False) -> str | None:
    """None when the router may start quietly; a warning to log (it starts `insecure`, or authenticated but
    without TLS); InsecureRouterError when it must not start."""
    beyond = exposed(listen)
    missing = security.missing_guards()
    if not beyond:
        return None
    if not missing:
        return None if security.tls is not None else (
            f"the router listens beyond loopback ({', '.join(beyond)}) without TLS: whoever is on the path reads "
            "chunks and weights (bus.security.tls, docs/security.md)")
    problem = (f"the router listens beyond loopback ({', '.join(beyond)}) without "
               f"{' and '.join(missing)}: any peer that reaches it can forge weights, mixing and commands")
    if not insecure:
        raise InsecureRouterError(f"refusing to start: {problem} (give the run config's bus.security, see "
                                  "docs/security.md, or --insecure)")
    return f"INSECURE: {problem}"


def run_router(listen: list[str], stop: threading.Event, security: BusSecurity | None = None,
               insecure: bool = False) -> None:
    security = security or BusSecurity()
    warning = check_router(listen, security, insecure)
    if warning:
        logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
        log.warning(warning)
    bus = ZenohBus(BusSettings(mode="router", listen=listen, security=security))
    try:
        stop.wait()
    finally:
        bus.close()
