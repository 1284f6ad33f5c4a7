"""Targets the rig runs against, selected by name or by a pyserial URL.

    make_target("sim")                      the simulator: a bench on the engine (sim.py)
    make_target("sim", bench="motor_bus")   a bench file (fixtures/benches/)
    make_target("pty-sim")                  the simulator in real time behind a pty
    make_target("/dev/ttyUSB0")             a real board (any pyserial URL or device path)
    make_target("socket://127.0.0.1:5000")
    make_target("serial:loop://")           the explicit form
    make_target("zenoh://bench-1")          a rig of the farm (hil/farm, docs/farm.md)

Other packages add targets through the `hil.targets` entry-point group (name -> factory
taking the spec's argument and keyword options), as python-can's interfaces do.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from importlib.metadata import entry_points
from importlib.util import find_spec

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
    "check_port",
    "check_target",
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


def _zenoh(arg: str, **opts) -> Target:
    from hil.farm.client import target_factory

    return target_factory(arg, **opts)


_zenoh.url_scheme = True  # type: ignore[attr-defined]  # "zenoh://RIG" is this target's


_BUILTIN: dict[str, Callable[..., Target]] = {"sim": _sim, "pty-sim": _pty_sim, "serial": _serial,
                                              "zenoh": _zenoh}


def _own_url(reg: dict[str, Callable[..., Target]], name: str, arg: str) -> bool:
    """True when "name:arg" is for target `name`: "name:arg", or "name://..." of a target
    whose URLs are its own (url_scheme), not a pyserial URL."""
    return name in reg and (not arg.startswith("//") or getattr(reg[name], "url_scheme", False))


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
    if sep and _own_url(reg, name, arg):
        return reg[name](arg, **opts)
    if "://" in spec or spec.startswith("/") or spec.upper().startswith("COM"):
        return reg["serial"](spec, **opts)
    raise ValueError(
        f"unknown target {spec!r}: use one of {', '.join(sorted(reg))}, a pyserial URL "
        "(socket://127.0.0.1:PORT, loop://) or a device path (/dev/ttyUSB0)"
    )


_URL_FORMS = "a pyserial URL (socket://127.0.0.1:PORT, loop://) or a device path (/dev/ttyUSB0)"


def check_target(spec: str, names: Iterable[str] | None = None) -> None:
    """ValueError saying what is wrong and how to fix it, unless `spec` names a target that
    make_target can build: one of `names` (default: every known target), "serial:PORT", a
    pyserial URL with a known scheme (and a TCP port 1..65535 for socket://), or a device path
    that exists. Opens nothing, so it is cheap enough to run before any work starts."""
    reg = _registry()
    allowed = sorted(reg if names is None else names)
    shown = [n for n in allowed if n != "serial"] + ["serial:PORT"]
    listing = f"use one of {', '.join(shown)}, {_URL_FORMS}"
    if spec == "serial":
        raise ValueError(f"target 'serial' needs a port: serial:/dev/ttyUSB0 or {_URL_FORMS}")
    if spec in reg:
        if spec not in allowed:
            raise ValueError(f"target {spec!r} is not supported here: {listing}")
        return
    name, sep, arg = spec.partition(":")
    if sep and _own_url(reg, name, arg):
        if name != "serial":
            if name not in allowed:
                raise ValueError(f"target {spec!r} is not supported here: {listing}")
            return
        port = arg
    elif "://" in spec or spec.startswith("/") or spec.upper().startswith("COM"):
        port = spec
    else:
        raise ValueError(f"unknown target {spec!r}: {listing}")
    check_port(port, f"target {spec!r}")


def check_port(port: str, what: str | None = None) -> None:
    """ValueError (naming `what`, by default the port) unless `port` is a pyserial URL with a
    known scheme (and a TCP port 1..65535 for socket:// and rfc2217://) or a device path that
    exists. Opens nothing."""
    what = what or repr(port)
    if not port:
        raise ValueError(f"{what} needs a port: serial:/dev/ttyUSB0 or {_URL_FORMS}")
    if "://" not in port:
        if port.startswith("/") and not os.path.exists(port):
            raise ValueError(
                f"{what}: serial device {port} does not exist; connect the board, or give "
                "its port (see `ls /dev/serial/by-id/`), e.g. /dev/ttyUSB0"
            )
        return
    scheme, _, rest = port.partition("://")
    if not scheme.isidentifier() or find_spec(f"serial.urlhandler.protocol_{scheme}") is None:
        raise ValueError(
            f"{what}: {scheme!r} is not a pyserial URL scheme; use e.g. "
            "socket://127.0.0.1:PORT, rfc2217://HOST:PORT or loop://"
        )
    if scheme in ("socket", "rfc2217"):
        host, colon, number = rest.split("?", 1)[0].rstrip("/").rpartition(":")
        if not colon or not host:
            raise ValueError(f"{what}: write {scheme}://HOST:PORT, e.g. {scheme}://127.0.0.1:5000")
        if not number.isdigit() or not 1 <= int(number) <= 65535:
            raise ValueError(
                f"{what}: {number!r} is not a TCP port number (1..65535); "
                f"write {scheme}://HOST:PORT, e.g. {scheme}://127.0.0.1:5000"
            )
