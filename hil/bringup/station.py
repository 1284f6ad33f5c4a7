"""A bring-up station: N slots, each board in its own OpenHTF test, all at once.

Each slot runs the procedure (hil/bringup/procedure.py) in a thread of its own with its own
plugs (its target, its operator line, its view of the instruments); the shared supply meter
and load are handed out first come, first served (plugs.FifoLock). A slot that fails, errors
(its target died) or hangs (a phase over its timeout: OpenHTF abandons it and the plugs'
tearDown closes the target, which kills a hung simulator) ends on its own; the others go on.
Every slot's progress goes to a StationStatus (hil/bringup/status.py), every test record to
hil.bringup.records' output callbacks (OpenHTF's JSON record and an HTML report per board in
`out_dir/<batch>/`, the run in the station database); when the slots are done the station
writes the batch summary (records.write_batch_summary).
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TextIO

import openhtf as htf
from openhtf.core.test_record import PhaseOutcome, TestRecord

from hil.bringup import procedure, records
from hil.bringup.defaults import DEFAULT_OUT, SERIAL_PATTERN
from hil.bringup.plugs import (
    FifoLock,
    InstrumentsPlug,
    OperatorPlug,
    SlotConfig,
    SlotContext,
    TargetPlug,
)
from hil.bringup.status import StationStatus
from hil.report import Limit

TEST_NAME = "dspid_bringup"

RecordCallback = Callable[[TestRecord], None]


class SerialError(ValueError):
    """Serial numbers the station cannot take (unknown, malformed, duplicated, missing)."""


def check_serials(serials: Sequence[str], slots: int, *, pattern: str = SERIAL_PATTERN,
                  known: set[str] | None = None) -> list[str]:
    """The serial numbers, stripped, one per slot; SerialError names the bad one and why."""
    got = [s.strip() for s in serials]
    if len(got) != slots:
        raise SerialError(f"{slots} slot(s) need {slots} serial number(s), got {len(got)}: "
                          "give one --serial per slot, or one line per slot on stdin")
    seen: dict[str, int] = {}
    for slot, sn in enumerate(got):
        if not re.fullmatch(pattern, sn):
            raise SerialError(f"slot {slot}: serial number {sn!r} is not of the form "
                              f"{pattern} (scan the board's label again)")
        if known is not None and sn not in known:
            raise SerialError(f"slot {slot}: serial number {sn!r} is not in the batch's list "
                              "of boards; check the label, or add it to the list")
        if sn in seen:
            raise SerialError(f"slot {slot}: serial number {sn!r} is scanned twice (slot "
                              f"{seen[sn]} has it too): each board has its own; scan again")
        seen[sn] = slot
    return got


def default_batch() -> str:
    """The batch of a run that names none: the day it ran, UTC (`2026-12-22`)."""
    return time.strftime("%Y-%m-%d", time.gmtime())


# How long Station.abort() waits for a test it found registered to start (and be aborted).
ABORT_WAIT_S = 10.0


class StationAborted(Exception):
    """The station was stopped before this slot's test began."""


@dataclass
class SlotResult:
    """How one slot ended."""

    slot: int
    serial: str
    outcome: str  # PASS, FAIL, ERROR, TIMEOUT, ABORTED (OpenHTF's test outcomes)
    failed_phase: str | None = None
    message: str = ""
    record: TestRecord | None = None
    wall_s: float = 0.0

    @property
    def passed(self) -> bool:
        return self.outcome == "PASS"


#: exceptions that are the station's trouble, not the board's: no "what to check" on them
STATION_ERRORS = {"NotImplementedError", "TargetError", "SimKilled", "SimCrashed",
                  "InstrumentBusy", "CapabilityMissing", "SimTimeout"}

STATE_OF = {"PASS": "pass", "FAIL": "fail", "ERROR": "error", "TIMEOUT": "error",
            "ABORTED": "aborted"}


def summarise(rec: TestRecord, slot: int, serial: str,
              timeout_s: float) -> SlotResult:
    """The slot's result from its test record: the first phase that did not pass, and the
    operator's message (its diagnosis, or why it stopped)."""
    outcome = rec.outcome.name if rec.outcome is not None else "ERROR"
    failed = None
    message = ""
    for ph in rec.phases:
        if ph.outcome is not None and ph.outcome != PhaseOutcome.PASS:
            failed = ph.name
            check = procedure.CHECK_BY_TITLE.get(ph.name)
            if ph.result is not None and ph.result.is_timeout:
                message = (f"{ph.name}: no result within {timeout_s:g} s: the board or its "
                           "target hung (the slot was stopped, its target closed)")
            elif ph.outcome == PhaseOutcome.ERROR:
                detail = "; ".join(d.description.strip().splitlines()[0]
                                   for d in rec.outcome_details if d.description.strip())
                message = f"{ph.name}: stopped by an error: {detail or 'unknown'}"
                codes = {str(d.code) for d in rec.outcome_details}
                if check is not None and not codes & STATION_ERRORS:
                    message += f" (what to check: {check.failure})"
            elif ph.failure_diagnosis_results:
                message = " ".join(d.description for d in rec.diagnoses
                                   if d.result in ph.failure_diagnosis_results)
            elif check is not None:
                message = f"{ph.name} failed. {check.failure}"
            break
    if outcome == "PASS":
        message = "all checks passed"
    elif outcome == "ABORTED":
        # stopped by the operator (Ctrl-C, SIGTERM): what the phases said after that is the
        # abort's doing, not the board's
        where = f"during {failed!r}" if failed else "before its first phase"
        message = f"aborted {where}: no verdict on this board (test it again)"
    elif not message:
        detail = "; ".join(d.description for d in rec.outcome_details)
        message = detail or outcome.lower()
    return SlotResult(slot, serial, outcome, failed, message, rec)


@dataclass
class Station:
    """The slots of one station and what they share."""

    slots: Sequence[SlotConfig]
    serials: Sequence[str]
    station: str = "station"
    batch: str = field(default_factory=default_batch)
    out_dir: Path = DEFAULT_OUT
    db_url: str | None = None
    limits: dict[str, Limit] | None = None
    phase_timeout_s: float = procedure.PHASE_TIMEOUT_S
    lock_timeout_s: float = 120.0
    console: TextIO | None = None
    status: StationStatus | None = None
    callbacks: list[RecordCallback] | None = None
    lock: FifoLock = field(default_factory=FifoLock)
    workers: str = "threads"  # or "processes": each slot in a forked process of its own

    def __post_init__(self) -> None:
        if len(self.serials) != len(self.slots):
            raise SerialError(f"{len(self.slots)} slot(s), {len(self.serials)} serial "
                              "number(s): one each")
        if self.status is None:
            self.status = StationStatus(len(self.slots), station=self.station)
        if self.limits is None:
            self.limits = procedure.load_limits()
        self.phases = procedure.build_phases(self.limits, timeout_s=self.phase_timeout_s)
        if self.callbacks is None:
            # ValueError for a batch name that cannot name a folder; the database is opened
            # by the first record stored (in the slot's process with workers="processes")
            self.callbacks = records.output_callbacks(self.out_dir, batch=self.batch,
                                                      station=self.station,
                                                      db_url=self.db_url)
        #: the batch summary's JSON and HTML once run() wrote them (None: it could not)
        self.summary: tuple[Path, Path] | None = None
        self.summary_error: str | None = None
        self.contexts: list[SlotContext] = []
        self.processes: list = []  # the slots' processes (workers="processes")
        #: the signal that aborted the run (abort()), 0 while none did
        self.aborted = 0
        self._running: dict[int, htf.Test] = {}  # slot -> its test while it runs here
        # re-entrant: abort() also runs as a signal handler, in the thread that may hold it
        self._running_lock = threading.RLock()
        if self.workers not in ("threads", "processes"):
            raise ValueError(f"workers = {self.workers!r}: threads or processes")

    def _test(self, ctx: SlotContext) -> htf.Test:
        cfg = ctx.config
        plugs = {"target": TargetPlug.for_slot(ctx), "operator": OperatorPlug.for_slot(ctx),
                 "instruments": InstrumentsPlug.for_slot(ctx)}
        phases = [ph.with_plugs(**plugs) for ph in self.phases]
        test = htf.Test(*phases, test_name=TEST_NAME, slot=cfg.slot, batch=self.batch,
                        station=self.station, target=cfg.describe())
        test.configure(stop_on_first_failure=True)
        facts = ctx.facts

        def metadata(rec: TestRecord) -> None:
            # The target's own description once it was opened, and what the board told.
            if ctx.target is not None:
                rec.metadata["target"] = ctx.target.description
            rec.metadata.setdefault("firmware_version", facts.get("firmware_version"))

        test.add_output_callbacks(metadata, *(self.callbacks or ()))
        return test

    def run_slot(self, ctx: SlotContext) -> SlotResult:
        """One slot's test, start to record."""
        status = ctx.status
        slot = ctx.config.slot
        t0 = time.time()
        status.update(slot, state="running", serial=ctx.serial, started=t0,
                           finished=None, phase=None, measurements=(),
                           message=f"testing on {ctx.config.describe()}")
        records: list[TestRecord] = []
        try:
            test = self._test(ctx)
            test.add_output_callbacks(records.append)
            with self._running_lock:
                self._running[slot] = test
                aborted = self.aborted
            if aborted:
                raise StationAborted(f"the station was stopped (signal {aborted}) first")
            test.execute(test_start=lambda: ctx.serial)
        except StationAborted as e:
            result = SlotResult(slot, ctx.serial, "ABORTED", None, str(e))
        except Exception as e:  # noqa: BLE001 - one slot's crash never stops the others
            result = SlotResult(slot, ctx.serial, "ERROR", None,
                                f"the slot could not run: {type(e).__name__}: {e}")
        else:
            if records:
                result = summarise(records[-1], slot, ctx.serial, self.phase_timeout_s)
            else:
                result = SlotResult(slot, ctx.serial, "ERROR", None, "no test record")
        finally:
            with self._running_lock:
                self._running.pop(slot, None)
        result.wall_s = time.time() - t0
        status.update(slot, state=STATE_OF.get(result.outcome, "error"),
                           finished=time.time(), message=result.message,
                           phase=result.failed_phase)
        if self.console is not None:
            where = f" at {result.failed_phase!r}" if result.failed_phase else ""
            print(f"slot {slot} {ctx.serial}: {result.outcome}{where}: {result.message}",
                  file=self.console, flush=True)
        return result

    def abort(self, signum: int) -> None:
        """Stop the run (the operator's Ctrl-C or a SIGTERM): every test running here ends
        ABORTED, with its record written by the output callbacks as for any other outcome;
        the slots' processes (workers="processes") are told with SIGTERM and do the same; a
        slot not started yet does not start. Not from a signal handler: aborting_on() calls
        it from a thread of its own."""
        with self._running_lock:
            first = not self.aborted
            self.aborted = self.aborted or signum
        if not first:
            return
        for proc in self.processes:
            if proc.pid is not None and proc.is_alive():
                with contextlib.suppress(ProcessLookupError):
                    os.kill(proc.pid, signal.SIGTERM)
        # A test registered here may not have started its executor yet (execute() is on its
        # way): OpenHTF's abort does nothing then, so each is aborted once it has one, or
        # until it is gone (a test registered after the flag does not start).
        aborted: set[int] = set()
        deadline = time.monotonic() + ABORT_WAIT_S
        while time.monotonic() < deadline:
            with self._running_lock:
                pending = {k: t for k, t in self._running.items() if k not in aborted}
            if not pending:
                break
            for slot, test in pending.items():
                if getattr(test, "_executor", None) is not None:  # OpenHTF's, once started
                    test.abort_from_sig_int()
                    aborted.add(slot)
            time.sleep(0.005)

    def run(self) -> list[SlotResult]:
        """Every slot at once; the results in slot order. With more slots than cores, the
        simulators' pipes are waited for in the kernel, not polled (SlotConfig.spin; the
        engines' own ENGINE_SPIN_US=0 while the run lasts)."""
        assert self.status is not None
        crowded = len(self.slots) > (os.cpu_count() or 1)
        slots = [replace(c, spin=c.spin and not crowded) for c in self.slots]
        self.contexts = [
            SlotContext(cfg, self.status, self.lock, sn, lock_timeout_s=self.lock_timeout_s,
                        console=self.console)
            for cfg, sn in zip(slots, self.serials, strict=True)
        ]
        saved = os.environ.get("ENGINE_SPIN_US")
        if crowded:
            os.environ["ENGINE_SPIN_US"] = "0"
        try:
            return self._run_all()
        finally:
            if crowded:
                if saved is None:
                    os.environ.pop("ENGINE_SPIN_US", None)
                else:
                    os.environ["ENGINE_SPIN_US"] = saved
            self.write_summary()

    def write_summary(self) -> tuple[Path, Path] | None:
        """The batch summary from every record in `out_dir/<batch>/` (this run's and the
        batch's earlier ones), whatever the slots' outcomes; a record there that cannot be
        read leaves the summary out, says which on stderr, and keeps the run's results."""
        self.summary = self.summary_error = None
        if self.aborted and not (Path(self.out_dir) / self.batch).is_dir():
            return None  # stopped before any board had a record: nothing to sum up
        try:
            self.summary = records.write_batch_summary(self.out_dir, self.batch)
        except (records.RecordError, OSError) as e:
            self.summary_error = f"no batch summary: {e}"
            print(f"hil bringup: {self.summary_error}", file=sys.stderr, flush=True)
        return self.summary

    def _run_all(self) -> list[SlotResult]:
        if self.workers == "processes":
            return self._run_processes()
        return self._run_threads()

    def _run_processes(self) -> list[SlotResult]:
        """Each slot in a process of its own (forked, so it starts with everything imported):
        its test, plugs, engine and record callbacks run there; its status and its requests
        for the shared instruments come to this process over a pipe."""
        import multiprocessing

        from hil.bringup import workers

        workers.warm()  # what every slot's process would import and load again otherwise
        mp = multiprocessing.get_context("fork")
        chans = []
        for ctx in self.contexts:
            parent, child = mp.Pipe()
            proc = mp.Process(target=workers.child_main, args=(self, ctx, child, os.getpid()),
                              name=f"bringup-slot{ctx.config.slot}", daemon=True)
            # The child starts with SIGTERM and SIGINT blocked, and unblocks them once its
            # handlers are in place: an abort sent at once is held, not its death.
            blocked = signal.pthread_sigmask(signal.SIG_BLOCK, workers.ABORT_SIGNALS)
            try:
                proc.start()
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
            child.close()
            chans.append((ctx, proc, parent))
        self.processes = [c[1] for c in chans]
        results: list[SlotResult | None] = [None] * len(chans)
        # Every phase may take its timeout, and wait for the instruments before it.
        deadline = (len(self.phases) + 1) * (self.phase_timeout_s + self.lock_timeout_s)

        def serve(i: int) -> None:
            ctx, proc, conn = chans[i]
            results[i] = workers.serve_child(ctx, proc, conn, self.lock, deadline)

        threads = [threading.Thread(target=serve, args=(i,), daemon=True)
                   for i in range(len(chans))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return [r if r is not None else SlotResult(i, self.serials[i], "ERROR", None,
                                                    "the slot's process died")
                for i, r in enumerate(results)]

    def _run_threads(self) -> list[SlotResult]:
        results: list[SlotResult | None] = [None] * len(self.contexts)

        def work(i: int) -> None:
            results[i] = self.run_slot(self.contexts[i])

        threads = [threading.Thread(target=work, args=(i,), name=f"bringup-slot{i}",
                                    daemon=True) for i in range(len(self.contexts))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return [r if r is not None else SlotResult(i, self.serials[i], "ERROR", None,
                                                    "the slot's thread died")
                for i, r in enumerate(results)]


@contextlib.contextmanager
def aborting_on(station: Station, signals: Sequence[int] = (signal.SIGINT, signal.SIGTERM),
                announce: Callable[[int], None] | None = None) -> Iterator[None]:
    """While inside: `signals` abort the station's run (Station.abort). The handler only
    writes the signal's number to a pipe; a thread of its own does the abort, so that no
    lock the interrupted code holds (a status update, a pipe to the station, OpenHTF's) is
    ever asked for by the handler. `announce(signum)` runs once, at the first. Main thread
    only (signal.signal's rule)."""
    rfd, wfd = os.pipe()

    def handler(signum: int, _frame: object) -> None:
        with contextlib.suppress(OSError):
            os.write(wfd, bytes([signum]))

    def watch() -> None:
        while True:
            try:
                data = os.read(rfd, 1)
            except OSError:
                return
            if not data:
                return
            if announce is not None and not station.aborted:
                announce(data[0])
            station.abort(data[0])

    watcher = threading.Thread(target=watch, name="station-abort", daemon=True)
    watcher.start()
    old = {sig: signal.signal(sig, handler) for sig in signals}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
        os.close(wfd)  # the watcher reads EOF and ends
        watcher.join(timeout=5)
        os.close(rfd)


def quiet_openhtf() -> None:
    """OpenHTF's own console output off (the station prints one line per slot)."""
    from openhtf.util import console_output

    console_output.CLI_QUIET = True
    logging.getLogger("openhtf").setLevel(logging.CRITICAL)
    _quiet_phase_termination()


def _quiet_phase_termination() -> None:
    """An aborted test's phase thread ends by OpenHTF raising ThreadTerminationError in it
    (asynchronously, wherever it is): that is the abort working, not a crash, so its
    traceback is not printed; any other thread's exception still is."""
    from openhtf.util.threads import ThreadTerminationError

    previous = threading.excepthook
    if getattr(previous, "quiet_phase_termination", False):
        return

    def hook(args: threading.ExceptHookArgs) -> None:
        if args.exc_type is not None and issubclass(args.exc_type, ThreadTerminationError):
            return
        previous(args)

    hook.quiet_phase_termination = True  # type: ignore[attr-defined]
    threading.excepthook = hook


def open_slots(count: int, *, targets: Sequence[str] | None = None,
               faults: dict[int, str] | None = None, pace: bool = False,
               seed: int = 1, jitter_ns: int = 0) -> list[SlotConfig]:
    """Slot configs: `targets` (default all "sim"), faults by slot (simulator only), slot i
    seeded seed + i."""
    targets = list(targets or ["sim"] * count)
    faults = faults or {}
    return [SlotConfig(i, targets[i], faults.get(i), seed=seed + i, pace=pace,
                       jitter_ns=jitter_ns) for i in range(count)]

