"""Hardware-in-the-loop harness for the dsNavCon boards.

The library API (docs/user-guide.md, "Use the rig from Python") is what this package exports:

    from hil import Heartbeat, Rig, Scenario, make_target, run_scenario
    scenario = Scenario.load("photo2_step")              # fixtures/scenarios/photo2_step.toml
    target = make_target("sim", mcs=scenario.mcs)        # or "pty-sim", or a board's URL
    try:
        rig = Rig(target, plant=scenario.plant, heartbeat=Heartbeat()).start()  # opens it
        record = run_scenario(scenario, rig)              # measurements, limits, verdicts
    finally:
        target.close()

Everything else lives in the submodules and may change. The names are loaded on first use,
so `import hil` (and every `hil.*` import) stays cheap.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from hil.capture.recorder import Recorder
    from hil.emulators.heartbeat import Heartbeat
    from hil.report import Limit, Limits, Measurement, Record, render_table
    from hil.scenario import Scenario, ScenarioError, run_scenario
    from hil.targets import make_target, target_names
    from hil.targets.base import (
        ALL_CAPABILITIES,
        ANALOG,
        BENCH,
        DEBUG_VARS,
        IRQ_HOLD,
        MAIN_STALL,
        PIN_EVENTS,
        PINS,
        PLANT,
        PWM,
        SERIAL,
        UART_FAULTS,
        VIRTUAL_TIME,
        CapabilityMissing,
        Target,
        TargetError,
    )
    from hil.targets.motor_controller import MotorController, NoReply
    from hil.targets.rig import Rig, RigTimeout

# name -> the module that defines it
_EXPORTS = {
    **dict.fromkeys(("make_target", "target_names"), "hil.targets"),
    **dict.fromkeys(
        ("Target", "TargetError", "CapabilityMissing", "ALL_CAPABILITIES", "SERIAL", "PINS",
         "PIN_EVENTS", "PLANT", "DEBUG_VARS", "UART_FAULTS", "IRQ_HOLD", "MAIN_STALL", "ANALOG",
         "VIRTUAL_TIME", "PWM", "BENCH"),
        "hil.targets.base",
    ),
    **dict.fromkeys(("Rig", "RigTimeout"), "hil.targets.rig"),
    **dict.fromkeys(("MotorController", "NoReply"), "hil.targets.motor_controller"),
    **dict.fromkeys(("Scenario", "ScenarioError", "run_scenario"), "hil.scenario"),
    **dict.fromkeys(("Limit", "Limits", "Measurement", "Record", "render_table"), "hil.report"),
    "Recorder": "hil.capture.recorder",
    "Heartbeat": "hil.emulators.heartbeat",
}

__all__ = [
    "ALL_CAPABILITIES",
    "ANALOG",
    "BENCH",
    "CapabilityMissing",
    "DEBUG_VARS",
    "Heartbeat",
    "IRQ_HOLD",
    "Limit",
    "Limits",
    "MAIN_STALL",
    "Measurement",
    "MotorController",
    "NoReply",
    "PINS",
    "PIN_EVENTS",
    "PLANT",
    "PWM",
    "Record",
    "Recorder",
    "Rig",
    "RigTimeout",
    "SERIAL",
    "Scenario",
    "ScenarioError",
    "Target",
    "TargetError",
    "UART_FAULTS",
    "VIRTUAL_TIME",
    "make_target",
    "render_table",
    "run_scenario",
    "target_names",
]


def __getattr__(name: str) -> object:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'hil' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
