"""A bring-up slot in a process of its own (Station(workers="processes"), --workers processes).

The slot's process is forked from the station's, so it starts with the procedure built and
everything imported; its OpenHTF test, plugs, engine and record callbacks run there. Over one
pipe to the station's process it sends every change of its StationStatus view and asks for
the shared instruments; the station serves the FIFO lock (the one every slot shares) and
applies the views to its own StationStatus. The slot's result comes back last. A slot whose
process dies ends with ERROR; its view says so.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import threading
import time
import traceback
from dataclasses import replace
from multiprocessing.connection import Connection
from typing import TYPE_CHECKING, Any

from hil.bringup.plugs import FifoLock, InstrumentBusy, SlotContext
from hil.bringup.status import SlotView, StationStatus

if TYPE_CHECKING:
    from multiprocessing.process import BaseProcess

    from hil.bringup.station import SlotResult, Station

# What aborts a slot's process (the station's SIGTERM, a Ctrl-C to the whole group).
ABORT_SIGNALS = (signal.SIGTERM, signal.SIGINT)

VIEW_FIELDS = ("state", "serial", "phase", "started", "finished", "measurements", "message")


class RemoteLock:
    """The station's FifoLock as a slot's process sees it: requests over the pipe."""

    def __init__(self, conn: Connection, send_lock: threading.Lock) -> None:
        self._conn = conn
        self._send = send_lock
        self._recv = threading.Lock()
        self._seq = 0
        self.name = "instruments"

    def _put(self, *msg: Any) -> None:
        with self._send:
            self._conn.send(msg)

    def acquire(self, who: str, timeout_s: float) -> tuple[object, float]:
        with self._recv:
            self._seq += 1
            seq = self._seq
            self._put("acquire", seq, who, timeout_s)
            while True:
                kind, got, value = self._conn.recv()
                if got != seq:
                    continue  # the answer to a request given up on (a phase abandoned)
                if kind == "busy":
                    raise InstrumentBusy(value)
                return (who, seq), float(value)

    def release(self, token: object) -> bool:
        self._put("release", token)
        return True

    def release_owner(self, who: str) -> None:
        self._put("release_owner", who)


def warm() -> None:
    """Import and load, once in the station's process, what each slot's process needs for
    its step plot and analysis (matplotlib and its fonts: about 1 s of CPU each otherwise)."""
    import io

    from matplotlib.figure import Figure

    import hil.scenario  # noqa: F401 - the step analysis

    fig = Figure(figsize=(2, 1))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1], [0, 1], label="x")
    ax.legend()
    ax.set_title("warm")
    fig.savefig(io.BytesIO(), format="png", dpi=30)


def child_main(station: Station, ctx: SlotContext, conn: Connection,
               station_pid: int | None = None) -> None:
    """The slot's process: run its test, report over `conn`, end. It dies with the station
    (SIGKILL when the station's process is gone, however it went: no slot lives on to write
    records nobody asked for), and SIGTERM or SIGINT abort its test (an ABORTED record)."""
    from hil.bringup.station import aborting_on
    from hil.engine.process import die_with_parent

    die_with_parent(signal.SIGKILL, station_pid)
    station.processes = []  # the station's, not this process's children
    # SIGTERM (the station's abort) and SIGINT (a Ctrl-C to the whole group) abort its test;
    # OpenHTF's own SIGINT handler came with the fork and is replaced. Never left: os._exit.
    aborting = aborting_on(station, ABORT_SIGNALS)
    aborting.__enter__()
    signal.pthread_sigmask(signal.SIG_UNBLOCK, ABORT_SIGNALS)  # blocked across the fork
    send_lock = threading.Lock()
    status = StationStatus(len(station.slots), station=station.station)
    for view in ctx.status.snapshot():  # start from the station's view of the slots
        status.update(view.slot, **{f: getattr(view, f) for f in VIEW_FIELDS})

    def forward(view: SlotView) -> None:
        if view.slot == ctx.config.slot:
            with send_lock:
                conn.send(("view", view))

    status.subscribe(forward)
    local = replace(ctx, status=status, lock=RemoteLock(conn, send_lock))  # type: ignore[arg-type]
    code = 0
    try:
        result = station.run_slot(local)
        result.wall_s = round(result.wall_s, 6)
        with send_lock:
            try:
                conn.send(("result", result))
            except (TypeError, pickle.PicklingError):
                # an aborted test's record holds the phase's traceback, which does not
                # pickle; the record itself is stored already (its callbacks ran here)
                conn.send(("result", replace(result, record=None)))
    except BaseException as e:  # noqa: BLE001 - the station reports the slot as died
        code = 1
        with contextlib.suppress(Exception):
            print(f"hil bringup: slot {ctx.config.slot}'s process: {type(e).__name__}: {e}",
                  file=sys.stderr, flush=True)
            traceback.print_exc(file=sys.stderr)
    finally:
        os._exit(code)  # no atexit, no inherited handlers: the station's process owns those


def serve_child(ctx: SlotContext, proc: BaseProcess, conn: Connection, lock: FifoLock,
                deadline_s: float) -> SlotResult:
    """The station's side of one slot's process, until its result, its death, or
    `deadline_s` (then the process is killed: a slot whose process hangs outside a phase)."""
    from hil.bringup.station import SlotResult

    tokens: dict[Any, object] = {}
    send_lock = threading.Lock()

    def grant(seq: int, who: str, timeout_s: float) -> None:
        reply: tuple[str, int, str | float]
        try:
            token, waited = lock.acquire(who, timeout_s)
        except InstrumentBusy as e:
            reply = ("busy", seq, str(e))
        else:
            tokens[(who, seq)] = token
            reply = ("granted", seq, waited)
        try:
            with send_lock:
                conn.send(reply)
        except OSError:  # the slot's process is gone: free what it was given
            lock.release_owner(who)

    result: SlotResult | None = None
    why = "died"
    end = time.monotonic() + deadline_s
    while result is None:
        try:
            if not conn.poll(0.5):
                if not proc.is_alive():
                    if conn.poll(0):
                        continue  # it sent its last messages as it ended: read them
                    break
                if time.monotonic() > end:
                    why = f"did not finish within {deadline_s:g} s and was killed"
                    proc.kill()
                    break
                continue
            msg = conn.recv()
        except (EOFError, OSError):
            break
        kind = msg[0]
        if kind == "view":
            view: SlotView = msg[1]
            ctx.status.update(view.slot, **{f: getattr(view, f) for f in VIEW_FIELDS})
        elif kind == "acquire":
            threading.Thread(target=grant, args=msg[1:], daemon=True).start()
        elif kind == "release":
            token = tokens.pop(msg[1], None)
            if token is not None:
                lock.release(token)
        elif kind == "release_owner":
            lock.release_owner(msg[1])
        elif kind == "result":
            result = msg[1]
    proc.join(timeout=5)
    lock.release_owner(ctx.who)
    if result is None:
        code = proc.exitcode
        result = SlotResult(ctx.config.slot, ctx.serial, "ERROR", None,
                            f"the slot's process {why} (exit status {code}) before its "
                            "result; its record may be missing")
        ctx.status.update(ctx.config.slot, state="error", finished=time.time(),
                          message=result.message)
        if ctx.console is not None:  # the slot's own line never came: say it here
            print(f"slot {ctx.config.slot} {ctx.serial}: {result.outcome}: {result.message}",
                  file=ctx.console, flush=True)
    return result
