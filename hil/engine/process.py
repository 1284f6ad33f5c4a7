"""The engine process and the one control-link client of the harness (docs/engine.md).

    eng = EngineProcess.spawn()
    mc1 = eng.add_node("mc1", "dspid")             # build/host/nodes/dspid.so
    eng.send(link.preset(mc1.index, "cs", 1))
    eng.start()
    out, sync = eng.run(5_000_000)                  # records of those 5 ms, then SYNC

Every wait has a timeout (SimTimeout); a process that dies raises SimCrashed with its exit
status and the tail of its stderr (SimKilled, a SimCrashed, when a signal sent from outside
ended it: SIGKILL, SIGTERM, ... rather than a fault of its own such as SIGSEGV or SIGABRT); a
rejected request raises SimLinkError. On Linux an engine started from the main thread gets
SIGKILL when its parent dies (PR_SET_PDEATHSIG), so a killed harness leaves no engine behind.
"""

from __future__ import annotations

import collections
import ctypes
import ctypes.util
import os
import select
import signal
import struct
import subprocess
import threading
import time
from pathlib import Path

from hil import locations
from hil.engine import link
from hil.engine.link import Decoder, NodeInfo, Outputs, Sync

DEFAULT_TIMEOUT_S = 30.0
# Poll briefly for an answer before sleeping in select() (env HIL_SIM_SPIN_US overrides):
# the engine answers a short run within microseconds, a pipe wake-up costs tens of them.
SPIN_S = float(os.environ.get("HIL_SIM_SPIN_US", "200")) * 1e-6
EXIT_CODES = {2: "usage", 3: "trap", 4: "hang"}
# Signals that end a process only when sent to it (a user, `kill`, a supervisor, the OOM
# killer): an engine ended by one was killed from outside, its firmware did not crash.
EXTERNAL_SIGNALS = frozenset({signal.SIGKILL, signal.SIGTERM, signal.SIGINT, signal.SIGHUP,
                              signal.SIGQUIT})
PR_SET_PDEATHSIG = 1


class SimError(RuntimeError):
    """Something went wrong with a simulated MCU or the engine."""


class SimLinkError(SimError):
    """The engine or a node rejected a request (unknown name, time in the past, ...)."""

    def __init__(self, code: int, text: str) -> None:
        super().__init__(f"vmcu rejected a request: {text} (error {code})")
        self.code = code
        self.text = text


class SimTimeout(SimError):
    """The engine did not answer in time (a firmware loop without Idle()?)."""


class SimCrashed(SimError):
    """A simulated MCU ended: the engine process crashed, or a node trapped or hung."""

    def __init__(self, status: int, stderr_tail: str, last=None, node: str = "") -> None:
        if status < 0:
            how = f"killed by signal {signal.Signals(-status).name}"
        else:
            how = f"exit status {status}" + (
                f" ({EXIT_CODES[status]})" if status in EXIT_CODES else ""
            )
        what = f": {last}" if last is not None else ""
        who = f"{node}: " if node else ""
        super().__init__(f"{who}vmcu process died, {how}{what}\n--- stderr tail ---\n"
                         f"{stderr_tail}")
        self.status = status
        self.stderr_tail = stderr_tail
        self.last = last
        self.node = node


class SimKilled(SimCrashed):
    """The engine process was killed by a signal from outside (not a firmware crash)."""

    def __init__(self, status: int, stderr_tail: str) -> None:
        SimError.__init__(self, f"the simulator process was killed by signal {-status} "
                          f"({signal.Signals(-status).name}) from outside: not a firmware "
                          f"crash\n--- stderr tail ---\n{stderr_tail}")
        self.status = status
        self.stderr_tail = stderr_tail
        self.last = None
        self.node = ""

    @property
    def signal(self) -> int:
        """The signal number."""
        return -self.status


def _libc_prctl():
    """libc's prctl (Linux), looked up once in the parent: a child after fork only calls it."""
    if not os.path.exists("/proc/self"):
        return None
    try:
        prctl = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong,
                      ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    return prctl


_PRCTL = _libc_prctl()


def die_with_parent(sig: int = signal.SIGKILL, parent: int | None = None) -> None:
    """In a child process: receive `sig` when the parent (the thread that forked it) dies;
    if it died already (parent pid no longer `parent`), receive it now. Linux only."""
    if _PRCTL is None:
        return
    _PRCTL(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    if parent is not None and os.getppid() != parent:
        os.kill(os.getpid(), sig)


def child_preexec():
    """A Popen preexec_fn tying the child to this process, or None where that is unsafe: off
    Linux, or from a thread other than the main one (PR_SET_PDEATHSIG follows the forking
    thread, so the child of a short-lived thread would be killed when that thread ends)."""
    if _PRCTL is None or threading.current_thread() is not threading.main_thread():
        return None
    parent = os.getpid()
    return lambda: die_with_parent(signal.SIGKILL, parent)


def build_dir() -> Path:
    """Where the engine and the node objects are: $HIL_BUILD (a relative path from the
    repository's root, or from the working folder when there is no checkout), else the
    checkout's build/host, else the programs an installed wheel carries (hil/_data/host)."""
    repo = locations.checkout()
    env = os.environ.get("HIL_BUILD")
    if env:
        p = Path(env)
        return p if p.is_absolute() else (repo or Path.cwd()) / p
    if repo is not None:
        return repo / "build" / "host"
    return locations.packaged("host")


def how_to_build() -> str:
    """What to do when a program is missing, for a checkout or an installed package."""
    if os.environ.get("HIL_BUILD") or locations.checkout() is not None:
        return "run `make -C firmware` (or set HIL_BUILD)"
    return ("this installed package carries no such program: reinstall a wheel built with "
            "the simulator (docs/packaging.md), or set HIL_BUILD to a host build "
            "(`make -C firmware` in a checkout)")


def engine_program() -> Path:
    """The engine executable."""
    return build_dir() / "engine"


def node_object(firmware: str, timing: str = "timed") -> Path:
    """The node object of a firmware: "dspid" -> <build>/nodes/dspid.so (a path as is). A
    zero-time node gets the zero-time build, <build>/nodes/zero/dspid.so, where there is one:
    its firmware has no timing points, so it runs faster (docs/vmcu.md "Time")."""
    if "/" in firmware or firmware.endswith(".so"):
        return Path(firmware)
    if timing == "zero":
        zero = build_dir() / "nodes" / "zero" / f"{firmware}.so"
        if zero.exists():
            return zero
    return build_dir() / "nodes" / f"{firmware}.so"


def built_firmwares() -> list[str]:
    """Names of the node objects that are built."""
    d = build_dir() / "nodes"
    return sorted(p.stem for p in d.glob("*.so")) if d.is_dir() else []


def _sync(obj: object) -> Sync:
    """The SYNC an exchange answered with; SimError if the engine sent something else."""
    if not isinstance(obj, Sync):
        raise SimError(f"the engine answered {obj!r} where a SYNC was due")
    return obj


class EngineProcess:
    """One engine process and its control link."""

    def __init__(self, argv: list[str], timeout_s: float = DEFAULT_TIMEOUT_S,
                 spin_s: float = SPIN_S) -> None:
        self.argv = argv
        self.timeout_s = timeout_s
        self.spin_s = spin_s
        self.decoder = Decoder()
        self.nodes: list[NodeInfo] = []
        self.node_names: list[str] = []
        self.now_ns = 0
        self._buf = bytearray()
        self._pending: list[bytes] = []
        self._stderr: collections.deque[str] = collections.deque(maxlen=60)
        preexec = child_preexec()
        self.proc = subprocess.Popen(
            argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            bufsize=0, preexec_fn=preexec,
            # Started from a thread (a bring-up slot's phase): no PR_SET_PDEATHSIG there, so
            # the engine is tied to its client by its pipes alone (EOF ends it), and it gets a
            # process group of its own, so that the terminal's Ctrl-C goes to the harness,
            # which stops its run and closes the engine, and not to the engine mid-phase.
            process_group=None if preexec is not None else 0,
        )
        self._killed_here = False
        assert self.proc.stdin is not None and self.proc.stdout is not None  # pipes, above
        self._in = self.proc.stdin.fileno()
        self._out = self.proc.stdout.fileno()
        os.set_blocking(self._out, False)
        self._err_thread = threading.Thread(target=self._pump_stderr, daemon=True)
        self._err_thread.start()
        kind, payload = self._next_frame()
        hello = self.decoder.decode(kind, payload, self.decoder.outputs())
        if not (isinstance(hello, tuple) and hello[0] == "hello"):
            raise SimError(f"expected HELLO from {argv[0]}, got frame 0x{kind:02x}")
        if hello[1] != link.LINK_VERSION:
            raise SimError(f"engine link version {hello[1]}, this client speaks "
                           f"{link.LINK_VERSION}")

    @classmethod
    def spawn(cls, timeout_s: float = DEFAULT_TIMEOUT_S) -> EngineProcess:
        """Start build/host/engine (or $HIL_BUILD/engine)."""
        exe = engine_program()
        if not exe.exists():
            raise SimError(f"{exe} does not exist: {how_to_build()}")
        return cls([str(exe)], timeout_s=timeout_s)

    # ------------------------------------------------------------------ plumbing

    def _pump_stderr(self) -> None:
        stderr = self.proc.stderr
        assert stderr is not None  # a pipe (spawn)
        for raw in iter(stderr.readline, b""):
            self._stderr.append(raw.decode(errors="replace").rstrip("\n"))

    def stderr_tail(self) -> str:
        """The last lines the engine (and its firmwares' vmcus) wrote to stderr."""
        if self.proc.poll() is not None:
            self._err_thread.join(timeout=0.5)
        else:
            time.sleep(0.01)  # let a report that is being written arrive
        return "\n".join(self._stderr)

    def died(self) -> SimCrashed:
        """The SimCrashed of a process that has ended (waits for it); SimKilled if a signal
        from outside ended it."""
        try:
            status = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._killed_here = True
            self.proc.kill()
            status = self.proc.wait()
        if status < 0 and -status in EXTERNAL_SIGNALS and not self._killed_here:
            return SimKilled(status, self.stderr_tail())
        return SimCrashed(status, self.stderr_tail())

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            try:
                n = os.write(self._in, view)
            except (BrokenPipeError, OSError):
                raise self.died() from None
            view = view[n:]

    def _fill(self) -> None:
        deadline = time.perf_counter() + self.spin_s
        while True:
            try:
                chunk = os.read(self._out, 1 << 20)
            except BlockingIOError:
                if time.perf_counter() < deadline:
                    continue
                break
            if not chunk:
                raise self.died()
            self._buf += chunk
            return
        ready, _, _ = select.select([self._out], [], [], self.timeout_s)
        if not ready:
            self._killed_here = True
            self.proc.kill()
            raise SimTimeout(f"no answer from the engine in {self.timeout_s} s "
                             f"(a firmware loop without Idle()?)\n{self.stderr_tail()}")
        try:
            chunk = os.read(self._out, 1 << 20)
        except BlockingIOError:
            return
        if not chunk:
            raise self.died()
        self._buf += chunk

    def _next_frame(self) -> tuple[int, bytes]:
        buf = self._buf
        while len(buf) < 5:
            self._fill()
            buf = self._buf
        kind, n = struct.unpack_from("<BI", buf)
        while len(buf) < 5 + n:
            self._fill()
            buf = self._buf
        payload = bytes(buf[5: 5 + n])
        del buf[: 5 + n]
        return kind, payload

    # ------------------------------------------------------------------ requests

    def queue(self, frame: bytes) -> None:
        """Queue a request; it goes out with the next exchange."""
        self._pending.append(frame)

    def send(self, frame: bytes) -> None:
        """Queue a request and write everything queued (errors surface at the next read)."""
        self._pending.append(frame)
        self.flush()

    def flush(self) -> None:
        """Write the queued requests."""
        if self._pending:
            data = b"".join(self._pending)
            self._pending.clear()
            self._write(data)

    def _until(self, kinds: tuple[int, ...], out: Outputs) -> object:
        """Read frames into `out` until one of `kinds`; its decoded object."""
        while True:
            kind, payload = self._next_frame()
            obj = self.decoder.decode(kind, payload, out)
            if kind in kinds:
                return obj

    def exchange(self, frame: bytes, answer: int) -> tuple[object, Outputs]:
        """Send queued requests and `frame`, read until the frame of type `answer` (every
        request that has an answer gets it, after any ERROR it caused); SimLinkError if the
        engine rejected anything on the way."""
        self.queue(frame)
        self.flush()
        out = self.decoder.outputs()
        obj = self._until((answer,), out)
        if out.errors:
            e = out.errors[0]
            raise SimLinkError(e.code, e.text)
        return obj, out

    def add_node(self, name: str, firmware: str, fcy_hz: int = 0,
                 timing: str = "timed") -> NodeInfo:
        """Load a node (before start); its NodeInfo. A zero-time node (timing "zero") is the
        firmware's zero-time build where there is one."""
        path = node_object(firmware, timing)
        if not path.exists():
            known = ", ".join(built_firmwares()) or "none"
            raise SimError(f"{path} is not built ({how_to_build()}); firmwares built: "
                           f"{known}")
        self.queue(link.node(name, str(path), fcy_hz))
        self.flush()
        out = self.decoder.outputs()
        while True:
            kind, payload = self._next_frame()
            obj = self.decoder.decode(kind, payload, out)
            if out.errors:
                e = out.errors[0]
                raise SimLinkError(e.code, e.text)
            if kind == link.NODE_INFO:
                if not isinstance(obj, link.NodeInfo):
                    raise SimError(f"add_node {name!r}: the engine answered {obj!r}")
                self.nodes.append(obj)
                self.node_names.append(name)
                return obj

    def start(self) -> Outputs:
        """Power on; the outputs of the firmwares' start-up (up to their first Idle())."""
        sync, out = self.exchange(link.start(), link.SYNC)
        self.now_ns = _sync(sync).t_ns
        return self._checked(out)

    def run(self, until_ns: int, check_ns: int = 0,
            conds: list[bytes] | None = None) -> tuple[Outputs, Sync]:
        """Run to until_ns (or a condition); the outputs and the SYNC."""
        obj, out = self.exchange(link.run(until_ns, check_ns, conds), link.SYNC)
        sync = _sync(obj)
        self.now_ns = sync.t_ns
        self._checked(out)
        return out, sync

    def _checked(self, out: Outputs) -> Outputs:
        for _node, kind, payload in out.node_frames:
            if kind == 0x8A:  # a node's ERROR answer (v1)
                raise SimLinkError(payload[0], payload[1:].decode(errors="replace"))
        return out

    def stats(self) -> list[tuple[int, int, int, int]]:
        """Per node: events, ISR calls, Idle() calls, SFR accesses."""
        obj, _ = self.exchange(link.stats(), link.STATS_OUT)
        if not isinstance(obj, list):
            raise SimError(f"stats: the engine answered {obj!r}")
        return obj

    def close(self) -> int:
        """QUIT and wait; the exit status (of a crashed engine too)."""
        if self.proc.poll() is None:
            try:
                self._pending.clear()
                self._write(link.quit_())
                out = self.decoder.outputs()
                self._until((link.BYE,), out)
            except SimError:
                pass
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._killed_here = True
                self.proc.kill()
        status = self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout):
            try:
                if f is not None:
                    f.close()
            except OSError:
                pass
        return status

    def kill(self) -> None:
        """End the process at once (a hung firmware)."""
        if self.proc.poll() is None:
            self._killed_here = True
            self.proc.kill()
        self.proc.wait()
