"""Scenario files: a timeline of keywords run on a rig, with measurements checked at the end.

A scenario (fixtures/scenarios/*.toml) names a plant, how many controllers, a limits topic,
and a list of steps. Each step is one keyword, read like the behaviour (Renode's keywords):

    [[step]]
    do = "set_speed"        # set_speed mc speed | broadcast_speed speed | halt mc
    mc = 1                  # set_gains mc kp ki kd | wait ms | mark name
    speed = 300             # load_step ohms [mc] | heartbeat_stop | heartbeat_resume
                            # encoder_glitch mc counts | encoder_lose mc channel [ms]
    [[step]]
    do = "expect_step"      # figures of a speed step from a mark [until a mark]
    mc = 1                  # expect_speed mc speed ms (mean of the last ms within limit)
    mark = "rise"           # expect_status mc value | expect_no_contention
    until = "fall"          # expect_speed_dip mc mark (load-step rejection)
    to = 300                # expect_ramp_asymmetry (fall slope / rise slope)

Measurements come from what the supervisor sees: the speed of every `A` reply (10 ms). A
figure measured again by a later step is named after that step's mark or number
(`speed_error@step9`; `rise_slope@rise2` for a step with mark = "rise2"); the first keeps
the limit's name, so a scenario that measures each figure once reports the plain names.

A file is checked when it is loaded, before anything runs or is written: its keys, types
and ranges against hil/schemas.py's ScenarioFile, then against itself (mc numbers within
`mcs`, marks set before a step refers to them) and the files it names (the plant, the limits
topic and the limits its expectations use). ScenarioError says where, what and how to fix.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from hil import fixtures, schemas
from hil.report import Limits, LimitSet, Measurement, Record, load_limit_file
from hil.targets.rig import Rig

if TYPE_CHECKING:
    from hil.emulators.heartbeat import Heartbeat
    from hil.targets.engine_plant import EngineHeartbeat

SCENARIOS_DIR = fixtures.directory("scenarios")
WAIT_CHUNK_MS = 50  # progress-bar granularity


class ScenarioError(fixtures.FixtureError):
    """A scenario file that cannot be run; the message names the file and the step."""


# ------------------------------------------------------------------ step-response figures


def crossing_time(t: list[float], v: list[float], level: float, rising: bool) -> float:
    """First time v crosses level (linear interpolation between samples), NaN if never."""
    for i in range(1, len(v)):
        a, b = v[i - 1], v[i]
        crossed = (a < level <= b) if rising else (a > level >= b)
        if crossed:
            return t[i - 1] + (level - a) * (t[i] - t[i - 1]) / (b - a)
    return math.nan


def step_figures(
    t: list[float],
    v: list[float],
    *,
    t_step: float,
    v0: float,
    v1: float,
    band: float,
    tail_ms: float = 200.0,
) -> dict[str, float]:
    """Slope (10-90 %), overshoot, settling time and steady-state error of one speed step.

    t in ms, v in mm/s, the step commanded at t_step from v0 to v1; samples up to the end of
    the step's segment. Settling: the time after t_step from which v stays within +-band of
    v1. Steady-state error: mean of v - v1 over the last tail_ms.
    """
    pairs = [(ti, vi) for ti, vi in zip(t, v, strict=True) if ti >= t_step]
    if len(pairs) < 3:
        raise ValueError("fewer than 3 samples after the step")
    ts = [p[0] for p in pairs]
    vs = [p[1] for p in pairs]
    delta = v1 - v0
    rising = delta > 0
    t10 = crossing_time(ts, vs, v0 + 0.1 * delta, rising)
    t90 = crossing_time(ts, vs, v0 + 0.9 * delta, rising)
    slope = 0.8 * abs(delta) / ((t90 - t10) / 1000.0) if t90 > t10 else math.nan
    peak = max(vs) if rising else min(vs)
    overshoot = max(0.0, (peak - v1) / delta * 100.0)
    outside = [ti for ti, vi in zip(ts, vs, strict=True) if abs(vi - v1) > band]
    if not outside:
        settling = 0.0
    elif outside[-1] >= ts[-1]:
        settling = math.nan  # never settled
    else:
        later = [ti for ti in ts if ti > outside[-1]]
        settling = later[0] - t_step
    tail = [vi for ti, vi in zip(ts, vs, strict=True) if ti >= ts[-1] - tail_ms]
    sse = sum(tail) / len(tail) - v1
    return {
        "slope": slope,
        "overshoot": overshoot,
        "settling_time": settling,
        "steady_state_error": sse,
        "t10": t10,
        "t90": t90,
    }


def poll_series(rig: Rig, mc: int) -> tuple[list[float], list[float]]:
    """(t ms, speed mm/s) of every `A` reply of one controller."""
    polls = rig.mcs[mc].polls
    return [p.t_ns / 1e6 for p in polls], [float(p.speed) for p in polls]


# ------------------------------------------------------------------ scenarios


@dataclass
class Scenario:
    """A parsed scenario file."""

    name: str
    doc: str
    plant: str
    mcs: int
    limits_topic: str
    steps: list[dict]
    path: Path | None = None
    heartbeat_jitter_ns: int = 0
    load_ohms: float | None = None  # the bench's load resistor at the start (None: as the plant)

    @classmethod
    def load(cls, name_or_path: str | Path) -> Scenario:
        """Read fixtures/scenarios/NAME.toml or a path; ScenarioError says what is wrong."""
        path, raw = fixtures.read("scenarios", name_or_path, ScenarioError)
        steps = raw.get("step", [])
        if not isinstance(steps, list) or not all(isinstance(st, dict) for st in steps):
            raise ScenarioError(
                f"{path}: step = {steps!r} is not a list of steps; write each step as a table "
                'under its own [[step]] header, e.g. [[step]] / do = "wait" / ms = 100'
            )
        if not steps:
            raise ScenarioError(f"{path}: no [[step]] entries")
        for i, st in enumerate(steps):
            kw = st.get("do")
            if not isinstance(kw, str) or kw not in KEYWORDS:
                hint = schemas.nearest(kw, list(KEYWORDS)) if isinstance(kw, str) else ""
                raise ScenarioError(
                    f"{path}: step {i + 1}: unknown keyword {kw!r}{hint}; use one of "
                    + ", ".join(sorted(KEYWORDS))
                )
        sf = schemas.check(path, raw, schemas.ScenarioFile, ScenarioError)
        _check_consistency(path, sf)
        return cls(
            name=sf.name or path.stem,
            doc=sf.doc,
            plant=sf.plant,
            mcs=sf.mcs,
            limits_topic=sf.limits,
            steps=steps,
            path=path,
            heartbeat_jitter_ns=sf.heartbeat_jitter_ns,
            load_ohms=sf.load_ohms,
        )

    @property
    def duration_ms(self) -> int:
        """Total of the waits: how long the run takes in rig time."""
        return sum(int(s.get("ms", 0)) for s in self.steps if s["do"] == "wait")


def _check_consistency(path: Path, sf: schemas.ScenarioFile) -> None:
    """What the schema cannot see: mc numbers against mcs, marks against the mark steps,
    ramp labels against the expect_step steps, the plant and limits files it names."""
    from hil.plant import PlantParams

    every_mark = {st.name: i for i, st in enumerate(sf.step) if isinstance(st, schemas.Mark)}
    marks: set[str] = set()
    labels: set[str] | None = set()  # None: a label only the run decides
    needs: list[tuple[str, str]] = []  # (where, limit name)
    for i, st in enumerate(sf.step):
        at = f"{path}: step {i + 1} ({st.__struct_config__.tag})"
        mc = getattr(st, "mc", None)
        if mc is not None and mc > sf.mcs:
            raise ScenarioError(
                f"{at}: mc = {mc}, but the scenario has mcs = {sf.mcs}; "
                f"use mc 1..{sf.mcs} or set mcs = {mc}"
            )
        refs: list[tuple[str, str]] = []
        if isinstance(st, schemas.Mark):
            marks.add(st.name)
        elif isinstance(st, schemas.ExpectStep):
            refs = [("mark", st.mark)] + ([("until", st.until)] if st.until else [])
            label = st.known_label()
            labels = None if labels is None or label is None else labels | {label}
        elif isinstance(st, schemas.ExpectSpeedDip):
            refs = [("mark", st.mark)]
            needs += [(at, n) for n in ("speed_dip", "recovery_time", "recovery_band")]
        elif isinstance(st, schemas.ExpectSpeed):
            needs.append((at, st.limit))
        elif isinstance(st, schemas.ExpectRampAsymmetry):
            needs.append((at, "fall_to_rise_slope_ratio"))
            for key, lab in (("rise", st.rise), ("fall", st.fall)):
                if labels is not None and lab not in labels:
                    raise ScenarioError(
                        f"{at}: {key} = {lab!r}: no expect_step before this step measures a "
                        f"step labelled {lab!r} (labels so far: {sorted(labels) or 'none'}); "
                        "add that expect_step first or name one of its labels"
                    )
        for key, name in refs:
            if name in marks:
                continue
            if name in every_mark:
                raise ScenarioError(
                    f"{at}: {key} = {name!r} is set only later, by step "
                    f"{every_mark[name] + 1}; move that mark before this step"
                )
            raise ScenarioError(
                f"{at}: {key} = {name!r} is never set{schemas.nearest(name, list(every_mark))}; "
                f'add a step do = "mark", name = {name!r} where the time should be taken'
            )
    try:
        PlantParams.load(sf.plant)
    except (fixtures.FixtureError, FileNotFoundError) as e:
        raise ScenarioError(f"{path}: plant = {sf.plant!r}: {e}") from None
    lpath, missing = fixtures.find("limits", sf.limits)
    if missing:
        raise ScenarioError(f"{path}: limits = {sf.limits!r}: {missing}")
    try:
        topic = load_limit_file(lpath)
    except fixtures.FixtureError as e:
        raise ScenarioError(f"{path}: limits = {sf.limits!r}: {e}") from None
    for at, name in needs:
        if name not in topic:
            raise ScenarioError(
                f"{at}: needs the limit [{name}]{schemas.nearest(name, list(topic))}, which "
                f"{lpath} does not have (it has {', '.join(sorted(topic))}); add it there or "
                "use another limits topic"
            )


@dataclass
class Run:
    """The state of one scenario run: rig, limits, marks and measurements so far."""

    rig: Rig
    limits: LimitSet
    marks: dict[str, tuple[int, float]] = field(default_factory=dict)  # name -> (ms, from)
    measurements: list[Measurement] = field(default_factory=list)
    progress: Callable[[int], None] | None = None
    step_no: int = 0  # the step running (1 = first)
    step_mark: str | None = None  # its mark, if it names one

    def mc(self, step: dict):
        """The controller a step names (mc = 1 is the first)."""
        n = int(step.get("mc", 1))
        if not 1 <= n <= len(self.rig.mcs):
            raise ScenarioError(f"mc = {n}: the rig has {len(self.rig.mcs)} controller(s)")
        return self.rig.mcs[n - 1]

    def check(self, name: str, value: float, prefix: str = "", **details) -> Measurement:
        """Check a figure against the limit of that name; record and return it."""
        m = self.limits[name].measure(value, **details)
        if prefix:
            m = Measurement(prefix + m.name, m.value, m.unit, m.low, m.high, m.passed, m.details)
        m = self.record(m)
        if self.rig.observers:
            self.rig.observers.on_verdict(
                self.rig.now_ns, m.name, m.passed, {"value": m.value, "unit": m.unit}
            )
        return m

    def record(self, m: Measurement) -> Measurement:
        """Append m; a name measured before gets the step's mark or number after an @."""
        taken = {x.name for x in self.measurements}
        if m.name in taken:
            tags = [t for t in (self.step_mark, f"step{self.step_no}") if t]
            name = next((f"{m.name}@{t}" for t in tags if f"{m.name}@{t}" not in taken), None)
            n = 2
            while name is None or name in taken:
                name, n = f"{m.name}@step{self.step_no}.{n}", n + 1
            m = Measurement(name, m.value, m.unit, m.low, m.high, m.passed, m.details)
        self.measurements.append(m)
        return m


def _set_speed(run: Run, s: dict) -> None:
    mc = run.mc(s)
    run.marks.setdefault(f"_before_{mc.index}", (run.rig.now_ms, 0.0))
    run.rig.set_speed(mc, int(s["speed"]))


def _broadcast_speed(run: Run, s: dict) -> None:
    from protocol.nodes import mc as cmds

    run.rig.broadcast(cmds.SetSpeed(speed=int(s["speed"])))
    run.rig.setpoints[:] = [int(s["speed"])] * len(run.rig.mcs)


def _wait(run: Run, s: dict) -> None:
    left = int(s["ms"])
    while left > 0:
        n = min(WAIT_CHUNK_MS, left)
        run.rig.run_ms(n)
        left -= n
        if run.progress:
            run.progress(n)


def _mark(run: Run, s: dict) -> None:
    run.marks[s["name"]] = (run.rig.now_ms, 0.0)


def _halt(run: Run, s: dict) -> None:
    mc = run.mc(s)
    mc.halt()
    run.rig.setpoints[mc.index] = 0


def _set_gains(run: Run, s: dict) -> None:
    run.mc(s).set_gains(float(s["kp"]), float(s["ki"]), float(s["kd"]))


def _load_step(run: Run, s: dict) -> None:
    ohms = s["ohms"]
    targets = [run.mc(s)] if "mc" in s else run.rig.mcs
    for mc in targets:
        mc.plant.load_step(run.rig.window, None if ohms == "open" else float(ohms))


def _heartbeat(run: Run, step: str) -> Heartbeat | EngineHeartbeat:
    hb = run.rig.heartbeat
    if hb is None:
        raise ScenarioError(f"{step}: {run.rig.target.description} has no heartbeat to stop "
                            "or resume (it needs the pins capability)")
    return hb


def _heartbeat_stop(run: Run, s: dict) -> None:
    _heartbeat(run, "heartbeat_stop").stop()


def _heartbeat_resume(run: Run, s: dict) -> None:
    _heartbeat(run, "heartbeat_resume").resume()


def _encoder_glitch(run: Run, s: dict) -> None:
    run.mc(s).plant.encoder.glitch(run.rig.window, int(s["counts"]))


def _encoder_lose(run: Run, s: dict) -> None:
    ms = s.get("ms")
    run.mc(s).plant.encoder.lose_channel(str(s["channel"]), run.rig.window, ms and int(ms))


def _expect_step(run: Run, s: dict) -> None:
    mc = run.mc(s)
    t_mark, _ = run.marks[s["mark"]]
    t, v = poll_series(run.rig, mc.index)
    t0 = float(t_mark)
    before = [vi for ti, vi in zip(t, v, strict=True) if t0 - 200 <= ti < t0]
    v0 = float(s.get("from", sum(before) / len(before) if before else 0.0))
    v1 = float(s["to"])
    t_end = float(run.marks[s["until"]][0]) if "until" in s else math.inf
    seg = [(ti, vi) for ti, vi in zip(t, v, strict=True) if t0 <= ti < t_end]
    band = (
        run.limits["settling_band"].high if "settling_band" in run.limits else 0.05 * abs(v1 - v0)
    )
    fig = step_figures([p[0] for p in seg], [p[1] for p in seg], t_step=t0, v0=v0, v1=v1, band=band)
    label = s.get("label", "rise" if v1 > v0 else "fall")
    prefix = f"{mc.name}." if len(run.rig.mcs) > 1 and s.get("prefix_mc", False) else ""
    for key in ("slope", "overshoot", "settling_time", "steady_state_error"):
        name = f"{label}_{key}"
        if name in run.limits:
            run.check(name, fig[key], prefix, v0=v0, v1=v1)
    run.marks[f"_fig_{label}"] = (t_mark, fig["slope"])


def _expect_ramp_asymmetry(run: Run, s: dict) -> None:
    rise = run.marks[f"_fig_{s.get('rise', 'rise')}"][1]
    fall = run.marks[f"_fig_{s.get('fall', 'fall')}"][1]
    run.check("fall_to_rise_slope_ratio", fall / rise if rise else math.nan)


def _expect_speed(run: Run, s: dict) -> None:
    mc = run.mc(s)
    t, v = poll_series(run.rig, mc.index)
    window = float(s.get("ms", 200))
    now = run.rig.now_ms
    tail = [vi for ti, vi in zip(t, v, strict=True) if ti >= now - window]
    mean = sum(tail) / len(tail) if tail else math.nan
    run.check(s.get("limit", "speed_error"), mean - float(s["speed"]), speed=float(s["speed"]))


def _expect_speed_dip(run: Run, s: dict) -> None:
    mc = run.mc(s)
    t_mark, _ = run.marks[s["mark"]]
    t, v = poll_series(run.rig, mc.index)
    before = [vi for ti, vi in zip(t, v, strict=True) if t_mark - 200 <= ti < t_mark]
    ref = sum(before) / len(before)
    after = [(ti, vi) for ti, vi in zip(t, v, strict=True) if ti >= t_mark]
    dip = max(abs(vi - ref) for _, vi in after)
    band = run.limits["recovery_band"].high
    outside = [ti for ti, vi in after if abs(vi - ref) > band]
    recovery = (outside[-1] - t_mark + 10.0) if outside else 0.0
    if outside and outside[-1] >= after[-1][0]:
        recovery = math.nan
    run.check("speed_dip", dip, speed_before=ref)
    run.check("recovery_time", recovery)


def _expect_status(run: Run, s: dict) -> None:
    status = run.mc(s).read_status()
    want = int(s["value"])
    m = Measurement(f"{run.mc(s).name}.status", status, "", want, want, status == want, {})
    run.record(m)


def _expect_no_contention(run: Run, s: dict) -> None:
    n = len(run.rig.bus.contentions)
    run.record(Measurement("bus_contentions", n, "", 0, 0, n == 0, {}))


# keyword -> (function, required arguments)
KEYWORDS: dict[str, tuple[Callable[[Run, dict], None], tuple[str, ...]]] = {
    "set_speed": (_set_speed, ("speed",)),
    "broadcast_speed": (_broadcast_speed, ("speed",)),
    "wait": (_wait, ("ms",)),
    "mark": (_mark, ("name",)),
    "halt": (_halt, ()),
    "set_gains": (_set_gains, ("kp", "ki", "kd")),
    "load_step": (_load_step, ("ohms",)),
    "heartbeat_stop": (_heartbeat_stop, ()),
    "heartbeat_resume": (_heartbeat_resume, ()),
    "encoder_glitch": (_encoder_glitch, ("counts",)),
    "encoder_lose": (_encoder_lose, ("channel",)),
    "expect_step": (_expect_step, ("mark", "to")),
    "expect_ramp_asymmetry": (_expect_ramp_asymmetry, ()),
    "expect_speed": (_expect_speed, ("speed",)),
    "expect_speed_dip": (_expect_speed_dip, ("mark",)),
    "expect_status": (_expect_status, ("value",)),
    "expect_no_contention": (_expect_no_contention, ()),
}


def run_scenario(
    scenario: Scenario,
    rig: Rig,
    *,
    limits: Limits | None = None,
    progress: Callable[[int], None] | None = None,
) -> Record:
    """Run every step on a started rig; the Record of its measurements."""
    limits = limits if limits is not None else Limits.load()
    try:
        topic = limits[scenario.limits_topic]
    except KeyError as e:
        raise ScenarioError(
            f"{scenario.name}: limits = {scenario.limits_topic!r}: {e.args[0]}"
        ) from None
    run = Run(rig, topic, progress=progress)
    if scenario.load_ohms is not None:
        for feed in rig.feeds:
            feed.plant.set_load_resistance(float(scenario.load_ohms))
    for i, step in enumerate(scenario.steps):
        fn, _args = KEYWORDS[step["do"]]
        run.step_no, run.step_mark = i + 1, step.get("mark")
        try:
            fn(run, step)
        except (KeyError, ValueError) as e:
            raise ScenarioError(f"{scenario.name}: step {i + 1} ({step['do']}): {e}") from e
    meta = {
        "scenario": scenario.name,
        "target": rig.target.description,
        "plant": scenario.plant,
        "controllers": len(rig.mcs),
        "rig time": f"{rig.now_ms} ms",
    }
    return Record(scenario.name, tuple(run.measurements), meta)
