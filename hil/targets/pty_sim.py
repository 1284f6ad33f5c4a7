"""The simulator in real time behind a pty, driven exactly like a real board.

`hil sim dspid --realtime --pty` runs one motor controller paced to wall time, emulating its
heartbeat, TX enable, chip select and a plant by itself, and puts UART1 on a pty. Its first
stdout line names the pty ({"pty": "/dev/pts/N"}); every further line is a pin event (LEDs,
TX enable, H-bridge). This target starts that process and then uses the serial-board code
path end to end on the pty, so what passes here exercises everything a board would; the pin
lines are read too, which gives the `pin_events` capability a real board lacks.
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from collections import deque

from hil import pins
from hil.targets.base import (
    PIN_EVENTS,
    SERIAL,
    PinLevel,
    StepInputs,
    StepOutputs,
    TargetError,
    TargetNote,
)
from hil.targets.serial_board import SerialBoardTarget

START_TIMEOUT_S = 10.0
SYNC_TIMEOUT_S = 5.0  # how long a clock request may wait for the simulator's answer


def default_command() -> list[str]:
    """How to start the real-time simulator: env HIL_PTY_SIM, else `hil sim dspid --realtime
    --pty` with this interpreter (the engine in real-time mode behind it)."""
    env = os.environ.get("HIL_PTY_SIM")
    if env:
        return shlex.split(env)
    return [sys.executable, "-m", "hil.cli", "sim", "dspid", "--realtime", "--pty"]


def parse_pin_line(line: str) -> tuple[str, int, int | None] | None:
    """(pin, level, t_ns or None) from one JSON pin-event line, None if it is not one."""
    try:
        obj = json.loads(line)
    except ValueError:
        return None
    if not isinstance(obj, dict):
        return None
    pin = obj.get("pin") or obj.get("name")
    level = obj.get("level", obj.get("value"))
    if pin is None or level is None:
        return None
    if isinstance(level, str):
        level = {"0": 0, "1": 1, "z": 0, "driven": 1}.get(level)
        if level is None:
            return None
    t = obj.get("t_ns")
    if t is None and "t_us" in obj:
        t = int(obj["t_us"]) * 1000
    return pins.canonical(str(pin)), int(level), t


def parse_late_line(line: str) -> tuple[int, int, int | None] | None:
    """(t_ns, late_ns, sync) from the simulator's line saying it ran behind the wall clock
    ({"t_ns": ..., "late_ns": ...}, sync None) or answering a clock request (SIGUSR1: the same
    with "sync": n, late_ns 0 when on time); None if the line is neither."""
    try:
        obj = json.loads(line)
    except ValueError:
        return None
    if not isinstance(obj, dict) or not isinstance(obj.get("late_ns"), int):
        return None
    sync = obj.get("sync")
    return (int(obj.get("t_ns") or 0), int(obj["late_ns"]),
            int(sync) if isinstance(sync, int) else None)


def late_note(t_ns: int, late_ns: int) -> TargetNote:
    """The note of a late-input report."""
    return TargetNote(t_ns, -1, f"the real-time simulator ran {late_ns / 1e6:.1f} ms behind the "
                                "wall clock: bytes it took meanwhile may be mistimed by as much "
                                "(a loaded host)", late_ns)


class PtySimTarget(SerialBoardTarget):
    """One simulated motor controller in real time, reached through its pty."""

    kind = "pty-sim"
    capabilities = frozenset({SERIAL, PIN_EVENTS})

    def __init__(self, command: list[str] | None = None, **serial_opts) -> None:
        super().__init__("", **serial_opts)
        self.command = command or default_command()
        self.proc: subprocess.Popen | None = None
        self._pins: deque[tuple[int, str, int]] = deque()
        self._late: deque[tuple[int, int]] = deque()  # (arrival, late_ns) of late reports
        self._syncs = 0  # clock answers read
        self._clock = threading.Condition()
        self.engine_pid: int | None = None  # the process to ask for its clock (SIGUSR1)
        self._stdout_thread: threading.Thread | None = None
        self._stderr_tail: deque[str] = deque(maxlen=40)

    @property
    def description(self) -> str:
        """'pty-sim /dev/pts/N'."""
        return f"{self.kind} {self.url or '(not started)'}"

    def _open_target(self) -> None:
        self.proc = subprocess.Popen(
            self.command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            bufsize=1,
        )
        threading.Thread(target=self._drain_stderr, daemon=True).start()
        deadline = time.monotonic() + START_TIMEOUT_S
        first = self._first_line(deadline)
        try:
            announced = json.loads(first)
            self.url = announced["pty"]
            self.engine_pid = announced.get("pid")
        except (ValueError, KeyError, TypeError, AttributeError) as e:
            self._kill()
            raise TargetError(
                f'{shlex.join(self.command)}: expected {{"pty": ...}} first, got {first!r} ({e})'
            ) from None
        self._stdout_thread = threading.Thread(target=self._read_pins, daemon=True)
        self._stdout_thread.start()
        super()._open_target()

    def _first_line(self, deadline: float) -> str:
        assert self.proc is not None and self.proc.stdout is not None
        box: list[str] = []
        stdout = self.proc.stdout if self.proc is not None else None
        assert stdout is not None  # the engine is started with stdout=PIPE
        reader = threading.Thread(target=lambda: box.append(stdout.readline()))
        reader.daemon = True
        reader.start()
        reader.join(max(0.0, deadline - time.monotonic()))
        if not box or not box[0]:
            self._kill()
            raise TargetError(
                f"{shlex.join(self.command)} did not announce its pty "
                f"(exit {self.proc.returncode}); stderr: {self.stderr_tail()}"
            )
        return box[0]

    def _read_pins(self) -> None:
        assert self.proc is not None and self.proc.stdout is not None
        for line in self.proc.stdout:
            parsed = parse_pin_line(line)
            if parsed is not None:
                pin, level, _t = parsed
                self._pins.append((self._now_ns(), pin, level))
            elif (late := parse_late_line(line)) is not None:
                _t, late_ns, sync = late
                if late_ns:
                    self._late.append((self._now_ns(), late_ns))
                if sync is not None:
                    with self._clock:
                        self._syncs += 1
                        self._clock.notify_all()

    def late_input_ns(self, timeout_s: float = SYNC_TIMEOUT_S) -> int:
        """The most the simulator ran behind the wall clock since the last call, up to now: it
        is asked for its clock (SIGUSR1) and its answer awaited, so a simulator stopped by a
        busy host at this very moment says so when it runs again (at least `timeout_s` late
        if it does not answer in that time); 0 if it kept time. Reports a step took as notes
        are not counted again."""
        pid = self.engine_pid
        if pid is not None and self.proc is not None and self.proc.poll() is None:
            with self._clock:
                seen = self._syncs
                try:
                    os.kill(pid, signal.SIGUSR1)
                except ProcessLookupError:
                    pass
                else:
                    if not self._clock.wait_for(lambda: self._syncs > seen, timeout_s):
                        self._late.append((self._now_ns(), int(timeout_s * 1e9)))
        late = self._late
        worst = 0
        while late:
            worst = max(worst, late.popleft()[1])
        return worst

    def _drain_stderr(self) -> None:
        assert self.proc is not None and self.proc.stderr is not None
        for line in self.proc.stderr:
            self._stderr_tail.append(line.rstrip())

    def stderr_tail(self) -> str:
        """The simulator's last stderr lines."""
        return " | ".join(self._stderr_tail) or "(empty)"

    def _step(self, until_ns: int, inputs: StepInputs, outputs: StepOutputs) -> None:
        if self.proc is not None and self.proc.poll() is not None:
            raise TargetError(
                f"the real-time simulator exited with {self.proc.returncode}: {self.stderr_tail()}"
            )
        super()._step(until_ns, inputs, outputs)
        pins = self._pins
        while pins:
            t, pin, level = pins.popleft()
            outputs.pins.append(PinLevel(min(t, until_ns), 0, pin, level))
        late = self._late
        while late:
            t, late_ns = late.popleft()
            outputs.notes.append(late_note(min(t, until_ns), late_ns))

    def _close_target(self) -> None:
        super()._close_target()
        self._kill()

    def _kill(self) -> None:
        proc = self.proc
        if proc is None or proc.poll() is not None:
            return
        proc.terminate()
        try:
            proc.wait(timeout=3)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=3)
