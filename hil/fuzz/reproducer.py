"""Replaying cases from a fresh firmware, minimising a failing one, and the reproducer files.

A reproducer (out/fuzz/reproducers/*.json by default, the tracked ones in
fixtures/fuzz/reproducers/) is the failing case plus the cases before it that it needs (its
history, usually none), as actions:

    {"format": 1, "signature": "checksum:status", "firmware": "dspid_mutant_...",
     "node_id": "1", "seed": 7, "index": 123, "kind": "oracle",
     "failures": [{"check": "status", "detail": "e returned 0, want -1", "t_ns": ...}],
     "history": [<case>...], "case": <case>}

Replaying runs the cases one after the other on a fresh target with the model, exactly as the
campaign placed them (the status read and probe are re-timed from the model), and judges the
last one. Minimising is delta debugging: first the history (cases), then the fault's actions,
then the bytes of each send, then the times (earlier, where the failure stays).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hil.fuzz.case import Case, HeartbeatGap, HoldRx, Send, StallMain, shifted
from hil.fuzz.ddmin import ddmin
from hil.fuzz.drivers import FuzzTarget, TargetDied
from hil.fuzz.fault import GenContext
from hil.fuzz.model import Ambiguous, FirmwareModel
from hil.fuzz.oracle import Judge, Verdict
from hil.fuzz.schedule import Planned, place, segments

FORMAT = 1
REPO = Path(__file__).resolve().parents[2]
REPRODUCERS = REPO / "fixtures" / "fuzz" / "reproducers"  # the tracked ones (tests replay them)
OUT = Path("out") / "fuzz"  # a campaign's output folder (`hil fuzz --out`)
SAVE_TO = OUT / "reproducers"  # where a campaign writes reproducers unless told (--save-to)


@dataclass
class Outcome:
    """What replaying gave: the last case's verdict, or the death of the firmware."""

    verdict: Verdict | None = None
    death: TargetDied | None = None
    invalid: str = ""

    def matches(self, kind: str, check: str) -> bool:
        """Same kind of failure (a death of the same kind, or the same failed check)."""
        if kind in ("crash", "hang"):
            return self.death is not None and self.death.kind == kind
        return self.verdict is not None and any(f.check == check for f in self.verdict.failures)

    def describe(self) -> str:
        """What the replay gave, in one line (the evidence of "not reproducible")."""
        if self.invalid:
            return f"cannot be replayed: {self.invalid}"
        if self.death is not None:
            return f"firmware {self.death.kind}: {self.death.detail}"
        if self.verdict is None:
            return "no verdict"
        if self.verdict.passed:
            return "the case passed every check"
        return "it failed other checks: " + "; ".join(
            f"{f.check}: {f.detail}" for f in self.verdict.failures)


def replay(make_target: Callable[[], FuzzTarget], ctx: GenContext, cases: list[Case]) -> Outcome:
    """Run cases (copies) on a fresh target; judge the last."""
    cases = [copy.deepcopy(c) for c in cases]
    target = make_target()
    try:
        try:
            session = target.open()
        except TargetDied as d:
            return Outcome(death=d)
        model = FirmwareModel(ctx.node_id, ctx.line, session.version, session.heartbeat_phase_ns,
                              ctx.conditions)
        t = session.t0_ns
        planned = []
        for c in cases:
            try:
                exp = place(model, ctx, c, t)
            except Ambiguous as exc:
                return Outcome(invalid=str(exc))
            planned.append(Planned(c, exp))
            t = c.start_ns + c.duration_ns
        # a board in wall time is judged as the campaign judges it: one case per segment, no
        # pins, no reply latency (hil/fuzz/campaign.py run_batch)
        board = getattr(target, "kind", "") == "serial"
        judge = Judge(model, check_leds=not board and "pins" in getattr(target, "observes",
                                                                         {"pins"}),
                      check_alive=not board, check_timing=not board)
        segs = [s for p in planned for s in segments([p], p.case.start_ns)] if board else \
            segments(planned, session.t0_ns)
        verdicts: list[Verdict] = []
        for seg in segs:
            try:
                obs = target.run(seg)
            except TargetDied as d:
                return Outcome(death=d)
            verdicts += judge.segment(seg, obs)
        return Outcome(verdict=verdicts[-1])
    finally:
        target.close()


def minimise(make_target: Callable[[], FuzzTarget], ctx: GenContext, history: list[Case],
             case: Case, kind: str, check: str, budget: int = 300) -> tuple[list[Case], Case]:
    """The smallest history and case that still fail the same way."""
    calls = [0]

    def fails(hist: list[Case], c: Case) -> bool:
        if calls[0] >= budget:
            return False
        calls[0] += 1
        return replay(make_target, ctx, [*hist, c]).matches(kind, check)

    if history and fails([], case):
        history = []
    elif history:
        history = ddmin(history, lambda h: fails(h, case), budget // 3)

    def with_injection(c: Case, inject: list) -> Case:
        probes = [a for a in c.actions if isinstance(a, Send) and a.role]
        return Case(c.index, c.fault, [*inject, *probes], c.note)

    inject = case.injection()
    if len(inject) > 1:
        inject = ddmin(inject, lambda acts: fails(history, with_injection(case, acts)),
                       budget // 3)
    # the bytes of each send
    for i, a in enumerate(list(inject)):
        if isinstance(a, Send) and len(a.data) > 1:
            idx = list(range(len(a.data)))

            def send_of(keep: list[int], a: Send = a) -> Send:
                return Send(a.t, bytes(a.data[k] for k in keep),
                            bytes(a.flags[k] for k in keep) if a.flags else b"", a.role)

            def fails_with(k: list[int], i: int = i, f: Callable[[list[int]], Send] = send_of
                           ) -> bool:
                return fails(history, with_injection(case, inject[:i] + [f(k)] + inject[i + 1:]))

            keep = ddmin(idx, fails_with, budget // 4)
            inject[i] = send_of(keep)
    # the times: move each action as early as the failure allows
    for i, a in enumerate(list(inject)):
        for dt in (a.t, a.t // 2):
            if dt <= 0 or isinstance(a, HoldRx | StallMain | HeartbeatGap):
                continue
            cand = inject[:i] + [shifted(a, -dt)] + inject[i + 1:]
            if fails(history, with_injection(case, cand)):
                inject = cand
                break
    return history, with_injection(case, inject)


def save(path: Path, *, signature: str, firmware: str, node_id: int, seed: int | str,
         kind: str, failures: list, history: list[Case], case: Case) -> Path:
    """Write a reproducer file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"format": FORMAT, "signature": signature, "firmware": firmware,
           "node_id": chr(node_id), "seed": seed, "index": case.index, "kind": kind,
           "failures": [f.to_json() if hasattr(f, "to_json") else f for f in failures],
           "history": [c.to_json() for c in history], "case": case.to_json()}
    path.write_text(json.dumps(doc, indent=1) + "\n")
    return path


@dataclass
class Reproducer:
    """A loaded reproducer file."""

    path: Path
    signature: str
    firmware: str
    node_id: int
    kind: str
    check: str
    history: list[Case]
    case: Case

    @property
    def cases(self) -> list[Case]:
        """History then the failing case."""
        return [*self.history, self.case]


def load(path: Path) -> Reproducer:
    """Read a reproducer file."""
    d = json.loads(Path(path).read_text())
    if d.get("format") != FORMAT:
        raise ValueError(f"{path}: reproducer format {d.get('format')}, expected {FORMAT}")
    check = d["failures"][0]["check"] if d["failures"] else d["kind"]
    return Reproducer(Path(path), d["signature"], d["firmware"], ord(d["node_id"]), d["kind"],
                      check, [Case.from_json(c) for c in d["history"]], Case.from_json(d["case"]))
