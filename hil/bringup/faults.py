"""Faulty boards on the simulator: what a factory sees, as options of the simulated board.

Each fault is a property of the bench the slot's simulated board runs on (hil/engine/bench.py,
docs/engine.md "Board faults"), acted on by the engine in C from power-on, except the dead LED,
which is the LED itself: the firmware drives its pin as on a good board and the station's
light sensor (hil/bringup/plugs.py) sees nothing. `hil bringup run --fault SLOT:NAME`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from hil.engine.bench import Bench

#: the firmware a board flashed with an older image runs (firmware/dspid/rules.mk)
OLD_FIRMWARE = "dspid_v0_9"
#: the faulty receiver's loss rate: 5 % of the bytes (seeded)
RX_DROP_PPM = 50_000
#: the current sense's gain on a board with a wrong shunt-amplifier resistor
SENSE_GAIN_LOW = 0.8


@dataclass(frozen=True)
class BoardFault:
    """One way a board can be faulty, and the phase of the procedure that must catch it."""

    name: str
    doc: str
    caught_by: str  # the procedure's phase name (hil/bringup/procedure.py)


FAULTS: dict[str, BoardFault] = {f.name: f for f in (
    BoardFault("encoder_swapped", "encoder channels A and B swapped (the firmware counts "
               "backwards)", "encoder_scale"),
    BoardFault("encoder_missing", "encoder channel A open (no edge reaches QEA/IC2)",
               "encoder_scale"),
    BoardFault("motor_reversed", "motor leads swapped (a forward duty turns it backwards)",
               "motor_direction"),
    BoardFault("current_gain_low", "current-sense gain 20 % low (shunt amplifier resistor)",
               "current_gain"),
    BoardFault("dead_led", "LED1 dead (the pin toggles, nothing lights)", "power_up"),
    BoardFault("uart_drops", "UART receiver losing 5 % of the bytes (bad RX joint, noise)",
               "uart_receive"),
    BoardFault("wrong_firmware", "flashed with an older image (dsPID 0.9.0)",
               "firmware_version"),
)}


def check_fault(name: str) -> BoardFault:
    """The fault of that name; ValueError listing the known ones otherwise."""
    try:
        return FAULTS[name]
    except KeyError:
        raise ValueError(f"unknown fault {name!r}; faults: {', '.join(FAULTS)}") from None


def board_bench(fault: str | None, *, plant: str = "bench", seed: int = 1,
                jitter_ns: int = 0) -> Bench:
    """The bench of one slot's simulated board: one dsPID on the supervisor bus, the
    heartbeat (with `jitter_ns` of seeded jitter) and the Photo 1 bench plant, with `fault`
    (None: a good board) built in."""
    bench = Bench.motor_controllers(1, plant=plant, load_ohms=math.nan, jitter_ns=jitter_ns,
                                    seed=seed)
    bench = replace(bench, name=f"dsPID board, {fault or 'good'}")
    if fault is None or fault == "dead_led":
        return bench
    check_fault(fault)
    (plant_spec,) = bench.plants
    if fault == "encoder_swapped":
        plant_spec = replace(plant_spec, encoder="swapped")
    elif fault == "encoder_missing":
        plant_spec = replace(plant_spec, encoder="lost_a")
    elif fault == "motor_reversed":
        plant_spec = replace(plant_spec, motor_leads="reversed")
    elif fault == "current_gain_low":
        plant_spec = replace(plant_spec, sense_gain=SENSE_GAIN_LOW)
    elif fault == "uart_drops":
        (bus,) = bench.buses
        slaves = tuple(replace(s, rx_drop_ppm=RX_DROP_PPM, rx_drop_seed=seed)
                       for s in bus.slaves)
        return replace(bench, buses=(replace(bus, slaves=slaves),))
    elif fault == "wrong_firmware":
        return replace(bench, nodes=tuple(replace(n, firmware=OLD_FIRMWARE)
                                          for n in bench.nodes))
    return replace(bench, plants=(plant_spec,))
