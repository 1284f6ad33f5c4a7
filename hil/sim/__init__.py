"""One simulated MCU in lock-step (a one-node bench on the engine) and the control-link v1
messages its node speaks (docs/vmcu.md, docs/engine.md)."""

from hil.sim.link import Hang, Hello, PinChange, PwmChange, Trap, UartTx
from hil.sim.process import (
    SimCrashed,
    SimError,
    SimLinkError,
    SimMcu,
    SimTimeout,
    build_dir,
    built_firmwares,
    executable,
)

__all__ = [
    "Hang",
    "Hello",
    "PinChange",
    "PwmChange",
    "SimCrashed",
    "SimError",
    "SimLinkError",
    "SimMcu",
    "SimTimeout",
    "Trap",
    "UartTx",
    "build_dir",
    "built_firmwares",
    "executable",
]
