"""Using rigs of the farm from anywhere: listing, locking, watching, and the zenoh target.

`make_target("zenoh://bench-1")` (or `zenoh://bench-1?connect=tcp/127.0.0.1:7447`, else
HIL_ZENOH_CONNECT, else tcp/127.0.0.1:7447) is a Target like any other: its capabilities are
the served target's, open() takes the rig's lock (or uses a lock handed over in
HIL_FARM_TOKEN by `hil farm lock RIG -- CMD`) and powers it on, each step is one query with
the client's StepInputs and the rig's StepOutputs in reply, close() powers it off and
releases the lock. So pytest --hil-target, `hil run` and `hil fuzz` drive a remote rig
unchanged.
"""

from __future__ import annotations

import atexit
import os
import secrets
import socket
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import parse_qs

import zenoh

from hil.farm import keys, wire
from hil.farm.config import Security, connect_endpoints, open_session
from hil.targets.base import StepInputs, StepOutputs, Target, TargetError
from hil.targets.serial_board import check_schedule

TOKEN_ENV = "HIL_FARM_TOKEN"  # "rig=token[,rig=token...]": locks held by a parent process
OWNER_ENV = "HIL_FARM_OWNER"
QUERY_TIMEOUT_S = 10.0

_sessions: dict[tuple[int, tuple[str, ...], str | None], zenoh.Session] = {}
_sessions_mu = threading.Lock()


class FarmError(TargetError):
    """The farm refused or could not do something; the message says what and how to fix it."""


class RigGone(FarmError):
    """The rig did not answer a step: its serving process died or is stuck (not the
    firmware's doing)."""


class FirmwareDied(FarmError):
    """The firmware of the rig crashed or hung during a step (`died`: crash, hang, killed)."""

    def __init__(self, message: str, died: str, t_ns: int | None) -> None:
        super().__init__(message)
        self.died = died
        self.t_ns = t_ns


def default_owner() -> str:
    """Who locks: HIL_FARM_OWNER, else user@host:pid."""
    env = os.environ.get(OWNER_ENV)
    if env:
        return env
    user = os.environ.get("USER") or os.environ.get("LOGNAME") or "someone"
    return f"{user}@{socket.gethostname()}:{os.getpid()}"


def shared_session(connect: Sequence[str] | None = None,
                   security: Security | None = None) -> zenoh.Session:
    """One client session per process and endpoints (a fork gets its own)."""
    eps = tuple(connect_endpoints(list(connect) if connect else None))
    sec = security or Security.from_env()
    key = (os.getpid(), eps, sec.user)
    with _sessions_mu:
        s = _sessions.get(key)
        if s is None or s.is_closed():
            s = _sessions[key] = open_session("client", connect=eps, security=sec)
    return s


@atexit.register
def _close_sessions() -> None:
    for key, s in list(_sessions.items()):
        if key[0] == os.getpid():
            try:
                s.close()
            except Exception:  # noqa: BLE001 - at exit, nothing to be done
                pass
    _sessions.clear()


def query(session: zenoh.Session, key: str, req: Any = None, *,
          timeout_s: float = QUERY_TIMEOUT_S, what: str = "") -> Any:
    """One request to one queryable; its decoded reply, or FarmError with the rig's refusal
    (or saying that nobody answered)."""
    payload = wire.encode(req) if req is not None else None
    replies = list(session.get(key, payload=payload, timeout=timeout_s))
    return _one_reply(replies, key, what)


def _one_reply(replies: list[zenoh.Reply], key: str, what: str) -> Any:
    for r in replies:
        if r.ok is not None:
            return wire.decode(r.ok.payload.to_bytes(), what or key)
        if r.err is not None:
            raise FarmError(r.err.payload.to_bytes().decode(errors="replace"))
    rig = keys.rig_of(key)
    raise FarmError(
        f"rig {rig!r} did not answer ({what or key}): it is not served on the farm reached "
        f"here, or this client may not use it. `hil farm ls` lists the rigs; check "
        f"--connect / HIL_ZENOH_CONNECT and the credentials")


def list_rigs(session: zenoh.Session, *, timeout_s: float = 2.0) -> list[dict[str, Any]]:
    """The description of every rig served (present by its liveliness token), by name."""
    alive = {keys.rig_of(str(r.ok.key_expr)) for r in
             session.liveliness().get(f"{keys.ROOT}/*/alive", timeout=timeout_s) if r.ok}
    infos: dict[str, dict[str, Any]] = {}
    for r in session.get(f"{keys.ROOT}/*/info", timeout=timeout_s,
                         target=zenoh.QueryTarget.ALL,
                         consolidation=zenoh.ConsolidationMode.NONE):
        if r.ok is not None:
            d = wire.decode(r.ok.payload.to_bytes(), "info")
            if isinstance(d, dict) and d.get("name") in alive:
                infos[d["name"]] = d
    for name in alive - set(infos):  # present, but its info did not come (busy, denied)
        infos[name] = {"name": name, "state": "unknown", "description": "(no answer)"}
    return [infos[n] for n in sorted(infos)]


def delegated_token(rig: str) -> str | None:
    """The token of `rig` handed down in HIL_FARM_TOKEN, if any."""
    for part in os.environ.get(TOKEN_ENV, "").split(","):
        name, eq, token = part.strip().partition("=")
        if eq and name == rig and token:
            return token
    return None


class Lock:
    """An exclusive lock of a rig, held while this object lives: a liveliness token and a
    lease renewed every lease/3 by a thread."""

    def __init__(self, session: zenoh.Session, rig: str, *, owner: str | None = None,
                 lease_s: float = 3.0) -> None:
        self.session = session
        self.rig = rig
        self.owner = owner or default_owner()
        self.lease_s = lease_s
        self.lock_id = secrets.token_hex(8)
        self.token: str | None = None
        self.since = 0.0
        self.lost: str | None = None  # why the lock was lost while held (renewal refused)
        self._live: zenoh.LivelinessToken | None = None
        self._stop = threading.Event()
        self._renewer: threading.Thread | None = None

    def acquire(self, wait_s: float = 0.0, poll_s: float = 0.1) -> Lock:
        """Take the lock; retry for wait_s while someone else holds it; FarmError if not."""
        self._live = self.session.liveliness().declare_token(keys.holder(self.rig, self.lock_id))
        deadline = time.monotonic() + wait_s
        try:
            while True:
                try:
                    rep = query(self.session, keys.lock(self.rig),
                                {"op": "acquire", "owner": self.owner, "lock_id": self.lock_id,
                                 "lease_s": self.lease_s}, what="lock")
                    break
                except FarmError as e:
                    if "is locked by" not in str(e) or time.monotonic() >= deadline:
                        raise
                    time.sleep(poll_s)
        except BaseException:
            self._live.undeclare()
            self._live = None
            raise
        self.token = rep["token"]
        self.since = rep["since"]
        self._stop.clear()
        self._renewer = threading.Thread(target=self._renew, name=f"lease-{self.rig}",
                                         daemon=True)
        self._renewer.start()
        return self

    def _renew(self) -> None:
        while not self._stop.wait(self.lease_s / 3):
            try:
                query(self.session, keys.lock(self.rig), {"op": "renew", "token": self.token},
                      timeout_s=self.lease_s, what="renew")
            except FarmError as e:
                self.lost = str(e)
                return
            except zenoh.ZError as e:
                self.lost = str(e)
                return

    def release(self) -> None:
        """Give the lock back (idempotent; never raises for a rig already gone)."""
        self._stop.set()
        if self._renewer is not None:
            self._renewer.join(timeout=2)
            self._renewer = None
        if self.token is not None:
            try:
                query(self.session, keys.lock(self.rig), {"op": "release", "token": self.token},
                      timeout_s=2.0, what="unlock")
            except (FarmError, zenoh.ZError):
                pass  # released already (lease, break) or the rig is gone
            self.token = None
        if self._live is not None:
            self._live.undeclare()
            self._live = None

    def __enter__(self) -> Lock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def parse_url(spec: str) -> tuple[str, list[str] | None]:
    """('bench-1', endpoints or None) from 'zenoh://bench-1[?connect=EP[,EP]]' or 'bench-1'."""
    rest = spec.removeprefix("zenoh:").removeprefix("//")
    name, _, qs = rest.partition("?")
    name = name.rstrip("/")
    params = parse_qs(qs, keep_blank_values=True)
    unknown = set(params) - {"connect"}
    if unknown:
        raise ValueError(f"target {spec!r}: unknown option(s) {', '.join(sorted(unknown))}; "
                         "the one option is ?connect=tcp/HOST:PORT")
    keys.check_rig_name(name)
    eps = [e for v in params.get("connect", []) for e in v.split(",") if e] or None
    return name, eps


class ZenohTarget(Target):
    """A rig of the farm, reached over zenoh (see the module doc)."""

    kind = "zenoh"

    def __init__(self, rig: str, *, connect: Sequence[str] | None = None,
                 security: Security | None = None, session: zenoh.Session | None = None,
                 owner: str | None = None, lock_wait_s: float = 0.0, lease_s: float = 3.0,
                 timeout_s: float = QUERY_TIMEOUT_S, mcs: int | None = None,
                 **_serial_opts: Any) -> None:
        super().__init__()
        self.rig = keys.check_rig_name(rig)
        self.session = session or shared_session(connect, security)
        self.owner = owner
        self.lock_wait_s = lock_wait_s
        self.lease_s = lease_s
        self.timeout_s = timeout_s
        self.info = query(self.session, keys.info(rig), what="info")
        self.capabilities = frozenset(self.info["capabilities"])
        self.mc_count = self._served_mcs = int(self.info["mc_count"])
        if mcs is not None and mcs > self.mc_count:
            raise FarmError(f"rig {rig} has {self.mc_count} motor controller(s), not {mcs}")
        if mcs is not None:
            self.mc_count = mcs  # the rig's first `mcs` controllers (pytest --hil-mcs)
        self.reply_timeout_ms = int(self.info["reply_timeout_ms"])
        rx = self.info.get("rx_timeout_ms")
        self.rx_timeout_ms = int(rx) if rx is not None else None
        self.lock: Lock | None = None
        self.token: str | None = None
        self._now = 0
        # no consolidation: a step has one answerer, and its reply is taken as it comes
        # (Latest consolidation would hold it back until the query is finalised)
        self._step_q = self.session.declare_querier(
            keys.step(rig), timeout=timeout_s, consolidation=zenoh.ConsolidationMode.NONE)

    @property
    def description(self) -> str:
        """'zenoh://bench-1 (sim (2 x dspid (stepped)))'."""
        return f"zenoh://{self.rig} ({self.info.get('description', '?')})"

    def _open_target(self) -> None:
        token = delegated_token(self.rig)
        if token is None:
            self.lock = Lock(self.session, self.rig, owner=self.owner, lease_s=self.lease_s)
            self.lock.acquire(self.lock_wait_s)
            token = self.lock.token
        self.token = token
        try:
            self._now = int(self.control("open")["now_ns"])
        except BaseException:
            self._release()
            raise

    def _close_target(self) -> None:
        try:
            if self.token is not None:
                self.control("close", timeout_s=5.0)
        except (FarmError, zenoh.ZError):
            pass  # the lock went already (lease, break): the rig is off
        finally:
            self._release()

    def _release(self) -> None:
        if self.lock is not None:
            self.lock.release()
            self.lock = None
        self.token = None

    def _now_ns(self) -> int:
        return self._now

    def _step(self, until_ns: int, inputs: StepInputs, outputs: StepOutputs) -> None:
        payload = wire.encode_step(self.token or "", until_ns, inputs)
        for r in self._step_q.get(payload=payload):  # the first reply; not the final
            if r.ok is not None:
                if self.mc_count == self._served_mcs:
                    self._now = wire.decode_step_reply(r.ok.payload.to_bytes(), outputs)
                    return
                got = StepOutputs()  # only the first mc_count controllers are used
                self._now = wire.decode_step_reply(r.ok.payload.to_bytes(), got)
                n = self.mc_count
                outputs.tx.extend(x for x in got.tx if x.mc < n)
                outputs.pins.extend(x for x in got.pins if x.mc < n)
                outputs.pwm.extend(x for x in got.pwm if x.mc < n)
                outputs.notes.extend(x for x in got.notes if x.mc < n)
                return
            if r.err is not None:
                raw = r.err.payload.to_bytes()
                try:
                    d = wire.decode(raw, "step error")
                except wire.WireError:
                    d = None
                if isinstance(d, dict) and "died" in d:
                    raise FirmwareDied(f"{self.description}: {d['message']}", str(d["died"]),
                                       d.get("t_ns"))
                raise FarmError(f"{self.description}: {raw.decode(errors='replace')}")
        lost = f" (the lock was lost: {self.lock.lost})" if self.lock and self.lock.lost else ""
        raise RigGone(f"{self.description}: no reply to a step within {self.timeout_s:g} s: "
                      f"the serving process is gone or stuck{lost}")

    def control(self, op: str, timeout_s: float | None = None, **fields: Any) -> dict[str, Any]:
        """One control query (keys.CONTROL_OPS: open, close, power, read_var, write, schedule,
        late, fault, run…) with the lock's token; its reply."""
        rep = query(self.session, keys.ctl(self.rig, op), {"token": self.token, **fields},
                    timeout_s=timeout_s or self.timeout_s, what=op)
        return rep if isinstance(rep, dict) else {}

    def _read_var(self, mc: int, name: str) -> int:
        return int(self.control("read_var", mc=mc, name=name)["value"])

    def read_sfr(self, mc: int, name: str) -> int:
        """A register of one controller of a simulated rig (control query `read_sfr`)."""
        return int(self.control("read_sfr", mc=mc, name=name)["value"])

    def write(self, data: bytes) -> None:
        """UART bytes on the rig's wire now (a simulated rig: at the start of the next step)."""
        self.control("write", data=bytes(data))

    def write_schedule(self, schedule: Sequence[tuple[int, bytes]]) -> list[int]:
        """Timed writes on a wall-clock rig in one control query (`schedule`): the serving
        process writes each `(offset_ns, data)` at its offset from the query's arrival, next
        to the port; the rig-clock times they went out (the rig's clock is updated too)."""
        check_schedule(schedule)
        span_s = (schedule[-1][0] if schedule else 0) / 1e9  # the query lasts the schedule
        rep = self.control("schedule", timeout_s=self.timeout_s + span_s,
                           schedule=[[int(o), bytes(d)] for o, d in schedule])
        try:
            sent = [int(t) for t in rep["sent_ns"]]
            self._now = int(rep["now_ns"])
        except (KeyError, TypeError, ValueError) as e:
            raise FarmError(f"{self.description}: a schedule reply without its times ({e}): "
                            "is the serving process older than this client?") from e
        if len(sent) != len(schedule):
            raise FarmError(f"{self.description}: {len(sent)} write times for "
                            f"{len(schedule)} writes in the schedule's reply")
        return sent


def target_factory(arg: str, **opts: Any) -> Target:
    """The `zenoh` entry of hil.targets' registry: 'zenoh://RIG[?connect=EP]'."""
    name, eps = parse_url(arg)
    if eps is not None:
        opts["connect"] = eps
    return ZenohTarget(name, **opts)


@dataclass
class StreamStats:
    """What one subscriber saw of one stream."""

    received: int = 0
    lost: int = 0  # sequence numbers skipped
    reordered: int = 0  # messages older than one seen before
    first_seq: int | None = None
    next_seq: int = 0


@dataclass
class Watch:
    """A subscription to a rig's telemetry that checks every stream's sequence numbers: a
    gap is counted (and reported through `on_gap`) as lost, an older number as reordered."""

    session: zenoh.Session
    rig: str
    streams: Sequence[str] = keys.STREAMS
    on_message: Callable[[str, int, int, list[Any]], None] | None = None
    on_gap: Callable[[str, str], None] | None = None
    stats: dict[str, StreamStats] = field(default_factory=dict)

    def __post_init__(self) -> None:
        bad = [s for s in self.streams if s not in keys.STREAMS]
        if bad:
            raise ValueError(f"stream(s) {', '.join(bad)}: the streams are "
                             f"{', '.join(keys.STREAMS)}")
        self._mu = threading.Lock()
        self.stats = {s: StreamStats() for s in self.streams}
        self._subs = [self.session.declare_subscriber(keys.tele(self.rig, s), self._handler(s))
                      for s in self.streams]

    def _handler(self, stream: str) -> Callable[[zenoh.Sample], None]:
        def on_sample(sample: zenoh.Sample) -> None:
            try:
                seq, t_ns, items = wire.decode(sample.payload.to_bytes(), stream)
            except (wire.WireError, ValueError, TypeError):
                return
            with self._mu:
                st = self.stats[stream]
                st.received += 1
                gap = ""
                if st.first_seq is None:
                    st.first_seq = seq  # joined mid-stream: start from here
                    st.next_seq = seq + 1
                elif seq >= st.next_seq:
                    if seq > st.next_seq:
                        st.lost += seq - st.next_seq
                        gap = f"{stream}: {seq - st.next_seq} message(s) lost before #{seq}"
                    st.next_seq = seq + 1
                else:
                    st.reordered += 1
                    st.lost = max(0, st.lost - 1)  # it was counted lost when skipped
                    gap = f"{stream}: #{seq} arrived after #{st.next_seq - 1} (reordered)"
            if gap and self.on_gap is not None:
                self.on_gap(stream, gap)
            if self.on_message is not None:
                self.on_message(stream, seq, t_ns, items)
        return on_sample

    @property
    def received(self) -> int:
        """Messages received over every stream."""
        return sum(s.received for s in self.stats.values())

    @property
    def lost(self) -> int:
        """Messages lost over every stream."""
        return sum(s.lost for s in self.stats.values())

    def close(self) -> None:
        """Stop watching."""
        for s in self._subs:
            s.undeclare()
        self._subs.clear()
