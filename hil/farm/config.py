"""zenoh sessions of the farm: explicit endpoints, no scouting, authentication off loopback.

Every session the farm opens is built here, never from zenoh's default configuration:
listen and connect endpoints are given explicitly, multicast and gossip scouting are off, and
the link lease is short (1 s), so the death of a process (its liveliness tokens) is noticed
within about a second. A listener on anything but loopback needs authentication (zenoh's
user/password with a dictionary file, or TLS with client certificates) and gets the access
control list below, which lets only the lab's users reach the farm's keys.
"""

from __future__ import annotations

import ipaddress
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zenoh

from hil.farm.keys import ROOT

DEFAULT_PORT = 7447
DEFAULT_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_PORT}"
CONNECT_ENV = "HIL_ZENOH_CONNECT"  # comma-separated endpoints
USER_ENV = "HIL_ZENOH_USER"
PASSWORD_ENV = "HIL_ZENOH_PASSWORD"
LEASE_MS = 1000  # the link lease: a dead peer's tokens go within about this
KEEP_ALIVE = 4  # keep-alive messages per lease
ACL_MESSAGES = ["put", "delete", "declare_subscriber", "query", "reply", "declare_queryable",
                "liveliness_token", "liveliness_query", "declare_liveliness_subscriber"]


class FarmConfigError(ValueError):
    """A farm endpoint or security setting that cannot be used; the message says how to fix
    it."""


@dataclass
class Security:
    """How a session authenticates (and, when it listens, whom it lets in)."""

    user: str | None = None  # this session's credentials (zenoh user/password)
    password: str | None = None
    dictionary: Path | None = None  # a listener's `user:password` lines
    allow_users: list[str] = field(default_factory=list)  # the ACL's users (default: all)
    tls_root_ca: Path | None = None  # TLS (tls/ endpoints) with client certificates
    tls_cert: Path | None = None
    tls_key: Path | None = None

    @property
    def authenticates_clients(self) -> bool:
        """True when a listener with this security checks who connects."""
        return self.dictionary is not None or (
            self.tls_root_ca is not None and self.tls_cert is not None
            and self.tls_key is not None)

    @classmethod
    def from_env(cls) -> Security:
        """Credentials from HIL_ZENOH_USER / HIL_ZENOH_PASSWORD (none if unset)."""
        return cls(user=os.environ.get(USER_ENV) or None,
                   password=os.environ.get(PASSWORD_ENV) or None)


def endpoint_host(endpoint: str) -> str:
    """The host of 'tcp/HOST:PORT' ('[::1]' -> '::1'); FarmConfigError if it is not one."""
    proto, slash, rest = endpoint.partition("/")
    if not slash or proto not in ("tcp", "tls", "quic", "udp"):
        raise FarmConfigError(
            f"endpoint {endpoint!r}: write PROTO/HOST:PORT with PROTO tcp or tls, e.g. "
            f"{DEFAULT_ENDPOINT}")
    addr = rest.split("#", 1)[0].split("?", 1)[0]
    host, colon, port = addr.rpartition(":")
    if not colon or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise FarmConfigError(
            f"endpoint {endpoint!r}: {port!r} is not a port (0..65535); e.g. {DEFAULT_ENDPOINT}")
    return host.strip("[]")


def is_loopback(endpoint: str) -> bool:
    """True for an endpoint on 127.0.0.0/8, ::1 or localhost."""
    host = endpoint_host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: treated as a network address


def connect_endpoints(explicit: str | Sequence[str] | None = None) -> list[str]:
    """Where a client connects: `explicit` (a string may hold several, comma-separated),
    else HIL_ZENOH_CONNECT, else the local router/server on tcp/127.0.0.1:7447."""
    if explicit:
        raw = explicit.split(",") if isinstance(explicit, str) else list(explicit)
    else:
        raw = os.environ.get(CONNECT_ENV, DEFAULT_ENDPOINT).split(",")
    eps = [e.strip() for e in raw if e.strip()]
    for e in eps:
        endpoint_host(e)
    return eps


def acl(users: Sequence[str]) -> dict[str, Any]:
    """The access-control list of a listener with authentication: everything is denied but
    the farm's keys, and those only to the authenticated `users`."""
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": [{"id": "farm", "messages": ACL_MESSAGES, "flows": ["ingress", "egress"],
                   "permission": "allow", "key_exprs": [f"{ROOT}/**"]}],
        "subjects": [{"id": "lab", "usernames": list(users)}],
        "policies": [{"id": "lab-uses-farm", "rules": ["farm"], "subjects": ["lab"]}],
    }


def dictionary_users(path: Path) -> list[str]:
    """The user names of a `user:password` dictionary file; FarmConfigError if unusable."""
    try:
        lines = path.read_text().splitlines()
    except OSError as e:
        raise FarmConfigError(f"--auth-dictionary {path}: cannot read it ({e.strerror})") from None
    users = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        user, colon, pw = line.partition(":")
        if not colon or not user or not pw:
            raise FarmConfigError(f"{path}:{n}: write one `user:password` per line")
        users.append(user)
    if not users:
        raise FarmConfigError(f"{path}: no `user:password` line; add one per lab user")
    return users


# How long a peer tries its connect endpoints when its session opens.
CONNECT_TIMEOUT_MS = 10000


def make_config(mode: str = "peer", *, listen: Sequence[str] = (), connect: Sequence[str] = (),
                security: Security | None = None) -> zenoh.Config:
    """A zenoh configuration with explicit endpoints, scouting off and a short lease.
    A non-loopback listener without client authentication is refused (FarmConfigError)."""
    if mode not in ("peer", "client", "router"):
        raise FarmConfigError(f"zenoh mode {mode!r}: use peer, client or router")
    sec = security or Security()
    for e in [*listen, *connect]:
        endpoint_host(e)
    open_to_network = [e for e in listen if not is_loopback(e)]
    if open_to_network and not sec.authenticates_clients:
        raise FarmConfigError(
            f"listening on {', '.join(open_to_network)} without authentication is refused: "
            "anyone on that network could drive the rigs. Give --auth-dictionary FILE "
            "(`user:password` lines; clients set HIL_ZENOH_USER/HIL_ZENOH_PASSWORD) or TLS "
            "client certificates (--tls-root-ca, --tls-cert, --tls-key, a tls/ endpoint), or "
            f"listen on loopback ({DEFAULT_ENDPOINT})")
    if open_to_network and sec.dictionary is None:
        tls_only = [e for e in open_to_network if not e.startswith("tls/")]
        if tls_only:
            raise FarmConfigError(
                f"{', '.join(tls_only)}: with TLS client certificates (and no password "
                "dictionary) every network endpoint must be tls/HOST:PORT")
    cfg = zenoh.Config()
    ins = cfg.insert_json5
    ins("mode", json.dumps(mode))
    ins("listen/endpoints", json.dumps(list(listen)))
    ins("connect/endpoints", json.dumps(list(connect)))
    ins("scouting/multicast/enabled", "false")
    ins("scouting/gossip/enabled", "false")
    ins("transport/link/tx/lease", str(LEASE_MS))
    ins("transport/link/tx/keep_alive", str(KEEP_ALIVE))
    if mode != "router":  # a peer talks to the endpoints it is given, not to others it hears of
        ins("connect/exit_on_failure", "true")
        # and gives up on them within a bound (zenoh's peer default retries for ever, so a
        # server started against an absent router would wait silently)
        ins("connect/timeout_ms", str(CONNECT_TIMEOUT_MS))
    if sec.user is not None or sec.password is not None:
        if not (sec.user and sec.password):
            raise FarmConfigError("zenoh authentication needs both a user and a password "
                                  f"(--user/--password or {USER_ENV}/{PASSWORD_ENV})")
        ins("transport/auth/usrpwd/user", json.dumps(sec.user))
        ins("transport/auth/usrpwd/password", json.dumps(sec.password))
    if sec.dictionary is not None:
        users = dictionary_users(sec.dictionary)
        ins("transport/auth/usrpwd/dictionary_file", json.dumps(str(sec.dictionary)))
        if sec.user is None:  # a listener must present credentials of its own as well
            ins("transport/auth/usrpwd/user", json.dumps("farm"))
            ins("transport/auth/usrpwd/password", json.dumps(os.urandom(12).hex()))
        ins("access_control", json.dumps(acl(sec.allow_users or users)))
    if sec.tls_root_ca is not None:
        ins("transport/link/tls/root_ca_certificate", json.dumps(str(sec.tls_root_ca)))
    if sec.tls_cert is not None and sec.tls_key is not None:
        ins("transport/link/tls/listen_certificate", json.dumps(str(sec.tls_cert)))
        ins("transport/link/tls/listen_private_key", json.dumps(str(sec.tls_key)))
        ins("transport/link/tls/connect_certificate", json.dumps(str(sec.tls_cert)))
        ins("transport/link/tls/connect_private_key", json.dumps(str(sec.tls_key)))
        ins("transport/link/tls/enable_mtls", "true")
    return cfg


def open_session(mode: str = "peer", *, listen: Sequence[str] = (),
                 connect: Sequence[str] = (), security: Security | None = None) -> zenoh.Session:
    """A zenoh session of the farm (see make_config); FarmConfigError when zenoh cannot open
    it (nothing listening at the connect endpoints, a bad credential, a port in use)."""
    cfg = make_config(mode, listen=listen, connect=connect, security=security)
    try:
        return zenoh.open(cfg)
    except zenoh.ZError as e:
        where = ", ".join(connect) or ", ".join(listen)
        raise FarmConfigError(
            f"zenoh could not open a session ({mode}) on {where}: {str(e).split(' at ')[0]}. "
            "Is a farm server or router listening there (`hil farm serve`, `hil farm "
            f"router`), and are the credentials right ({USER_ENV}/{PASSWORD_ENV})?") from None
