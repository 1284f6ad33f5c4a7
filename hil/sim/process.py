"""One simulated MCU driven in lock-step: a one-node bench on the engine (hil/engine).

    with SimMcu.start("dspid") as mcu:          # build/host/nodes/dspid.so, or $HIL_BUILD
        mcu.set_pin("cs", 1)
        mcu.heartbeat_every(1_000_000)
        mcu.uart_send(b"@9R\\x01\\xd4")
        out = mcu.run_for(5_000_000)              # events of those 5 ms of virtual time
        mcu.read_var("status")

Inputs are queued and sent together with the next run, so a lock-step step is one write
and one read. If the MCU traps or hangs, or the engine process dies (a signal, a sanitizer
report), the next call raises SimCrashed with the status and the tail of stderr.
"""

from __future__ import annotations

from hil.engine.bench import TIMINGS, Bench
from hil.engine.process import (
    DEFAULT_TIMEOUT_S,
    SimCrashed,
    SimError,
    SimLinkError,
    SimTimeout,
    build_dir,
    built_firmwares,
    how_to_build,
    node_object,
)
from hil.engine.session import BenchSession, NodeHandle
from hil.sim.link import Event

__all__ = ["SimCrashed", "SimError", "SimLinkError", "SimMcu", "SimTimeout", "build_dir",
           "built_firmwares", "executable"]


def executable(name: str):
    """The node object of firmware `name` ("dspid" -> <build>/nodes/dspid.so)."""
    return node_object(name)


def _options(args: tuple[str, ...]) -> dict:
    """The classic sim options: --pin NAME=0|1, --fcy HZ, --timing timed|zero (and --seed N,
    ignored)."""
    presets: dict[str, int] = {}
    fcy = 0
    timing = ""
    it = iter(args)
    for a in it:
        if a == "--pin":
            name, sep, level = next(it, "").partition("=")
            if not sep or level not in ("0", "1"):
                raise SimError(f"--pin {name}{sep}{level}: write --pin NAME=0|1")
            presets[name] = int(level)
        elif a == "--fcy":
            fcy = int(next(it, "0"))
        elif a == "--timing":
            timing = next(it, "")
            if timing not in TIMINGS:
                raise SimError(f"--timing {timing}: write --timing {'|'.join(TIMINGS)}")
        elif a == "--seed":
            next(it, None)
        else:
            raise SimError(f"unknown option {a!r} (--pin NAME=0|1, --fcy HZ, "
                           "--timing timed|zero)")
    return {"presets": presets, "fcy_hz": fcy, "timing": timing}


class SimMcu(NodeHandle):
    """One MCU alone on a bench; the lock-step API of its node plus the bench's time."""

    def __init__(self, session: BenchSession) -> None:
        n = session.nodes[0]
        super().__init__(session, 0, n.name, n.firmware, n.info)
        self._events, self._pins, self._pending = n._events, n._pins, n._pending
        self.object_path = n.object_path
        session.nodes[0] = self

    @classmethod
    def start(cls, firmware: str = "dspid", *args: str, timeout_s: float = DEFAULT_TIMEOUT_S,
              on_torn: str = "raise") -> SimMcu:
        """Start `firmware` alone (options: --pin NAME=0|1, --fcy HZ, --timing timed|zero);
        on_torn as BenchSession.start's."""
        opts = _options(args)
        exe = executable(firmware)
        if not exe.exists():
            raise SimError(f"{exe} does not exist: {how_to_build()}")
        bench = Bench.single(firmware, presets=opts["presets"], fcy_hz=opts["fcy_hz"],
                             timing=opts["timing"])
        return cls(BenchSession.start(bench, timeout_s=timeout_s, on_torn=on_torn))

    @property
    def proc(self):
        """The engine's Popen."""
        return self.session.engine.proc

    @property
    def timeout_s(self) -> float:
        """How long a wait for the engine may take."""
        return self.session.engine.timeout_s

    @timeout_s.setter
    def timeout_s(self, value: float) -> None:
        self.session.engine.timeout_s = value

    def stderr_tail(self) -> str:
        """The last lines the engine wrote to stderr."""
        return self.session.engine.stderr_tail()

    def run_until(self, t_ns: int) -> list[Event]:
        """Run virtual time to t_ns (everything at or before it happens); its events."""
        out = self.session.run_until(t_ns, keep=False)
        return self.events_of(out)

    def run_for(self, dt_ns: int) -> list[Event]:
        """Run dt_ns more of virtual time."""
        return self.run_until(self.now_ns + dt_ns)

    def close(self) -> int:
        """QUIT and wait; the exit status (a trapped or hung MCU's status too)."""
        return self.session.close()

    def __enter__(self) -> SimMcu:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
