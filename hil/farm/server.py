"""Serving rigs: one process publishes its targets under dsnavcon/farm/<rig>/ (keys.py).

The serving process is the arbiter of each of its rigs' locks: every lock request, step and
control query of a rig goes through one mutex here, so "no two holders" is decided in one
place and needs no central server. A lock has an owner (a free-form name: user@host, a CI
job), a secret token its holder sends with every step and control query, and a lease: the
holder renews it (every lease/3) and also holds a liveliness token; the lock is released
when the lease runs out or when that token goes (the holder's process died: zenoh drops a
dead peer's tokens when its link lease, 1 s, expires), whichever comes first. A released
rig is powered off, so the next holder starts from a fresh board. Observers need no lock:
telemetry is published to any number of subscribers, each message numbered per stream.
"""

from __future__ import annotations

import os
import secrets
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import zenoh

from hil.farm import keys, wire
from hil.farm.stepped import SimDied
from hil.targets.base import (
    IRQ_HOLD,
    MAIN_STALL,
    UART_FAULTS,
    VIRTUAL_TIME,
    CapabilityMissing,
    IrqHold,
    StepInputs,
    StepOutputs,
    Target,
    TargetError,
    TargetNote,
    UartFault,
    WireBytes,
)
from hil.targets.serial_board import check_schedule
from protocol.directions import REPLY, REQUEST

DEFAULT_LEASE_S = 3.0
MAX_LEASE_S = 600.0
NS_PER_MS = 1_000_000


@dataclass
class LockState:
    """Who holds a rig and until when."""

    lock_id: str
    owner: str
    token: str
    since: float  # wall clock (Unix time), for people
    lease_s: float
    expires: float  # time.monotonic(), for the arbiter

    def public(self) -> dict[str, Any]:
        """What `info` tells everyone (never the token)."""
        return {"lock_id": self.lock_id, "owner": self.owner, "since": self.since,
                "lease_s": self.lease_s}


class FarmRefused(Exception):
    """A query the rig refuses; the text goes back to the client as the reply's error."""


class ServedRig:
    """One target published on the farm."""

    def __init__(self, session: zenoh.Session, name: str, make: Callable[[], Target], *,
                 log: Callable[[str], None] | None = None) -> None:
        self.session = session
        self.name = keys.check_rig_name(name)
        self.make = make
        self.target = make()
        self.log = log or (lambda msg: print(f"hil farm serve: {name}: {msg}", file=sys.stderr,
                                             flush=True))
        self.mutex = threading.RLock()
        self.lock: LockState | None = None
        self.served_since = time.time()
        self.steps = 0
        self.handovers = 0
        self._pending = StepInputs()  # write/fault controls: go into the next step
        self._seq = dict.fromkeys(keys.STREAMS, 0)
        self._closed = False
        self._pubs = {s: session.declare_publisher(
            keys.tele(name, s), congestion_control=zenoh.CongestionControl.BLOCK,
            reliability=zenoh.Reliability.RELIABLE) for s in keys.STREAMS}
        self._decls: list[Any] = [
            session.declare_queryable(keys.info(name), self._on_info, complete=True),
            session.declare_queryable(keys.lock(name), self._on_lock, complete=True),
            session.declare_queryable(keys.step(name), self._on_step, complete=True),
            session.declare_queryable(f"{keys.rig(name)}/ctl/*", self._on_ctl, complete=True),
            session.liveliness().declare_subscriber(f"{keys.rig(name)}/holder/*",
                                                    self._on_holder),
        ]
        # presence last: a client that sees the rig finds its queryables there
        self._alive = session.liveliness().declare_token(keys.alive(name))

    # ------------------------------------------------------------------ the description

    def info(self) -> dict[str, Any]:
        """The rig as `hil farm ls` and the zenoh target see it."""
        t = self.target
        with self.mutex:
            lock = self.lock
            return {
                "name": self.name, "kind": t.kind, "description": t.description,
                "capabilities": sorted(t.capabilities), "mc_count": t.mc_count,
                "reply_timeout_ms": t.reply_timeout_ms, "rx_timeout_ms": t.rx_timeout_ms,
                "open": t.is_open, "state": "locked" if lock else "free",
                "holder": lock.public() if lock else None, "served_since": self.served_since,
                "steps": self.steps, "handovers": self.handovers, "pid": os.getpid(),
                "seq": dict(self._seq), "timing": getattr(t, "timing", None),
            }

    def _on_info(self, query: zenoh.Query) -> None:
        query.reply(query.key_expr, wire.encode(self.info()))

    # ------------------------------------------------------------------ the lock

    def _on_lock(self, query: zenoh.Query) -> None:
        self._answer(query, self._lock_request)

    def _lock_request(self, req: dict[str, Any]) -> dict[str, Any]:
        op = req.get("op")
        with self.mutex:
            self._expire()
            cur = self.lock
            if op == "acquire":
                owner = str(req.get("owner") or "").strip()
                lock_id = str(req.get("lock_id") or "")
                if not owner or not lock_id or "/" in lock_id or "*" in lock_id:
                    raise FarmRefused("lock acquire needs an owner and a lock_id (no '/' or '*')")
                lease = float(req.get("lease_s") or DEFAULT_LEASE_S)
                if not 0.2 <= lease <= MAX_LEASE_S:
                    raise FarmRefused(f"lease {lease} s: give 0.2 to {MAX_LEASE_S:.0f} s")
                if cur is not None:
                    raise FarmRefused(
                        f"rig {self.name} is locked by {cur.owner} since "
                        f"{_clock(cur.since)} (lease {cur.lease_s:g} s)")
                self.lock = LockState(lock_id, owner, secrets.token_hex(16), time.time(),
                                      lease, time.monotonic() + lease)
                self.handovers += 1
                self.log(f"locked by {owner} ({lock_id})")
                self._note(f"locked by {owner}")
                return {"token": self.lock.token, "lock_id": lock_id, "lease_s": lease,
                        "since": self.lock.since}
            if op == "renew":
                self._check_token(req.get("token"))
                assert self.lock is not None
                self.lock.expires = time.monotonic() + self.lock.lease_s
                return {"lease_s": self.lock.lease_s}
            if op == "release":
                self._check_token(req.get("token"))
                self._release("released by its holder")
                return {}
            if op == "break":
                if cur is None:
                    return {"broken": None}
                self._release(f"broken by {req.get('by') or 'someone'}")
                return {"broken": cur.owner}
            raise FarmRefused(f"lock op {op!r}: use acquire, renew, release or break")

    def _check_token(self, token: object) -> None:
        cur = self.lock
        if cur is None:
            raise FarmRefused(f"rig {self.name} is not locked: lock it first "
                              f"(`hil farm lock {self.name}`)")
        if not isinstance(token, str) or not secrets.compare_digest(token, cur.token):
            raise FarmRefused(f"rig {self.name} is locked by {cur.owner} since "
                              f"{_clock(cur.since)}: only its holder may drive it")

    def _on_holder(self, sample: zenoh.Sample) -> None:
        if sample.kind != zenoh.SampleKind.DELETE:
            return
        lock_id = str(sample.key_expr).rsplit("/", 1)[-1]
        with self.mutex:
            if self.lock is not None and self.lock.lock_id == lock_id:
                self._release("its holder is gone (liveliness lost)")

    def _expire(self) -> None:
        if self.lock is not None and time.monotonic() > self.lock.expires:
            self._release("its lease ran out")

    def check_leases(self) -> None:
        """Release a lock whose lease ran out (the server calls this every 50 ms)."""
        with self.mutex:
            self._expire()

    def _release(self, why: str) -> None:
        cur = self.lock
        self.lock = None
        self._pending.clear()
        if cur is not None:
            self.log(f"lock of {cur.owner} released: {why}")
            self._note(f"lock of {cur.owner} released: {why}")
        try:
            self.target.close()  # the next holder starts from a fresh board
        except Exception as e:  # noqa: BLE001 - a dead target must not keep the lock
            self.log(f"closing the target failed: {e}")

    # ------------------------------------------------------------------ stepping

    def _on_step(self, query: zenoh.Query) -> None:
        # The query is finalised (`with query`) as soon as it is answered, and the telemetry
        # published after that: the client's reply does not wait for the publications.
        with query:
            payload = query.payload
            try:
                token, until_ns, inputs = wire.decode_step(payload.to_bytes() if payload
                                                           else b"")
                with self.mutex:
                    self._expire()
                    self._check_token(token)
                    try:
                        reply, out = self._step(until_ns, inputs)
                    finally:
                        self._touch()
            except SimDied as e:  # the firmware died: the client's campaign records it
                query.reply_err(wire.encode({"message": str(e), "died": e.died,
                                             "t_ns": e.t_ns}))
                return
            except (FarmRefused, wire.WireError, TargetError, CapabilityMissing,
                    ValueError) as e:
                query.reply_err(str(e).encode())
                return
            except Exception as e:  # noqa: BLE001 - the client gets the error, the server goes on
                self.log(f"{type(e).__name__}: {e}")
                query.reply_err(f"rig {self.name}: {type(e).__name__}: {e}".encode())
                return
            query.reply(query.key_expr, reply)
        self._publish(inputs, out)

    def _step(self, until_ns: int, inputs: StepInputs) -> tuple[bytes, StepOutputs]:
        t = self.target
        if not t.is_open:
            raise FarmRefused(f"rig {self.name} is off: open it (ctl/open) before stepping")
        p = self._pending
        if p.wire or p.uart_faults or p.hold_irq:
            inputs.wire[:0] = p.wire
            inputs.uart_faults[:0] = p.uart_faults
            inputs.hold_irq[:0] = p.hold_irq
            p.clear()
        out = StepOutputs()
        t.step(until_ns, inputs, out)
        self.steps += 1
        return wire.encode_step_reply(t.now_ns, out), out

    def _publish(self, inputs: StepInputs, out: StepOutputs) -> None:
        uart = [(w.t_ns, REQUEST, -1, w.data) for w in inputs.wire]
        uart += [(c.t_ns, REPLY, c.mc, c.data) for c in out.tx]
        now = self.target.now_ns
        for stream, items in (("uart", uart), ("pins", [*inputs.pins, *out.pins]),
                              ("pwm", out.pwm), ("notes", out.notes)):
            if items:
                self._put(stream, now, items)

    def _put(self, stream: str, t_ns: int, items: list[Any]) -> None:
        with self.mutex:
            seq = self._seq[stream]
            self._seq[stream] = seq + 1
            if not self._closed:
                self._pubs[stream].put(wire.encode((seq, t_ns, items)))

    def _note(self, text: str) -> None:
        self._put("notes", self.target.now_ns if self.target.is_open else 0,
                  [TargetNote(self.target.now_ns if self.target.is_open else 0, -1, text)])

    # ------------------------------------------------------------------ control

    def _on_ctl(self, query: zenoh.Query) -> None:
        op = str(query.key_expr).rsplit("/", 1)[-1]
        self._answer(query, lambda req: self._control(op, req))

    def _control(self, op: str, req: dict[str, Any]) -> dict[str, Any]:
        with self.mutex:
            self._expire()
            self._check_token(req.get("token"))
            try:
                return self._control_held(op, req)
            finally:
                self._touch()

    def _touch(self) -> None:
        """The holder is active: its lease runs from now (a step or an open that outlasts
        the lease, during which its renewals wait for the rig, does not lose the lock)."""
        if self.lock is not None:
            self.lock.expires = max(self.lock.expires, time.monotonic() + self.lock.lease_s)

    def _control_held(self, op: str, req: dict[str, Any]) -> dict[str, Any]:
        """One control query (the rig's mutex held, the token checked)."""
        t = self.target
        if op == "open":
            t.open()
            return {"now_ns": t.now_ns}
        if op == "close":
            t.close()
            return {}
        if op == "power":
            state = req.get("state")
            if state not in ("on", "off", "cycle"):
                raise FarmRefused(f"power {state!r}: use on, off or cycle")
            if state in ("off", "cycle"):
                t.close()
            if state in ("on", "cycle"):
                self.target = t = self.make() if state == "cycle" else t
                t.open()
            self._note(f"power {state}")
            return {"now_ns": t.now_ns if t.is_open else 0}
        if op == "read_var":
            return {"value": t.read_var(int(req["mc"]), str(req["name"]))}
        if op == "read_sfr":
            read_sfr = getattr(t, "read_sfr", None)
            if not callable(read_sfr) or not t.is_open:
                raise FarmRefused(f"rig {self.name}: read_sfr needs an open simulated rig "
                                  f"({t.description} has no registers to read)")
            return {"value": int(read_sfr(int(req["mc"]), str(req["name"])))}
        if op == "write":
            data = req.get("data")
            if not isinstance(data, bytes):
                raise FarmRefused("write needs data (bytes)")
            if not t.is_open:
                raise FarmRefused(f"rig {self.name} is off: open it before writing")
            write = getattr(t, "write", None)
            if callable(write):  # a port: the bytes go out now
                write(data)
                self._put("uart", t.now_ns, [(t.now_ns, REQUEST, -1, data)])
            else:  # a simulator: at the start of the next step
                self._pending.wire.append(WireBytes(t.now_ns, data))
            return {"now_ns": t.now_ns}
        if op == "schedule":
            return self._schedule(req)
        if op == "late":  # how far behind the wall clock the board took its input, since last
            late = getattr(t, "late_input_ns", None)
            return {"late_ns": int(late()) if callable(late) and t.is_open else 0}
        if op == "fault":
            return self._fault(req)
        if op == "run":
            t.require(VIRTUAL_TIME)
            ms = int(req.get("ms", 0))
            if not 0 < ms <= 3_600_000:
                raise FarmRefused(f"run {ms} ms: give 1 to 3600000 ms of virtual time")
            reply, out = self._step(t.now_ns + ms * NS_PER_MS, StepInputs())
            self._publish(StepInputs(), out)
            return {"now_ns": t.now_ns, "replies": [c.data for c in out.tx],
                    "notes": [n.text for n in out.notes]}
        raise FarmRefused(f"control {op!r}: use {', '.join(keys.CONTROL_OPS)}")

    def _schedule(self, req: dict[str, Any]) -> dict[str, Any]:
        """Timed writes on a wall-clock rig: `schedule` is `[[offset_ns, data], ...]`, written
        here, next to the port, at those offsets from the query's arrival (the target's
        `write_schedule`), so the network's and the client's delays move no pause."""
        t = self.target
        items = req.get("schedule")
        if not isinstance(items, list) or not items:
            raise FarmRefused("schedule needs a non-empty list of [offset_ns, data] pairs")
        plan = [tuple(i) if isinstance(i, list) else i for i in items]
        check_schedule(plan)  # ValueError: back to the client as the reply's error
        if not t.is_open:
            raise FarmRefused(f"rig {self.name} is off: open it before writing")
        write_schedule = getattr(t, "write_schedule", None)
        if not callable(write_schedule):
            raise FarmRefused(
                f"rig {self.name}: a write schedule is for wall-clock rigs ({t.description} "
                "runs in virtual time: a step places its inputs to the nanosecond)")
        sent = write_schedule(plan)
        self._put("uart", t.now_ns, [(at, REQUEST, -1, bytes(data))
                                     for at, (_o, data) in zip(sent, plan, strict=True)])
        return {"sent_ns": sent, "now_ns": t.now_ns}

    def _fault(self, req: dict[str, Any]) -> dict[str, Any]:
        t = self.target
        kind = req.get("kind")
        at = int(req.get("t_ns", t.now_ns))
        if kind == "uart":
            t.require(UART_FAULTS)
            data, flags = bytes(req["data"]), tuple(str(f) for f in req["flags"])
            if len(flags) != len(data):
                raise FarmRefused("uart fault: one flag per byte")
            self._pending.uart_faults.append(UartFault(int(req.get("mc", 0)), at, data, flags))
        elif kind == "main_stall":
            t.require(MAIN_STALL)
            hold_main = getattr(t, "hold_main", None)
            if not callable(hold_main) or not t.is_open:
                raise FarmRefused(f"rig {self.name}: main stall needs an open simulated rig")
            hold_main(int(req.get("mc", 0)), int(req.get("t0_ns", at)), int(req["t1_ns"]))
        elif kind == "irq_hold":
            t.require(IRQ_HOLD)
            t0 = int(req.get("t0_ns", at))
            self._pending.hold_irq.append(IrqHold(int(req.get("mc", 0)), str(req["irq"]), t0,
                                                  int(req["t1_ns"])))
        else:
            raise FarmRefused(f"fault {kind!r}: use uart, irq_hold or main_stall")
        return {"queued": kind}

    # ------------------------------------------------------------------ plumbing

    def _answer(self, query: zenoh.Query, fn: Callable[[dict[str, Any]], dict[str, Any]]) -> None:
        payload = query.payload
        try:
            req = wire.decode(payload.to_bytes(), "control request") if payload else {}
            if not isinstance(req, dict):
                raise FarmRefused("a request is a map")
            rep = fn(req)
        except (FarmRefused, wire.WireError, TargetError, CapabilityMissing, ValueError) as e:
            query.reply_err(str(e).encode())
            return
        except KeyError as e:
            query.reply_err(f"missing field {e}".encode())
            return
        except Exception as e:  # noqa: BLE001 - the client gets the error, the server goes on
            self.log(f"{type(e).__name__}: {e}")
            query.reply_err(f"rig {self.name}: {type(e).__name__}: {e}".encode())
            return
        query.reply(query.key_expr, wire.encode(rep))

    def close(self) -> None:
        """Withdraw the rig and power it off."""
        with self.mutex:
            self._closed = True
            self._alive.undeclare()
            for d in self._decls:
                d.undeclare()
            for p in self._pubs.values():
                p.undeclare()
            try:
                self.target.close()
            except Exception as e:  # noqa: BLE001
                self.log(f"closing the target failed: {e}")


class FarmServer:
    """Several rigs served by one process over one zenoh session."""

    def __init__(self, session: zenoh.Session) -> None:
        self.session = session
        self.rigs: dict[str, ServedRig] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._leases, name="farm-leases", daemon=True)
        self._thread.start()

    def add(self, name: str, make: Callable[[], Target], **kw: Any) -> ServedRig:
        """Publish a target under `name`."""
        if name in self.rigs:
            raise ValueError(f"rig {name!r} is served already")
        rig = self.rigs[name] = ServedRig(self.session, name, make, **kw)
        return rig

    def _leases(self) -> None:
        while not self._stop.wait(0.05):
            for rig in list(self.rigs.values()):
                rig.check_leases()

    def close(self) -> None:
        """Withdraw every rig (the session stays the caller's)."""
        self._stop.set()
        self._thread.join(timeout=2)
        for rig in self.rigs.values():
            rig.close()


def _clock(t: float) -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(t))
