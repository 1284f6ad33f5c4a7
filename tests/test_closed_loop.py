"""Closed-loop tests of the simulated dsPID: two controllers on one bus, the bench plant.

The firmware runs on the virtual dsPIC30F in 1 ms lock-step with the harness' plant,
heartbeat and supervisor bus (--hil-target sim). Each test asserts measured behaviour against
fixtures/limits/*.toml.
"""

from __future__ import annotations

import pytest

from hil.emulators.supervisor_bus import CHIP_SELECT_PIN, STARTUP_ID
from hil.emulators.supervisor_bus import TX_ENABLE_PIN as TX_ENABLE
from hil.report import Limits
from hil.scenario import Scenario, run_scenario
from hil.targets.base import NS_PER_MS
from hil.targets.motor_controller import NoReply
from protocol.catalog import default as catalog
from protocol.nodes import mc as cmds

STATUS = {s.name: s.code for s in catalog().statuses}
NEUTRAL = 0.5

pytestmark = pytest.mark.needs("plant", "pins", "pwm", "virtual_time")


# ------------------------------------------------------------------ IDs and the shared wire


@pytest.mark.rig(assign_ids=None)
@pytest.mark.needs(mcs=2)
def test_ids_are_assigned_through_each_controllers_chip_select(rig, mc1, mc2):
    assert (mc1.id, mc2.id) == ("9", "9")
    rig.assign_ids("12")
    assert mc1.read_status() == 0
    assert mc2.read_status() == 0
    assert (mc1.var("id"), mc2.var("id")) == (ord("1"), ord("2"))


@pytest.mark.rig(assign_ids=None, poll=False)
@pytest.mark.needs(mcs=2)
def test_i_under_one_chip_select_renames_only_that_controller(rig, mc1, mc2):
    rig.bus.set_pin(rig.now_ns, 0, CHIP_SELECT_PIN, 1)
    rig.run_ms(2)
    mc1.assign_id("1")
    assert (mc1.var("id"), mc2.var("id")) == (ord("1"), STARTUP_ID)


@pytest.mark.needs(mcs=2)
def test_i_without_chip_select_is_ignored(rig, mc1):
    mc1.assign_id("5")
    assert mc1.var("id") == ord("1")


@pytest.mark.needs(mcs=2)
def test_broadcast_setpoint_reaches_both_controllers(rig, mc1, mc2, limits):
    rig.broadcast(cmds.SetSpeed(speed=200))
    assert (mc1.var("speed_ref"), mc2.var("speed_ref")) == (200, 200)
    rig.run_ms(1200)
    tol = limits["closed_loop"]["speed_error"]
    for mc in (mc1, mc2):
        speeds = [p.speed for p in mc.polls[-20:]]
        assert tol.check(sum(speeds) / len(speeds) - 200)


@pytest.mark.needs(mcs=2)
def test_only_one_tx_driver_is_ever_on_the_return_wire(rig, mc1, mc2):
    rig.broadcast(cmds.SetSpeed(speed=150))
    rig.run_ms(300)
    for mc in (mc1, mc2):
        mc.read_all()
    assert len(mc1.polls) > 20 and len(mc2.polls) > 20
    assert rig.bus.contentions == []
    assert rig.bus.rx_errors == []


@pytest.mark.rig(poll=False)
@pytest.mark.needs(mcs=2)
def test_raising_both_tx_enables_is_flagged_as_contention(rig):
    for i in (0, 1):
        rig.bus.set_pin(rig.now_ns, i, TX_ENABLE, 1)
    rig.run_ms(2)
    assert rig.bus.contentions
    assert rig.bus.contentions[0][1] == (0, 1)


# ------------------------------------------------------------------ odometry


def _read_out(rig, mc) -> int:
    """Stop the poll, read the accumulator with P; the encoder's count at that read."""
    rig.bus.polling = False
    rig.run_ms(20)  # a poll in flight finishes
    tr = rig.bus.submit(cmds.ReadCounts().packet(mc.id), mc=mc.index, reply=True)
    rig.run_until(lambda: tr.done, timeout_ms=50)
    assert tr.reply_packet is not None, tr.error
    # The firmware hands out what its heartbeat sampled: the QEI position at the end of the
    # window before the one in which the request's last byte arrived.
    return mc.plant.encoder.out_after(tr.end_ns // NS_PER_MS - 1)


def test_every_count_read_adds_up_to_the_encoder_travel(rig, mc, plant, limits):
    rig.set_speed(mc, 250)
    rig.run_ms(700)
    mc.read_counts()  # a P between the polls resets the accumulator too
    rig.run_ms(500)
    rig.set_speed(mc, -150)
    rig.run_ms(800)
    travelled = _read_out(rig, mc)
    assert abs(travelled) > 10_000
    tol = limits["closed_loop"]["odometry_error"]
    assert tol.check(mc.line.counts_total - travelled), (mc.line.counts_total, travelled)


def test_an_encoder_glitch_shows_up_in_the_odometry_exactly(rig, mc, plant, limits):
    rig.set_speed(mc, 100)
    rig.run_ms(300)
    plant.encoder.glitch(rig.window + 1, 37)
    rig.run_ms(300)
    travelled = _read_out(rig, mc)
    assert plant.encoder.counts_out - plant.encoder.counts_in == 37
    tol = limits["closed_loop"]["odometry_error"]
    assert tol.check(mc.line.counts_total - travelled)


# ------------------------------------------------------------------ the seed's Photo 2 step


@pytest.fixture(scope="module")
def photo2(request):
    """The Photo 2 scenario run once on a fresh rig: its record, by measurement name."""
    from hil.pytest_plugin import new_target
    from hil.targets.rig import Rig

    target = new_target(request.config)
    if not target.has("plant", "pins"):
        pytest.skip(f"target {target.description!r} lacks the plant")
    sc = Scenario.load("photo2_step")
    rig = Rig(target, plant=sc.plant)
    try:
        rig.start()
        record = run_scenario(sc, rig, limits=Limits.load())
    finally:
        rig.close()
    return {m.name: m for m in record.measurements}


@pytest.mark.parametrize(
    "figure",
    [
        "rise_slope",
        "rise_overshoot",
        "rise_settling_time",
        "rise_steady_state_error",
        "fall_slope",
        "fall_overshoot",
        "fall_settling_time",
        "fall_steady_state_error",
        "fall_to_rise_slope_ratio",
        "speed_error",
        "bus_contentions",
    ],
)
def test_photo2_step_figure_is_within_its_limits(photo2, figure):
    m = photo2[figure]
    assert m.passed, f"{figure} = {m.value:.4g} {m.unit}, limits {m.limit_text()}"


def test_photo2_rising_ramp_is_less_steep_than_the_falling_one(photo2):
    assert photo2["rise_slope"].value < photo2["fall_slope"].value


# ------------------------------------------------------------------ load step (Photo 1)


def test_load_step_is_rejected_by_the_speed_loop(rig_factory):
    sc = Scenario.load("load_step")
    rig = rig_factory(plant=sc.plant)
    record = run_scenario(sc, rig)
    failed = [f"{m.name}={m.value:.4g} ({m.limit_text()})" for m in record.measurements
              if not m.passed]
    assert not failed, failed
    assert rig.mcs[0].plant.plant.params.load_resistance_ohm == 4.0


# ------------------------------------------------------------------ stopping


def _pwm_neutral_after(rig, mc_index: int, t_ns: int) -> float | None:
    """ms from t_ns to the first neutral PWM duty of a controller, None if none."""
    for t, i, duty in rig.pwm_log:
        if i == mc_index and t >= t_ns and abs(duty - NEUTRAL) < 1e-6:
            return (t - t_ns) / NS_PER_MS
    return None


def test_h_halts_at_once_without_the_ramp(rig, mc, limits):
    rig.set_speed(mc, 300)
    rig.run_ms(900)
    tr = rig.bus.submit(cmds.Halt().packet(mc.id))
    rig.run_until(lambda: tr.done, timeout_ms=50)
    rig.run_ms(3)
    latency = _pwm_neutral_after(rig, mc.index, tr.end_ns)
    assert latency is not None
    assert limits["closed_loop"]["halt_latency"].check(latency), latency
    assert (mc.var("speed_ref"), mc.var("ramp_ref")) == (0, 0)


def test_w_0_ramps_down_instead(rig, mc, limits):
    rig.set_speed(mc, 300)
    rig.run_ms(900)
    tr = rig.bus.submit(cmds.SetSpeed(speed=0).packet(mc.id))
    rig.run_until(lambda: tr.done, timeout_ms=50)
    rig.run_ms(400)
    latency = _pwm_neutral_after(rig, mc.index, tr.end_ns)
    assert latency is None or limits["closed_loop"]["ramp_stop_time"].check(latency)
    assert abs(mc.plant.speed_mm_s) < 20


# ------------------------------------------------------------------ gains


def _error_after_ramp(rig, mc, target: int) -> float:
    rig.set_speed(mc, target)
    rig.run_ms(300 + 150)  # the 1000 mm/s^2 ramp takes 250 ms from 50 mm/s; then 150 ms more
    return abs(mc.plant.speed_mm_s - target)


def test_a_gain_change_with_k_changes_the_step_response(rig_factory, limits):
    stock = rig_factory()
    stock.set_speed(stock.mcs[0], 50)
    stock.run_ms(800)
    stock_error = _error_after_ramp(stock, stock.mcs[0], 300)

    soft = rig_factory()
    m = soft.mcs[0]
    m.set_gains(0.05, 0.001, 0.0)  # a much softer loop than the firmware's default
    assert (m.var("kp"), m.var("ki"), m.var("kd")) == (round(0.05 * 32768), 33, 0)
    soft.set_speed(m, 50)
    soft.run_ms(800)
    soft_error = _error_after_ramp(soft, m, 300)
    assert limits["closed_loop"]["gain_effect"].check(soft_error - stock_error), (
        stock_error, soft_error)


# ------------------------------------------------------------------ heartbeat


def test_heartbeat_loss_stops_the_motor_and_sets_minus_40(rig, mc, limits):
    rig.set_speed(mc, 300)
    rig.run_ms(900)
    last_beat = rig.now_ns
    rig.heartbeat.stop()
    rig.run_ms(20)
    off = [t for t, i, pin, lv in rig.pin_log if i == mc.index and pin == "hbridge" and lv == 0
           and t >= last_beat]
    assert off, "the H-bridge was not switched off"
    assert limits["closed_loop"]["heartbeat_loss_stop"].check((off[0] - last_beat) / NS_PER_MS)
    rig.run_ms(1500)
    assert abs(mc.plant.speed_mm_s) < 5.0
    assert mc.read_status() == STATUS["heartbeat_lost"]


def test_motor_runs_again_when_heartbeats_resume(rig, mc, limits):
    rig.set_speed(mc, 200)
    rig.run_ms(600)
    rig.heartbeat.stop()
    rig.run_ms(50)
    rig.heartbeat.resume()
    mc.set_speed(200)
    rig.run_ms(1500)
    assert limits["closed_loop"]["speed_error"].check(mc.plant.speed_mm_s - 200)


def test_a_request_to_an_unassigned_id_gets_no_reply(rig, mc):
    tr = rig.bus.submit(cmds.ReadStatus().packet("7"), mc=mc.index, reply=True)
    rig.run_until(lambda: tr.done, timeout_ms=50)
    assert tr.reply_packet is None
    assert "no reply" in tr.error


def test_asking_under_a_wrong_id_raises_no_reply(rig, mc):
    mc.line.id = ord("7")
    with pytest.raises(NoReply, match="did not answer"):
        mc.read_status()


# ------------------------------------------------------------------ determinism and faults


def _traffic_of_a_short_run(rig_factory) -> list[tuple[int, str, str]]:
    rig = rig_factory()
    rig.set_speed(rig.mcs[0], 180)
    rig.run_ms(300)
    return [(r.t_ns, r.direction, r.text) for r in rig.bus.log]


def test_two_runs_with_the_same_inputs_give_the_same_bytes_at_the_same_times(rig_factory):
    first = _traffic_of_a_short_run(rig_factory)
    second = _traffic_of_a_short_run(rig_factory)
    assert len(first) > 50
    assert first == second


def test_speed_loop_holds_with_a_jittery_heartbeat(rig_factory, limits):
    from hil.emulators.heartbeat import Heartbeat

    rig = rig_factory(heartbeat=Heartbeat(jitter_ns=200_000, seed=5))
    mc = rig.mcs[0]
    rig.set_speed(mc, 200)
    rig.run_ms(1200)
    speeds = [p.speed for p in mc.polls[-20:]]
    assert limits["closed_loop"]["speed_error"].check(sum(speeds) / len(speeds) - 200)
    assert mc.var("status") == 0


def test_lost_encoder_channel_a_reads_zero_speed_while_the_wheel_turns(rig, mc, plant):
    rig.set_speed(mc, 150)
    rig.run_ms(800)
    plant.encoder.lose_channel("A", rig.window + 1)
    rig.run_ms(100)
    # No A edge reaches IC2 and the QEI nets zero: the supervisor is blind to the motion.
    assert all(p.speed == 0 and p.counts == 0 for p in mc.polls[-5:])
    assert plant.speed_mm_s > 100


# ------------------------------------------------------------------ faults at the UART model


@pytest.mark.needs("uart_faults")
def test_a_framing_error_at_the_uart_model_is_latched_as_minus_3(rig, mc):
    rig.bus.polling = False
    rig.run_ms(20)
    rig.inject_uart(mc.index, b"\x55", ("framing",))
    rig.run_ms(3)
    assert mc.read_status() == STATUS["framing"]
    assert mc.read_status() == 0


@pytest.mark.needs("uart_faults", "irq_hold")
def test_bytes_arriving_while_the_rx_interrupt_is_held_off_overrun_the_fifo(rig, mc):
    rig.bus.polling = False
    rig.run_ms(20)
    t0 = rig.now_ns
    rig.hold_irq(mc.index, "U1RX", t0, t0 + 3 * NS_PER_MS)
    # Eight bytes in 1.4 ms: the 4-deep FIFO is full after four, the fifth completes onto it.
    rig.inject_uart(mc.index, b"@" * 8, ("",) * 8)
    rig.run_ms(4)
    assert mc.read_status() == STATUS["overrun"]
