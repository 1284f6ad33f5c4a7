"""The bring-up procedure of a dsPID board, as OpenHTF phases (docs/bringup.md).

Every phase drives the board through the harness (the rig of the slot's TargetPlug: the
supervisor bus, chip select, heartbeat) and measures it with the station's instruments
(InstrumentsPlug). Its measurements and their validators come from one place,
fixtures/limits/bringup.toml (the speed step's from step_response.toml, shared with
`hil run photo2_step`). A phase that fails carries a diagnosis: what to check on the board,
in the record (OpenHTF's `diagnoses`) and on the console. The test stops at the first failed
phase: a later phase would only repeat the symptom.

    power_up          supply voltage and idle current, LED1 steady while waiting
    uart_receive      40 packets to another ID framed before the enable: LED2 stays dark
    chip_select_id    ID '1' taken under the chip select, refused without it
    firmware_version  `R`: dsPID 1.0.0
    led1_blink        LED1's period and on-time from the light sensor's edges
    uart_error_path   a packet with a wrong checksum: -1 and LED2; `e` clears both
    motor_direction   a forward setpoint turns the wheel forwards
    encoder_scale     encoder counts per mm of the reference (sign and scale)
    heartbeat_watchdog  heartbeat stopped: -40 and the bridge open; resumed: drives again
    current_offset    `C` at rest
    current_gain      `C` against the probe under a 2 ohm load
    step_response     the Photo 2 step 50 -> 300 -> 50 mm/s; step_response.png attached
    overload_trip     a 1 ohm load at 500 mm/s: -30 after 500 ms over 2500 mA
"""

from __future__ import annotations

import functools
import math
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import openhtf as htf
from openhtf.core.diagnoses_lib import DiagResultEnum
from openhtf.core.phase_descriptor import PhaseDescriptor
from openhtf.core.test_record import PhaseRecord
from openhtf.util import units as htf_units
from openhtf.util.threads import ThreadTerminationError

from hil import pins
from hil.bringup.plugs import InstrumentsPlug, OperatorPlug, TargetPlug
from hil.bringup.status import MeasurementView
from hil.report import Limit, LimitSet, load_limit_file
from hil.targets.rig import Rig
from protocol.constants import MC_CURRENT_LIMIT_MA
from protocol.nodes import mc as cmds

LIMITS_TOPIC = "bringup"
STEP_TOPIC = "step_response"
STEP_SCENARIO = "photo2_step"
STEP_FIGURES = ("rise_slope", "rise_overshoot", "rise_settling_time", "rise_steady_state_error",
                "fall_slope", "fall_overshoot", "fall_settling_time", "fall_steady_state_error",
                "fall_to_rise_slope_ratio")
PHASE_TIMEOUT_S = 60.0  # wall time of one phase before the slot counts as hung
ASSIGNED_ID = "1"
FOREIGN_ID = "5"  # an ID no board on the station has: packets to it are framed, not run
GAIN_LOAD_OHMS = 2.0
OVERLOAD_LOAD_OHMS = 1.0
OVERLOAD_SPEED = 500
#: `R`'s reply is 29 bytes, 5.0 ms on the wire at 57600 baud: longer than the supervisor's
#: 5 ms reply timeout when it starts late in its 1 ms tick, so the station waits 20 ms
VERSION_TIMEOUT_MS = 20


@dataclass(frozen=True)
class Check:
    """One phase as the operator knows it."""

    id: str
    title: str  # the phase's name in the record and on the page
    failure: str  # what to check on the board when it fails
    measurements: tuple[str, ...]  # names in bringup.toml (or step_response.toml)


CHECKS: tuple[Check, ...] = (
    Check("power_up", "Power-up and LED1 steady",
          "Check the 12 V input connector, the 5 V regulator and shorts on the supply rails "
          "(idle current); a dark LED1: the LED, its resistor, RE3, the oscillator.",
          ("supply_voltage", "supply_current_idle", "led1_lit_waiting", "instrument_wait_s")),
    Check("uart_receive", "UART receive path (before the enable)",
          "Bytes are lost or corrupted on the way in: check the RS-485/TTL receiver, the RX "
          "line's solder joints and termination, U1RX (RF2) and the crystal's frequency.",
          ("uart_rx_led2_before_enable",)),
    Check("chip_select_id", "Chip select and ID assignment",
          "The board ignores its chip select or takes an ID without it: check CN5 (RB3) and "
          "its pull-down, the TX enable INT1 (RD0), and the UART's TX driver.",
          ("id_reply_after_assignment", "id_changed_without_chip_select")),
    Check("firmware_version", "Firmware version",
          "Wrong firmware image: re-flash the released dsPID 1.0.0 hex (make -C firmware "
          "xc16, docs/xc16.md) and run the board again.",
          ("firmware_version_code",)),
    Check("led1_blink", "LED1 blink (timebase)",
          "LED1 does not blink 200 ms on / 800 ms off: check the LED (polarity, dead), its "
          "resistor, RE3; a wrong period: the crystal (7.3728 MHz) and the PLL setting.",
          ("led1_period_ms", "led1_on_ms")),
    Check("uart_error_path", "UART error path (LED2, status)",
          "A corrupt packet is not reported: check LED2 (RE4) and its resistor; a status that "
          "does not clear: the firmware image.",
          ("uart_error_status", "uart_error_led2", "uart_error_cleared_status",
           "uart_error_led2_after_clear")),
    Check("motor_direction", "Motor direction",
          "The wheel turns backwards on a forward setpoint: the motor's leads are swapped at "
          "the H-bridge output connector; swap them (or the cable).",
          ("motor_direction",)),
    Check("encoder_scale", "Encoder direction and count scale",
          "Encoder counts wrong: negative = channels A and B swapped at the encoder "
          "connector; zero or too few = a channel open (QEA RB4 / QEB RB5, the pull-ups, the "
          "connector); a wrong scale: the encoder's type (300 cpr).",
          ("encoder_counts_per_mm",)),
    Check("heartbeat_watchdog", "Heartbeat watchdog",
          "The motor does not stop without the heartbeat, or does not restart: check the "
          "heartbeat input INT0 (RE8), its series resistor, and the H-bridge enable (RE2).",
          ("heartbeat_lost_status", "heartbeat_lost_current_ma", "heartbeat_recovered_speed")),
    Check("current_offset", "Current-sense offset at zero duty",
          "The current sense reads current at rest: check the sense amplifier's offset, its "
          "supply, AN1 (RB1) and the 4.096 V reference.",
          ("current_offset_ma",)),
    Check("current_gain", "Current-sense gain under load",
          "The current sense's gain is wrong: check the sense resistor (2.65 kOhm) on the "
          "bridge's SENSE output, the amplifier's gain resistors and the 4.096 V reference.",
          ("current_gain", "instrument_wait_s")),
    Check("step_response", "Speed-loop step response (Photo 2)",
          "The speed loop does not follow the Photo 2 step: check the motor and gearbox "
          "(friction, a tight coupling), the encoder, and the gains of the firmware image.",
          STEP_FIGURES),
    Check("overload_trip", "Overload trip",
          "The overload guard does not open the bridge: check the current sense (gain), the "
          "H-bridge enable (RE2) and the bridge's thermal flag.",
          ("overload_status", "overload_trip_ms", "overload_bridge_off_current_ma",
           "instrument_wait_s")),
)
CHECK_BY_ID = {c.id: c for c in CHECKS}
CHECK_BY_TITLE = {c.title: c for c in CHECKS}

BringupResult = DiagResultEnum("BringupResult",
                               {c.id.upper(): f"bringup_{c.id}_failed" for c in CHECKS})


class LimitsError(ValueError):
    """A limits file the procedure cannot use; the message names the file and the fix."""


def load_limits(bringup: str | Path = LIMITS_TOPIC,
                step: str | Path = STEP_TOPIC) -> dict[str, Limit]:
    """The limits of every measurement of the procedure, checked: each phase's names must be
    in its file. FixtureError (a ValueError) or LimitsError say where and what to write."""
    from hil import fixtures

    paths = {}
    for topic, which in ((bringup, "bringup"), (step, "step")):
        path, missing = fixtures.find("limits", topic)
        if missing:
            raise LimitsError(missing)
        paths[which] = path
    sets: dict[str, LimitSet] = {k: load_limit_file(p) for k, p in paths.items()}
    out: dict[str, Limit] = {}
    for check in CHECKS:
        which = "step" if check.id == "step_response" else "bringup"
        for name in check.measurements:
            if name not in sets[which]:
                raise LimitsError(
                    f"{paths[which]}: no [{name}] (phase {check.id!r} measures it); add a "
                    f"table [{name}] with unit, low/high and why")
            out[name] = sets[which][name]
    if "settling_band" in sets["step"]:  # the step analysis' band (hil/scenario.py)
        out["settling_band"] = sets["step"]["settling_band"]
    return out


def _unit(unit: str) -> htf_units.UnitDescriptor:
    if not unit:
        return htf_units.NONE
    try:
        return htf_units.Unit(unit)
    except (KeyError, ValueError):
        return htf_units.UnitDescriptor(unit, None, unit)


def _measurement(limit: Limit) -> htf.Measurement:
    # OpenHTF formats a docstring with %-style arguments: a literal % is written %%.
    doc = limit.why.replace("%", "%%") if "{" not in limit.why else limit.why
    m = htf.Measurement(limit.name).with_units(_unit(limit.unit)).doc(doc)
    if limit.low is not None or limit.high is not None:
        m = m.in_range(minimum=limit.low, maximum=limit.high)
    return m


# ------------------------------------------------------------------ the phases' bodies


class Phase:
    """What a phase body gets: the test, the board, the operator, the instruments."""

    def __init__(self, check: Check, limits: dict[str, Limit], test: Any, target: TargetPlug,
                 operator: OperatorPlug, instruments: InstrumentsPlug) -> None:
        self.check = check
        self.limits = limits
        self.test = test
        self.target = target
        self.operator = operator
        self.instruments = instruments
        self.views: list[MeasurementView] = []

    @property
    def rig(self) -> Rig:
        if self.target.rig is None:
            return self.target.open()
        return self.target.rig

    @property
    def mc(self):
        return self.rig.mcs[0]

    def version(self) -> str:
        """`R`, waited for VERSION_TIMEOUT_MS."""
        return self.mc.ask(cmds.ReadVersion(), timeout_ms=VERSION_TIMEOUT_MS).version

    def measure(self, name: str, value: float | int | None) -> None:
        """Set a measurement (a NaN or None stays unset: the phase fails) and show it."""
        limit = self.limits[name]
        ok = value is not None and not (isinstance(value, float) and math.isnan(value))
        if ok:
            self.test.measurements[name] = value
        self.views.append(MeasurementView(
            name, value if ok else None, limit.unit, limit.low, limit.high,
            ("PASS" if limit.check(float(value)) else "FAIL") if ok else "UNSET"))  # type: ignore[arg-type]

    def run_ms(self, ms: int) -> None:
        self.rig.run_ms(ms)


def _power_up(p: Phase) -> None:
    with p.instruments.shared() as waited:
        p.measure("instrument_wait_s", round(waited, 3))
        rig = p.rig  # powers the board up (the target opens, the firmware boots)
        rig.run_ms(20)
        volts, ma = p.instruments.supply()
    p.measure("supply_voltage", round(volts, 3))
    p.measure("supply_current_idle", round(ma, 1))
    p.measure("led1_lit_waiting", p.instruments.led(pins.LED1))


def _uart_receive(p: Phase) -> None:
    packet = cmds.ReadVersion().packet(FOREIGN_ID).encode()
    p.rig.send_raw(packet * 40)
    p.run_ms(10)
    p.measure("uart_rx_led2_before_enable", p.instruments.led(pins.LED2))


def _chip_select_id(p: Phase) -> None:
    rig, mc = p.rig, p.mc
    rig.assign_ids(ASSIGNED_ID, poll=False)
    try:
        answered = int(bool(p.version()))
    except AssertionError:  # NoReply
        answered = 0
    p.measure("id_reply_after_assignment", answered)
    if not answered:
        return
    # With the chip select low, an `I` to the board's ID must change nothing.
    mc.send(cmds.SetId(new_id="2"))
    p.run_ms(2)
    try:
        still = bool(p.version())
    except AssertionError:
        still = False
    p.measure("id_changed_without_chip_select", 0 if still else 1)


def parse_version(text: str) -> tuple[int, str]:
    """'dsPID 1.0.0 dsPIC30F4012' -> (10000, 'dsPIC30F4012'); (-1, '') if not that form."""
    parts = text.split()
    if len(parts) != 3 or parts[0] != "dsPID":
        return -1, ""
    nums = parts[1].split(".")
    if len(nums) != 3 or not all(n.isdigit() for n in nums):
        return -1, ""
    major, minor, patch = (int(n) for n in nums)
    return major * 10000 + minor * 100 + patch, parts[2]


def _firmware_version(p: Phase) -> None:
    text = p.version()
    code, chip = parse_version(text)
    p.target.context.facts["firmware_version"] = text
    p.test.test_record.metadata["firmware_version"] = text
    p.test.logger.info("firmware version %r (chip %s)", text, chip or "?")
    p.measure("firmware_version_code", code)


def _led1_blink(p: Phase) -> None:
    t0 = p.rig.now_ms
    p.run_ms(2100)
    edges = p.instruments.led_edges(pins.LED1, t0)
    rises = [t for t, level in edges if level == 1]
    periods = [b - a for a, b in zip(rises, rises[1:], strict=False)]
    on = [f - r for r in rises for f in [next((t for t, lv in edges if lv == 0 and t > r),
                                              math.nan)] if not math.isnan(f)]
    p.measure("led1_period_ms", round(sum(periods) / len(periods), 2) if periods else None)
    p.measure("led1_on_ms", round(sum(on) / len(on), 2) if on else None)


def _uart_error_path(p: Phase) -> None:
    good = cmds.ReadStatus().packet(ASSIGNED_ID).encode()
    bad = good[:-1] + bytes([(good[-1] + 1) & 0xFF])  # the checksum off by one
    p.rig.send_raw(bad)
    p.run_ms(10)
    p.measure("uart_error_led2", p.instruments.led(pins.LED2))
    p.measure("uart_error_status", p.mc.read_status())
    p.run_ms(2)
    p.measure("uart_error_cleared_status", p.mc.read_status())
    p.measure("uart_error_led2_after_clear", p.instruments.led(pins.LED2))


def _heartbeat_watchdog(p: Phase) -> None:
    rig, mc = p.rig, p.mc
    heartbeat = rig.heartbeat
    if heartbeat is None:
        raise NotImplementedError(f"{rig.target.description}: the harness does not drive "
                                  "this board's heartbeat")
    mc.set_speed(100)
    p.run_ms(300)
    heartbeat.stop()
    p.run_ms(20)
    p.measure("heartbeat_lost_current_ma", round(p.instruments.motor_current_ma(), 1))
    p.measure("heartbeat_lost_status", mc.read_status())
    heartbeat.resume()
    p.run_ms(5)
    mc.set_speed(100)
    p.run_ms(400)
    p.measure("heartbeat_recovered_speed", round(p.instruments.wheel_speed_mm_s(), 1))
    mc.halt()
    p.run_ms(200)
    mc.read_status()


def _motor_direction(p: Phase) -> None:
    mc = p.mc
    start = p.instruments.wheel_travel_mm()
    mc.set_speed(100)
    p.run_ms(150)
    moved = p.instruments.wheel_travel_mm() - start
    mc.halt()
    p.run_ms(300)
    p.measure("motor_direction", 0 if abs(moved) < 1.0 else (1 if moved > 0 else -1))
    p.test.logger.info("forward setpoint: the wheel moved %.1f mm", moved)


def _encoder_scale(p: Phase) -> None:
    mc = p.mc
    mc.set_speed(200)
    p.run_ms(400)
    mc.read_counts()
    start = p.instruments.wheel_travel_mm()
    p.run_ms(300)
    counts = mc.read_counts()
    travel = p.instruments.wheel_travel_mm() - start
    mc.halt()
    p.run_ms(300)
    mc.read_status()
    p.test.logger.info("%d counts over %.2f mm of the reference", counts, travel)
    p.measure("encoder_counts_per_mm", round(counts / travel, 3) if abs(travel) > 1 else None)


def _current_offset(p: Phase) -> None:
    # Zero duty for sure: without the heartbeat the firmware opens the bridge and sets 50 %
    # (after `H` alone the speed loop keeps a small drive against the wheel's creep).
    rig, mc = p.rig, p.mc
    mc.halt()
    p.run_ms(100)
    if rig.heartbeat is not None:
        rig.heartbeat.stop()
        p.run_ms(30)
    reads = []
    for _ in range(10):
        reads.append(mc.read_current())
        p.run_ms(5)
    if rig.heartbeat is not None:
        rig.heartbeat.resume()
        p.run_ms(5)
        mc.read_status()  # the -40 this latched
    p.measure("current_offset_ma", round(sum(reads) / len(reads), 1))


def _current_gain(p: Phase) -> None:
    mc, inst = p.mc, p.instruments
    with inst.shared() as waited:
        p.measure("instrument_wait_s", round(waited, 3))
        inst.set_load(GAIN_LOAD_OHMS)
        mc.set_speed(200)
        p.run_ms(500)
        board, probe = [], []
        for _ in range(20):
            board.append(mc.read_current())
            probe.append(abs(inst.motor_current_ma()))
            p.run_ms(8)
        mc.halt()
        p.run_ms(300)
        inst.set_load(None)
    mean_probe = sum(probe) / len(probe)
    p.test.logger.info("board %.0f mA, probe %.0f mA", sum(board) / len(board), mean_probe)
    gain = (sum(board) / len(board)) / mean_probe if mean_probe > 100 else None
    p.measure("current_gain", None if gain is None else round(gain, 4))


def _step_response(p: Phase) -> None:
    from hil.report import Limits
    from hil.scenario import Scenario, run_scenario

    rig = p.rig
    scenario = Scenario.load(STEP_SCENARIO)
    mine = [s for s in scenario.steps if s.get("mc", 1) == 1]
    one = replace(scenario, mcs=1, steps=mine)
    t0 = rig.now_ms
    rig.bus.polling = True
    try:
        record = run_scenario(one, rig, limits=Limits({STEP_TOPIC: _topic(p.limits)}))
    finally:
        rig.bus.polling = False
        p.mc.halt()
        p.instruments.set_load(None)
    got = {m.name: m.value for m in record.measurements}
    for name in STEP_FIGURES:
        value = got.get(name)
        p.measure(name, None if value is None else round(float(value), 3))
    with tempfile.TemporaryDirectory() as tmp:
        png = Path(tmp) / "step_response.png"
        plot_step(rig, png, t0, f"{p.operator.serial}: Photo 2 step, rise "
                  f"{got.get('rise_slope', math.nan):.0f} mm/s², fall "
                  f"{got.get('fall_slope', math.nan):.0f} mm/s²")
        p.test.attach("step_response.png", png.read_bytes(), mimetype="image/png")
    p.run_ms(300)
    p.mc.read_status()


def _topic(limits: dict[str, Limit]) -> LimitSet:
    return LimitSet(STEP_TOPIC, {k: v for k, v in limits.items()
                                 if k in STEP_FIGURES or k in ("settling_band",)})


def plot_step(rig: Rig, png: Path, t0: float, title: str) -> None:
    """The step as a PNG: setpoint, the wheel's true speed and the supervisor's `A` polls
    (what the figures are computed from) from t0 on. matplotlib's Figure API, not pyplot:
    slots plot from their own threads at once, and pyplot's figure list is global."""
    from matplotlib.figure import Figure

    tr = rig.trace
    assert tr is not None
    keep = [i for i, t in enumerate(tr.t_ms) if t >= t0]
    fig = Figure(figsize=(8, 3.4))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([tr.t_ms[i] for i in keep], [tr.setpoint[0][i] for i in keep], color="0.4",
            ls="--", lw=1, label="setpoint (W)")
    ax.plot([tr.t_ms[i] for i in keep], [tr.speed[0][i] for i in keep], color="tab:green",
            lw=0.8, label="wheel (reference)")
    polls = [q for q in rig.mcs[0].polls if q.t_ns / 1e6 >= t0]
    ax.plot([q.t_ns / 1e6 for q in polls], [q.speed for q in polls], ".", color="tab:blue",
            ms=3, label="measured (A poll)")
    ax.set_xlabel("rig time, ms")
    ax.set_ylabel("speed, mm/s")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.9, bottom=0.15)
    fig.savefig(png, dpi=90)


def _overload_trip(p: Phase) -> None:
    mc, inst = p.mc, p.instruments
    with inst.shared() as waited:
        p.measure("instrument_wait_s", round(waited, 3))
        inst.set_load(OVERLOAD_LOAD_OHMS)
        t0 = p.rig.now_ms
        mc.set_speed(OVERLOAD_SPEED)
        p.run_ms(1200)
        status = mc.read_status()
        off = inst.motor_current_ma()
        t, ma = inst.current_samples(t0)
        mc.set_speed(0)  # re-arms the guard and the bridge
        inst.set_load(None)
        p.run_ms(300)
    over = next((ti for ti, c in zip(t, ma, strict=True) if abs(c) > MC_CURRENT_LIMIT_MA), None)
    opened = (next((ti for ti, c in zip(t, ma, strict=True) if over is not None and ti > over
                    and abs(c) < 1.0), None))
    p.measure("overload_status", status)
    p.measure("overload_trip_ms", None if over is None or opened is None else opened - over)
    p.measure("overload_bridge_off_current_ma", round(off, 1))


BODIES: dict[str, Callable[[Phase], None]] = {
    "power_up": _power_up,
    "uart_receive": _uart_receive,
    "chip_select_id": _chip_select_id,
    "firmware_version": _firmware_version,
    "led1_blink": _led1_blink,
    "uart_error_path": _uart_error_path,
    "motor_direction": _motor_direction,
    "encoder_scale": _encoder_scale,
    "heartbeat_watchdog": _heartbeat_watchdog,
    "current_offset": _current_offset,
    "current_gain": _current_gain,
    "step_response": _step_response,
    "overload_trip": _overload_trip,
}


# ------------------------------------------------------------------ OpenHTF phases


def failure_text(check: Check, record: PhaseRecord) -> str:
    """The operator's line for a failed phase: what failed, then what to check."""
    bad = []
    for name, m in record.measurements.items():
        outcome = m.outcome.name if m.outcome is not None else "UNSET"
        if outcome != "PASS":
            value = m.measured_value.value if m.measured_value.is_value_set else "not measured"
            bad.append(f"{name} = {value}")
    what = ", ".join(bad) if bad else "the phase did not complete"
    return f"{check.title} failed ({what}). {check.failure}"


def diagnose(check_id: str, record: PhaseRecord) -> htf.Diagnosis | None:
    """The diagnosis of a phase whose measurements did not all pass: what to check."""
    failed = any((m.outcome is None or m.outcome.name != "PASS")
                 for m in record.measurements.values())
    if not failed:
        return None
    check = CHECK_BY_ID[check_id]
    return htf.Diagnosis(BringupResult[check_id.upper()], failure_text(check, record),
                         is_failure=True)


def _diagnoser(check: Check) -> htf.PhaseDiagnoser:
    # A partial of a module function: the test record (which keeps its diagnosers) pickles.
    return htf.PhaseDiagnoser(BringupResult, name=f"{check.id}_diagnosis",
                              run_func=functools.partial(diagnose, check.id))


def make_phase(check: Check, limits: dict[str, Limit],
               timeout_s: float = PHASE_TIMEOUT_S) -> PhaseDescriptor:
    """The OpenHTF phase of one check, its measurements declared from the limits."""
    body = BODIES[check.id]

    def phase(test: Any, target: TargetPlug, operator: OperatorPlug,
              instruments: InstrumentsPlug) -> None:
        operator.phase(check.id, check.title)
        p = Phase(check, limits, test, target, operator, instruments)
        target.context.busy = True
        try:
            body(p)
        except ThreadTerminationError:
            # OpenHTF gave up on this phase (its timeout) and stopped its thread: the
            # record says so already, nothing is left to report from here.
            return
        finally:
            target.context.busy = False
            operator.measured(p.views)
        failed = [v for v in p.views if v.outcome != "PASS"]
        if failed:
            operator.prompt(f"{check.title}: FAIL ({', '.join(v.name for v in failed)}). "
                            f"{check.failure}")

    phase.__name__ = check.id
    phase.__doc__ = check.title
    desc = htf.PhaseOptions(name=check.title, timeout_s=timeout_s)(phase)
    desc = htf.measures(*(_measurement(limits[n]) for n in check.measurements))(desc)
    desc = htf.plug(target=TargetPlug, operator=OperatorPlug, instruments=InstrumentsPlug)(desc)
    return htf.diagnose(_diagnoser(check))(desc)


def build_phases(limits: dict[str, Limit] | None = None, *,
                 timeout_s: float = PHASE_TIMEOUT_S) -> list[PhaseDescriptor]:
    """Every phase of the procedure, in order."""
    limits = limits if limits is not None else load_limits()
    return [make_phase(c, limits, timeout_s) for c in CHECKS]
