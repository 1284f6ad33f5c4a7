"""The farm's key space: everything a rig publishes lives under dsnavcon/farm/<rig>/.

    dsnavcon/farm/<rig>/alive            liveliness token of the serving process (presence)
    dsnavcon/farm/<rig>/info             queryable: description, capabilities, lock state
    dsnavcon/farm/<rig>/lock             queryable: acquire / renew / release / break
    dsnavcon/farm/<rig>/holder/<lock>    liveliness token of the lock's holder
    dsnavcon/farm/<rig>/step             queryable: StepInputs in, StepOutputs out
    dsnavcon/farm/<rig>/ctl/<op>         queryable: open, close, power, read_var, read_sfr,
                                         write, schedule, late, fault, run
    dsnavcon/farm/<rig>/tele/<stream>    publications: uart, pins, pwm, notes (sequenced)
"""

from __future__ import annotations

import re

ROOT = "dsnavcon/farm"
STREAMS = ("uart", "pins", "pwm", "notes")
CONTROL_OPS = ("open", "close", "power", "read_var", "read_sfr", "write", "schedule", "late",
               "fault", "run")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


def check_rig_name(name: str) -> str:
    """The name, or ValueError saying what a rig name may be."""
    if not _NAME.match(name):
        raise ValueError(
            f"rig name {name!r}: use 1 to 64 letters, digits, '.', '_' or '-' (starting with a "
            "letter or digit), e.g. bench-1; no '/', '*', '$' or spaces (they are zenoh key "
            "syntax)")
    return name


def rig(name: str) -> str:
    """The key prefix of one rig."""
    return f"{ROOT}/{name}"


def alive(name: str) -> str:
    """The serving process's liveliness token."""
    return f"{ROOT}/{name}/alive"


def info(name: str) -> str:
    """The rig's description queryable."""
    return f"{ROOT}/{name}/info"


def lock(name: str) -> str:
    """The rig's lock queryable."""
    return f"{ROOT}/{name}/lock"


def holder(name: str, lock_id: str) -> str:
    """The liveliness token of the holder of lock `lock_id`."""
    return f"{ROOT}/{name}/holder/{lock_id}"


def step(name: str) -> str:
    """The step queryable."""
    return f"{ROOT}/{name}/step"


def ctl(name: str, op: str) -> str:
    """One control queryable."""
    return f"{ROOT}/{name}/ctl/{op}"


def tele(name: str, stream: str) -> str:
    """One telemetry stream."""
    return f"{ROOT}/{name}/tele/{stream}"


def rig_of(key: str) -> str:
    """The rig name in any key of the farm."""
    parts = str(key).split("/")
    return parts[2] if len(parts) > 2 else ""
