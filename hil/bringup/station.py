"""A bring-up station: N slots, each board in its own OpenHTF test, all at once.

Each slot runs the procedure (hil/bringup/procedure.py) in a thread of its own with its own
plugs (its target, its operator line, its view of the instruments); the shared supply meter
and load are handed out first come, first served (plugs.FifoLock). A slot that fails, errors
(its target died) or hangs (a phase over its timeout: OpenHTF abandons it and the plugs'
tearDown closes the target, which kills a hung simulator) ends on its own; the others go on.
Every slot's progress goes to a StationStatus (hil/bringup/status.py), every test record to
the output callbacks of `record_callbacks`: hil.bringup.records' when that module is there,
otherwise OpenHTF's JSON record per board, written atomically (a temporary file renamed).
"""

from __future__ import annotations

import importlib
import logging
import os
import re
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TextIO

import openhtf as htf
from openhtf.core.test_record import PhaseOutcome, TestRecord
from openhtf.output.callbacks import json_factory

from hil.bringup import procedure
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

DEFAULT_OUT = Path("out/bringup")
TEST_NAME = "dspid_bringup"
#: a serial number as the labels print it: letters, digits and dashes, 4..32 characters
SERIAL_PATTERN = r"[A-Z0-9][A-Z0-9-]{3,31}"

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


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]", "_", name) or "_"


class AtomicJsonRecord(json_factory.OutputToJSON):
    """OpenHTF's JSON test record, one file per board in `out_dir`:
    <dut_id>.<start ms>.json, written to a temporary file in the same folder and renamed
    only once complete, so a reader never sees half a record and a failure leaves none."""

    def __init__(self, out_dir: Path) -> None:
        super().__init__(str(out_dir / "unused"), inline_attachments=True, indent=1)
        self.out_dir = Path(out_dir)
        self.written: list[Path] = []

    def path_for(self, rec: TestRecord) -> Path:
        return self.out_dir / f"{_safe(str(rec.dut_id))}.{rec.start_time_millis}.json"

    def __call__(self, rec: TestRecord) -> None:
        text = "".join(self.serialize_test_record(rec))
        path = self.path_for(rec)
        write_atomic(path, text.encode("utf-8"))
        self.written.append(path)


def write_atomic(path: Path, data: bytes) -> None:
    """`data` into `path` via a temporary file in its folder, fsynced, then renamed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def record_callbacks(out_dir: Path, *, batch: str, station: str,
                     db_url: str | None) -> list[RecordCallback]:
    """The output callbacks of every slot's test: hil.bringup.records.output_callbacks when
    that module exists, else OpenHTF's JSON record per board (AtomicJsonRecord)."""
    try:
        records = importlib.import_module("hil.bringup.records")
    except ModuleNotFoundError as e:
        if e.name != "hil.bringup.records":
            raise
        records = None
    if records is not None and hasattr(records, "output_callbacks"):
        return list(records.output_callbacks(out_dir, batch=batch, station=station,
                                             db_url=db_url))
    return [AtomicJsonRecord(out_dir)]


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
    batch: str = ""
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
            self.callbacks = record_callbacks(self.out_dir, batch=self.batch,
                                              station=self.station, db_url=self.db_url)
        self.contexts: list[SlotContext] = []
        self.processes: list = []  # the slots' processes (workers="processes")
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
            test.execute(test_start=lambda: ctx.serial)
        except Exception as e:  # noqa: BLE001 - one slot's crash never stops the others
            result = SlotResult(slot, ctx.serial, "ERROR", None,
                                f"the slot could not run: {type(e).__name__}: {e}")
        else:
            if records:
                result = summarise(records[-1], slot, ctx.serial, self.phase_timeout_s)
            else:
                result = SlotResult(slot, ctx.serial, "ERROR", None, "no test record")
        result.wall_s = time.time() - t0
        status.update(slot, state=STATE_OF.get(result.outcome, "error"),
                           finished=time.time(), message=result.message,
                           phase=result.failed_phase)
        if self.console is not None:
            where = f" at {result.failed_phase!r}" if result.failed_phase else ""
            print(f"slot {slot} {ctx.serial}: {result.outcome}{where}: {result.message}",
                  file=self.console, flush=True)
        return result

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
            proc = mp.Process(target=workers.child_main, args=(self, ctx, child),
                              name=f"bringup-slot{ctx.config.slot}", daemon=True)
            proc.start()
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


def quiet_openhtf() -> None:
    """OpenHTF's own console output off (the station prints one line per slot)."""
    from openhtf.util import console_output

    console_output.CLI_QUIET = True
    logging.getLogger("openhtf").setLevel(logging.CRITICAL)


def open_slots(count: int, *, targets: Sequence[str] | None = None,
               faults: dict[int, str] | None = None, pace: bool = False,
               seed: int = 1, jitter_ns: int = 0) -> list[SlotConfig]:
    """Slot configs: `targets` (default all "sim"), faults by slot (simulator only), slot i
    seeded seed + i."""
    targets = list(targets or ["sim"] * count)
    faults = faults or {}
    return [SlotConfig(i, targets[i], faults.get(i), seed=seed + i, pace=pace,
                       jitter_ns=jitter_ns) for i in range(count)]

