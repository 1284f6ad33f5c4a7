"""A fuzzing campaign: generate, run, judge, minimise, report.

Cases are run in batches, each on a fresh target (so a batch's result depends only on the
seed and its case indices: the same seed gives the same cases and the same result, whatever
the number of workers). A batch is planned by the model in virtual time and run in segments,
many cases per exchange with the simulator. When the firmware crashes or hangs, the case that
was running is recorded as a finding, the target is restarted and the batch goes on after it.
Every new failure signature (fault class and failed check) is replayed on a fresh target; if
it fails the same way again it is minimised, replayed once more and saved as a reproducer
(in out/fuzz/reproducers/ unless told otherwise), else reported "not reproducible" with what
the replay gave.

With several workers, each is a process of its own process group (a Ctrl-C on the terminal
reaches the campaign only) that gets SIGKILL when the campaign's process dies (Linux
PR_SET_PDEATHSIG; so do their engines); an interrupted campaign (SIGINT, or SIGTERM, which
`sigterm_interrupts` turns into Terminated) kills its workers and their engines before the
exception goes on.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from hil import tables
from hil.engine.process import die_with_parent
from hil.fuzz import board_faults, line_faults, packet_faults  # noqa: F401 - register faults
from hil.fuzz.case import Case
from hil.fuzz.drivers import TargetDied, make_driver
from hil.fuzz.fault import REGISTRY, Fault, GenContext
from hil.fuzz.model import FirmwareModel
from hil.fuzz.oracle import Failure, Judge, Verdict
from hil.fuzz.reproducer import SAVE_TO, minimise, replay, save
from hil.fuzz.schedule import Planned, generate, segments
from hil.progress import progress_bar

DEFAULT_BATCH = 2000


@dataclass
class Config:
    """Everything that defines a campaign (same config, same result)."""

    target: str = "sim"
    cases: int = 1000
    seed: int | str = 0
    faults: list[str] = field(default_factory=list)  # empty: every fault the target allows
    node_id: int = ord("1")
    batch: int = DEFAULT_BATCH
    jobs: int = 1
    firmware: str | None = None  # the sim's firmware (default dspid; a name or a node .so)
    timing: str = "zero"  # the sim's time model; "timed" judges with zero-time windows
    minimise: bool = True
    reproducers: Path = SAVE_TO  # fixtures/fuzz/reproducers only when asked (--save-to)
    max_reproducers: int = 5
    progress: bool = False
    farm: str = ""  # a rig-name pattern: shards over the farm's free matching rigs
    connect: str | None = None  # the farm's endpoint(s) (default HIL_ZENOH_CONNECT)


def make_target(cfg: Config):
    """The driver of a config's target: 'sim' or a pyserial URL / device path, or with
    `farm` the first free rig of the farm that matches (hil/farm/fuzz.py)."""
    if cfg.farm:
        from hil.farm.fuzz import FarmDriver, free_rigs

        return FarmDriver(free_rigs(cfg.farm, cfg.connect)[0]["name"], cfg.node_id,
                          connect=cfg.connect)
    return make_driver(cfg.target, cfg.node_id, cfg.firmware, cfg.timing)


def select_faults(cfg: Config, capabilities: frozenset[str]) -> tuple[list[Fault], dict[str, str]]:
    """The faults to run and those skipped (name -> reason)."""
    names = cfg.faults or list(REGISTRY)
    unknown = [n for n in names if n not in REGISTRY]
    if unknown:
        raise ValueError(f"unknown fault(s) {', '.join(unknown)}; faults are "
                         f"{', '.join(REGISTRY)}")
    run, skipped = [], {}
    for n in names:
        why = REGISTRY[n].missing(capabilities)
        if why:
            skipped[n] = why
        else:
            run.append(REGISTRY[n])
    return run, skipped


@dataclass
class Finding:
    """A failed case (or a crash/hang while it ran)."""

    kind: str  # "oracle", "crash", "hang"
    signature: str
    index: int
    fault: str
    failures: list[dict]
    case: dict
    history: list[dict] = field(default_factory=list)
    reproducer: str = ""
    not_reproducible: str = ""  # why no reproducer was written: what the replay gave

    def to_json(self) -> dict:
        """The finding as a JSON object."""
        d = {"kind": self.kind, "signature": self.signature, "index": self.index,
             "fault": self.fault, "failures": self.failures, "reproducer": self.reproducer}
        if self.not_reproducible:
            d["not_reproducible"] = self.not_reproducible
        return d


@dataclass
class BatchResult:
    """What one batch gave (picklable: crosses process boundaries)."""

    counts: dict[str, list[int]] = field(default_factory=dict)  # fault -> [cases, passed]
    findings: list[Finding] = field(default_factory=list)
    virtual_ns: int = 0
    restarts: int = 0
    unjudged: dict[int, str] = field(default_factory=dict)  # case index -> why not judged


def _count(res: BatchResult, v: Verdict) -> None:
    c = res.counts.setdefault(v.case.fault, [0, 0])
    c[0] += 1
    c[1] += 1 if v.passed else 0


def run_batch(cfg: Config, indices: list[int], driver=None) -> BatchResult:
    """Run these case indices on fresh targets (restarted after a death); `driver` makes
    them (default: the config's target)."""
    res = BatchResult()
    todo = list(indices)
    while todo:
        target = driver() if driver is not None else make_target(cfg)
        faults, _ = select_faults(cfg, target.capabilities)
        ctx = GenContext(cfg.node_id, capabilities=target.capabilities)
        try:
            session = target.open()
        except TargetDied as d:
            res.findings.append(Finding(d.kind, f"start-up:{d.kind}", todo[0], "start-up",
                                        [{"check": d.kind, "detail": d.detail}], {}))
            target.close()
            return res
        board = target.kind == "serial"
        model = FirmwareModel(cfg.node_id, ctx.line, session.version, session.heartbeat_phase_ns,
                              ctx.conditions)
        t = session.t0_ns
        planned: list[Planned] = []
        for i in todo:
            p = generate(model, ctx, faults, cfg.seed, i, t)
            planned.append(p)
            t = p.case.start_ns + p.case.duration_ns
        judge = Judge(model, check_leds=not board, check_alive=not board, check_timing=not board)
        per_seg = 1 if board else None
        segs = segments(planned, session.t0_ns) if per_seg is None else [
            s for p in planned for s in segments([p], p.case.start_ns)]
        done = 0
        died = None
        for seg in segs:
            try:
                obs = target.run(seg)
            except TargetDied as d:
                died = (d, seg)
                break
            if obs.unjudged:  # the target says its observation is no evidence either way
                res.unjudged.update((p.case.index, obs.unjudged) for p in seg.cases)
                done += len(seg.cases)
                continue
            for v in judge.segment(seg, obs):
                _count(res, v)
                if not v.passed:
                    res.findings.append(_finding(v, planned))
            done += len(seg.cases)
        res.virtual_ns += (seg.end_ns if died is None else seg.start_ns) - session.t0_ns
        target.close()
        if died is None:
            break
        death, seg = died
        culprit = _culprit(death, seg)
        c = culprit.case
        res.counts.setdefault(c.fault, [0, 0])[0] += 1
        res.findings.append(Finding(death.kind, f"{c.fault}:{death.kind}", c.index, c.fault,
                                    [{"check": death.kind, "detail": death.detail,
                                      "t_ns": death.t_ns}],
                                    c.to_json(),
                                    [p.case.to_json() for p in planned[:planned.index(culprit)]]))
        res.restarts += 1
        # the cases of the segment before the culprit were not judged: run them again
        k = planned.index(culprit)
        todo = [p.case.index for p in planned[done:k]] + [p.case.index for p in planned[k + 1:]]
    return res


def _culprit(d: TargetDied, seg) -> Planned:
    """The case running when the firmware died (the first of the segment if unknown)."""
    if d.t_ns is not None:
        for p in seg.cases:
            if p.case.start_ns <= d.t_ns < p.case.start_ns + p.case.duration_ns:
                return p
    return seg.cases[0]


def _finding(v: Verdict, planned: list[Planned]) -> Finding:
    k = next(i for i, p in enumerate(planned) if p.case is v.case)
    return Finding("oracle", v.signature, v.case.index, v.case.fault,
                   [f.to_json() for f in v.failures], v.case.to_json(),
                   [p.case.to_json() for p in planned[max(0, k - 3):k]])


@dataclass
class Result:
    """A whole campaign."""

    config: Config
    target: str
    counts: dict[str, list[int]]
    skipped: dict[str, str]
    findings: list[Finding]
    wall_s: float
    virtual_s: float
    restarts: int
    unjudged: dict[int, str] = field(default_factory=dict)  # case index -> why not judged

    @property
    def cases(self) -> int:
        """Cases run."""
        return sum(c[0] for c in self.counts.values())

    @property
    def failed(self) -> int:
        """Cases that failed a check (or killed the firmware)."""
        return sum(c[0] - c[1] for c in self.counts.values())

    def to_json(self) -> dict:
        """The campaign as a JSON object (`hil fuzz --json`)."""
        return {
            "target": self.target, "seed": self.config.seed, "cases": self.cases,
            "failed": self.failed, "wall_s": round(self.wall_s, 3),
            "cases_per_s": round(self.cases / self.wall_s, 1) if self.wall_s else None,
            "virtual_s": round(self.virtual_s, 3), "restarts": self.restarts,
            "faults": {k: {"cases": c[0], "passed": c[1], "failed": c[0] - c[1]}
                       for k, c in sorted(self.counts.items())},
            "skipped": self.skipped,
            "unjudged": [{"index": i, "why": why} for i, why in sorted(self.unjudged.items())],
            "findings": [f.to_json() for f in self.findings],
        }


def _batches(cfg: Config) -> list[list[int]]:
    return [list(range(i, min(cfg.cases, i + cfg.batch))) for i in range(0, cfg.cases, cfg.batch)]


def run(cfg: Config) -> Result:
    """Run a campaign (see the module doc)."""
    probe = make_target(cfg)
    _, skipped = select_faults(cfg, probe.capabilities)
    if not select_faults(cfg, probe.capabilities)[0]:
        raise ValueError("no fault can run on this target: " + "; ".join(
            f"{k}: {v}" for k, v in skipped.items()))
    t0 = time.monotonic()
    total = BatchResult()
    progress = progress_bar(cfg.cases, unit="case", desc="fuzz", enabled=cfg.progress)
    batches = _batches(cfg)

    def merge(r: BatchResult) -> None:
        for k, (n, ok) in r.counts.items():
            c = total.counts.setdefault(k, [0, 0])
            c[0] += n
            c[1] += ok
        total.findings += r.findings
        total.virtual_ns += r.virtual_ns
        total.restarts += r.restarts
        total.unjudged.update(r.unjudged)
        progress.set_postfix(findings=len(total.findings), refresh=False)
        progress.update(sum(n for n, _ in r.counts.values()) + len(r.unjudged))

    if cfg.farm:
        _run_farm(cfg, batches, merge)
    elif cfg.jobs > 1 and cfg.target == "sim":
        _run_pool(cfg, batches, merge)
    else:
        for b in batches:
            merge(run_batch(cfg, b))
    progress.close()
    wall = time.monotonic() - t0
    findings = sorted(total.findings, key=lambda f: f.index)
    result = Result(cfg, probe.description, total.counts, skipped, findings, wall,
                    total.virtual_ns / 1e9, total.restarts, dict(sorted(total.unjudged.items())))
    if cfg.minimise:
        _reproduce(cfg, result)
    return result


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as an interrupt so everything that cleans up on Ctrl-C does so."""


@contextlib.contextmanager
def sigterm_interrupts():
    """While inside, SIGTERM raises Terminated in the main thread (elsewhere: no change)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_term(signum, frame):
        raise Terminated("SIGTERM")

    old = signal.signal(signal.SIGTERM, on_term)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _worker_init(parent: int) -> None:
    """A worker: default SIGINT/SIGTERM (no traceback), its own process group (with its
    engines: the terminal's Ctrl-C is for the campaign), SIGKILL when the campaign dies."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    os.setpgrp()
    die_with_parent(signal.SIGKILL, parent)


def _kill_pool(pool: ProcessPoolExecutor) -> None:
    """Kill every worker and its process group (its engines), at once; reap the workers and
    the pool's manager thread, so that nothing is left for the interpreter's exit to join (a
    second Ctrl-C meanwhile is ignored: the campaign is stopping already)."""
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        for p in procs:
            for kill in (os.killpg, os.kill):  # killpg fails if it has no group of its own yet
                try:
                    kill(p.pid, signal.SIGKILL)
                    break
                except (ProcessLookupError, PermissionError, TypeError):
                    continue
        for p in procs:
            p.join(timeout=5)
        pool.shutdown(wait=True, cancel_futures=True)
    finally:
        if main:
            signal.signal(signal.SIGINT, old)


def _run_pool(cfg: Config, batches: list[list[int]], merge) -> None:
    pool = ProcessPoolExecutor(max_workers=cfg.jobs, initializer=_worker_init,
                               initargs=(os.getpid(),))
    try:
        futures = {pool.submit(run_batch, cfg, b): i for i, b in enumerate(batches)}
        done: dict[int, BatchResult] = {}
        nxt = 0
        for fut in as_completed(futures):
            done[futures[fut]] = fut.result()  # a worker's error stops the campaign at once
            while nxt in done:  # merged in batch order: the same result whatever the jobs
                merge(done.pop(nxt))
                nxt += 1
    except BaseException:
        _kill_pool(pool)
        raise
    pool.shutdown(wait=True)


def _run_farm(cfg: Config, batches: list[list[int]], merge) -> None:
    """The batches as shards over every free rig of the farm that matches (hil/farm/fuzz.py),
    merged in batch order; a lost rig's shard is rerun on another."""
    import sys

    from hil.farm.fuzz import FarmDriver, free_rigs, run_shards

    rigs = [r["name"] for r in free_rigs(cfg.farm, cfg.connect)]

    def one(rig: str, batch: list[int]) -> BatchResult:
        return run_batch(cfg, batch, lambda: FarmDriver(rig, cfg.node_id, connect=cfg.connect))

    def lost(rig: str, why: str) -> None:
        print(f"hil fuzz: rig {rig} lost ({why}); its shard is rerun on another rig",
              file=sys.stderr)

    run_shards(batches, rigs, one, merge, on_lost=lost)


def _reproduce(cfg: Config, result: Result) -> None:
    """Replay the first finding of every signature; if it fails the same way, minimise it,
    replay the result and save it; else mark it not reproducible, with the evidence."""
    seen: Counter[str] = Counter()
    probe = make_target(cfg)
    ctx = GenContext(cfg.node_id, capabilities=probe.capabilities)
    firmware = Path(getattr(probe, "firmware", cfg.target)).name.removesuffix(".so")
    for f in result.findings:
        seen[f.signature] += 1
        if seen[f.signature] > 1 or len(seen) > cfg.max_reproducers or not f.case:
            continue
        case = Case.from_json(f.case)
        history = [Case.from_json(c) for c in f.history]
        check = f.failures[0]["check"] if f.failures else f.kind
        again = replay(lambda: make_target(cfg), ctx, [*history, case])
        if not again.matches(f.kind, check):
            f.not_reproducible = (f"not reproducible: replayed on a fresh target, "
                                  f"{again.describe()}")
            continue
        history, case = minimise(lambda: make_target(cfg), ctx, history, case, f.kind, check)
        again = replay(lambda: make_target(cfg), ctx, [*history, case])
        if not again.matches(f.kind, check):
            f.not_reproducible = (f"not reproducible: the minimised case, replayed, "
                                  f"{again.describe()}")
            continue
        name = f"{firmware}-{f.signature.replace(':', '-')}-{cfg.seed}-{f.index}.json"
        path = save(cfg.reproducers / name, signature=f.signature, firmware=firmware,
                    node_id=cfg.node_id, seed=cfg.seed, kind=f.kind,
                    failures=[Failure(str(x.get("check", "")), str(x.get("detail", "")),
                                      int(x.get("t_ns") or 0))
                              for x in f.failures],
                    history=history, case=case)
        f.reproducer = str(path)


def summary_table(result: Result) -> str:
    """The per-fault table printed at the end of a campaign."""
    rows = [("fault", "cases", "passed", "failed")]
    for k in sorted(set(result.counts) | set(result.skipped)):
        if k in result.counts:
            n, ok = result.counts[k]
            rows.append((k, str(n), str(ok), str(n - ok)))
        else:
            rows.append((k, "-", "-", f"skipped: {result.skipped[k]}"))
    n = result.cases
    rows.append(("total", str(n), str(n - result.failed), str(result.failed)))
    lines = tables.render(rows, align="<>>", pad_last=False)
    rate = n / result.wall_s if result.wall_s else 0.0
    lines.append(f"{n} cases in {result.wall_s:.2f} s ({rate:.0f} cases/s), "
                 f"{result.virtual_s:.2f} s of virtual time, {result.restarts} restart(s), "
                 f"{len(result.findings)} finding(s)")
    if result.unjudged:
        first = next(iter(result.unjudged.values()))
        lines.append(f"{len(result.unjudged)} case(s) run but not judged (not in the counts "
                     f"above): {first}")
    for f in result.findings[:10]:
        d = f.failures[0]["detail"] if f.failures else ""
        lines.append(f"  case {f.index} [{f.signature}] {d}"
                     + (f" -> {f.reproducer}" if f.reproducer else "")
                     + (f" ({f.not_reproducible})" if f.not_reproducible else ""))
    return "\n".join(lines)


def default_jobs() -> int:
    """One worker per core."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else os.cpu_count() or 1)



