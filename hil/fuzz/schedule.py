"""Lay cases out in virtual time, one after the other, with the model's expectations.

Case `index` of a campaign with seed `seed` is drawn from its own random stream
(`random.Random(f"{seed}/{index}")`), so the same seed gives the same cases whatever the
batch size or the number of workers. Each case is the fault's injection, then — once the
model says the receiver is idle and every status window has closed — the status read `e` and
a recovery probe (a random command that must be answered), back to back. The case ends when
the model says the last reply is on the wire. Cases are grouped into segments, each run by
the target in one exchange; a segment holds at most MAX_HOLDS interrupt hold-offs and as
many main-loop stalls (the vmcu keeps 8 windows per vector and 16 main-loop windows).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from hil.fuzz.case import INJECT, PROBE, READ, Action, Case, HoldRx, Send, StallMain
from hil.fuzz.fault import US, Fault, GenContext
from hil.fuzz.model import Ambiguous, CaseExpectation, FirmwareModel

READ_GAP_NS = 300 * US  # LED2 must be on for this long before the read
CASE_GAP_NS = 200 * US
MAX_HOLDS = 8
SEGMENT_CASES = 250
SEGMENT_NS = 1_000_000_000
ATTEMPTS = 25


class GeneratorError(RuntimeError):
    """A fault could not make an unambiguous case that exercises it."""


@dataclass(slots=True)
class Planned:
    """A case with its place in time and the model's expectation."""

    case: Case
    exp: CaseExpectation


@dataclass(slots=True)
class Segment:
    """Consecutive cases the target runs in one exchange."""

    start_ns: int
    end_ns: int = 0
    cases: list[Planned] = field(default_factory=list)
    holds: int = 0
    stalls: int = 0


def case_rng(seed: int | str, index: int) -> random.Random:
    """The random stream of one case."""
    return random.Random(f"{seed}/{index}")


def pick_fault(rng: random.Random, faults: list[Fault]) -> Fault:
    """A fault class, by weight."""
    return rng.choices(faults, weights=[f.weight for f in faults])[0]


def place(model: FirmwareModel, ctx: GenContext, case: Case, start_ns: int) -> CaseExpectation:
    """Run a case's injection through the model at start_ns, then its read and probe (their
    times are set here from the model's quiet point). Raises Ambiguous (model restored)."""
    cp = model.checkpoint()
    try:
        inject = case.injection()
        exp = model.apply(start_ns, inject)
        read_t = exp.quiet_ns - start_ns + READ_GAP_NS
        probes = [a for a in case.actions if isinstance(a, Send) and a.role != INJECT]
        timed: list[Action] = [Send(read_t, a.data, a.flags, a.role) for a in probes]
        model.apply(start_ns, timed, out=exp)
    except Ambiguous:
        model.restore(cp)
        raise
    case.actions = inject + timed
    case.start_ns = start_ns
    case.duration_ns = exp.end_ns - start_ns + CASE_GAP_NS
    return exp


def generate(model: FirmwareModel, ctx: GenContext, faults: list[Fault], seed: int | str,
             index: int, start_ns: int) -> Planned:
    """Draw case `index` and place it at start_ns."""
    rng = case_rng(seed, index)
    fault = pick_fault(rng, faults)
    for _ in range(ATTEMPTS):
        actions, note = fault.inject(rng, ctx)
        probe, _ = ctx.factory.read_request(rng, ctx.target_id(rng))
        case = Case(index, fault.name, [*actions,
                                        Send(0, ctx.factory.status_read(ctx.node_id), role=READ),
                                        Send(0, probe, role=PROBE)], note)
        cp = model.checkpoint()
        try:
            exp = place(model, ctx, case, start_ns)
        except Ambiguous:
            continue
        if fault.accepts([la.code for la in exp.latches]):
            return Planned(case, exp)
        model.restore(cp)
    raise GeneratorError(f"fault {fault.name!r} made no usable case in {ATTEMPTS} draws "
                         f"(seed {seed}, case {index})")


def segments(planned: list[Planned], start_ns: int) -> list[Segment]:
    """Group placed cases into segments."""
    out: list[Segment] = []
    seg = Segment(start_ns)
    for p in planned:
        holds = sum(1 for a in p.case.actions if isinstance(a, HoldRx))
        stalls = sum(1 for a in p.case.actions if isinstance(a, StallMain))
        if seg.cases and (seg.holds + holds > MAX_HOLDS or seg.stalls + stalls > MAX_HOLDS
                          or len(seg.cases) >= SEGMENT_CASES
                          or p.case.start_ns - seg.start_ns > SEGMENT_NS):
            seg.end_ns = p.case.start_ns
            out.append(seg)
            seg = Segment(p.case.start_ns)
        seg.cases.append(p)
        seg.holds += holds
        seg.stalls += stalls
    if seg.cases:
        last = seg.cases[-1].case
        seg.end_ns = last.start_ns + last.duration_ns
        out.append(seg)
    return out
