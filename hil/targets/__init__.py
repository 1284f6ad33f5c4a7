"""Targets the rig runs against, selected by name or by a pyserial URL.

    make_target("sim")                      the simulator: a bench on the engine (sim.py)
    make_target("sim", bench="motor_bus")   a bench file (fixtures/benches/)
    make_target("pty-sim")                  the simulator in real time behind a pty
    make_target("/dev/ttyUSB0")             a real board (any pyserial URL or device path)
    make_target("socket://127.0.0.1:5000")
    make_target("serial:loop://")           the explicit form

Other packages add targets through the `hil.targets` entry-point group (name -> factory
taking the spec's argument and keyword options), as python-can's interfaces do.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points

from hil.targets.base import (
    ALL_CAPABILITIES,
    AnalogLevel,
    CapabilityMissing,
    DutyChange,
    EncoderMotion,
    IrqHold,
    PinLevel,
    StepInputs,
    StepOutputs,
    Target,
    TargetError,
    TargetNote,
    TxChunk,
    UartFault,
    WireBytes,
)

__all__ = [
    "ALL_CAPABILITIES",
    "AnalogLevel",
    "CapabilityMissing",
    "DutyChange",
    "EncoderMotion",
    "IrqHold",
    "PinLevel",
    "StepInputs",
    "StepOutputs",
    "Target",
    "TargetError",
    "TargetNote",
    "TxChunk",
    "UartFault",
    "WireBytes",
    "make_target",
    "target_names",
]


def _sim(arg: str, **opts) -> Target:
    from hil.targets.sim import SimTarget

    return SimTarget(**opts)


def _pty_sim(arg: str, **opts) -> Target:
    from hil.targets.pty_sim import PtySimTarget

    opts.pop("mcs", None)
    return PtySimTarget(**opts)


def _serial(arg: str, **opts) -> Target:
    from hil.targets.serial_board import SerialBoardTarget

    if not arg:
        raise ValueError("the serial target needs a port: serial:/dev/ttyUSB0 or a pyserial URL")
    return SerialBoardTarget(arg, **opts)


_BUILTIN: dict[str, Callable[..., Target]] = {"sim": _sim, "pty-sim": _pty_sim, "serial": _serial}


def _registry() -> dict[str, Callable[..., Target]]:
    reg = dict(_BUILTIN)
    for ep in entry_points(group="hil.targets"):
        reg.setdefault(ep.name, ep.load())
    return reg


def target_names() -> list[str]:
    """Names of every known target kind."""
    return sorted(_registry())


def make_target(spec: str, **opts) -> Target:
    """A target (not yet open) from a name, "name:arg", a URL or a device path."""
    reg = _registry()
    if spec in reg:
        return reg[spec]("", **opts)
    name, sep, arg = spec.partition(":")
    if sep and name in reg and not arg.startswith("//"):
        return reg[name](arg, **opts)
    if "://" in spec or spec.startswith("/") or spec.upper().startswith("COM"):
        return reg["serial"](spec, **opts)
    raise ValueError(
        f"unknown target {spec!r}: use one of {', '.join(sorted(reg))}, a pyserial URL "
        "(socket://127.0.0.1:PORT, loop://) or a device path (/dev/ttyUSB0)"
    )
