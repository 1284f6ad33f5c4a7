"""A test's handle on one motor controller: its commands, as the supervisor would send them.

Requests go through the rig's supervisor bus (hil/emulators/supervisor_bus.py), so a test
sees the board exactly as dsODO does: a command is queued, sent on the shared wire, and a
reply is waited for while the rig's time passes (virtual or wall). Debug variables, LEDs,
PWM and the plant are there when the target has the capability; otherwise asking for them
raises CapabilityMissing with the reason.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hil.emulators.supervisor_bus import McLine, Transaction
from hil.targets.base import DEBUG_VARS, PIN_EVENTS, PLANT, PWM, CapabilityMissing
from protocol.commands import Payload
from protocol.nodes import mc as cmds

if TYPE_CHECKING:
    from hil.emulators.plant_feed import PlantFeed
    from hil.targets.engine_plant import EnginePlant
    from hil.targets.rig import Rig


class NoReply(AssertionError):
    """A request that should have been answered was not (or not in time)."""


class MotorController:
    """One dsPID on the bus: index 0 is mc1 (the right wheel), 1 is mc2."""

    def __init__(self, rig: Rig, index: int) -> None:
        self.rig = rig
        self.index = index

    def __repr__(self) -> str:
        return f"<MotorController {self.name} id={chr(self.line.id)!r}>"

    @property
    def name(self) -> str:
        """mc1, mc2, ..."""
        return f"mc{self.index + 1}"

    @property
    def line(self) -> McLine:
        """The supervisor's wires to this controller and what it knows about it."""
        return self.rig.bus.lines[self.index]

    @property
    def id(self) -> str:
        """The ID the supervisor addresses it by ('9' until assigned)."""
        return chr(self.line.id)

    # ------------------------------------------------------------------ requests

    def send(self, payload: Payload, *, to: str | None = None) -> Transaction:
        """Send a request without a reply and wait until its last byte is on the wire."""
        pkt = payload.packet(to if to is not None else self.id)
        tr = self.rig.bus.submit(pkt)
        self.rig.wait(tr, timeout_ms=100, what=f"sending {pkt!r}")
        # The byte's stop bit must be past before the firmware can act on it.
        self.rig.run_ms(1)
        return tr

    def ask(self, payload: Payload, *, timeout_ms: int | None = None) -> Payload:
        """Send a request, wait for the reply and return it decoded; NoReply if none."""
        pkt = payload.packet(self.id)
        tr = self.rig.bus.submit(pkt, mc=self.index, reply=True, timeout_ms=timeout_ms)
        self.rig.wait(tr, timeout_ms=300, what=f"asking {pkt!r}")
        if tr.reply_packet is None:
            raise NoReply(f"{self.name} (id {self.id!r}) did not answer {pkt!r}: {tr.error}")
        return tr.payload()

    def set_speed(self, mm_s: int) -> None:
        """`W`: the speed setpoint (the controller ramps towards it)."""
        self.send(cmds.SetSpeed(speed=mm_s))

    def halt(self) -> None:
        """`H`: stop at once."""
        self.send(cmds.Halt())

    def set_gains(self, kp: float, ki: float, kd: float) -> None:
        """`K`: speed-PID gains as real numbers (sent as K x 10000)."""
        self.send(cmds.SetGains(kp=round(kp * 10000), ki=round(ki * 10000), kd=round(kd * 10000)))

    def set_kvel(self, kvel: int) -> None:
        """`L`: the speed constant."""
        self.send(cmds.SetKvel(kvel=kvel))

    def assign_id(self, new_id: str) -> None:
        """`I` to the current ID; honoured only while this controller's chip select is high."""
        self.send(cmds.SetId(new_id=new_id))

    def read_counts(self) -> int:
        """`P`: encoder counts since the last P or A (then reset)."""
        counts = cmds.ReadCountsReply.of(self.ask(cmds.ReadCounts())).counts
        return counts

    def read_speed(self) -> int:
        """`V`: measured speed, mm/s."""
        return cmds.ReadSpeedReply.of(self.ask(cmds.ReadSpeed())).speed

    def read_current(self) -> int:
        """`C`: motor current, mA."""
        return cmds.ReadCurrentReply.of(self.ask(cmds.ReadCurrent())).current

    def read_all(self) -> Payload:
        """`A`: speed, current and counts (counts then reset)."""
        return self.ask(cmds.ReadAll())

    def read_status(self) -> int:
        """`e`: the latched status (then cleared)."""
        return cmds.ReadStatusReply.of(self.ask(cmds.ReadStatus())).status

    def version(self) -> str:
        """`R`: the firmware version string."""
        return cmds.ReadVersionReply.of(self.ask(cmds.ReadVersion())).version

    # ------------------------------------------------------------------ what the harness sees

    def var(self, name: str) -> int:
        """A firmware debug variable by name (debug_vars[] of the firmware)."""
        self.rig.target.require(DEBUG_VARS)
        return self.rig.target.read_var(self.index, name)

    def pin(self, name: str) -> int | None:
        """Last observed level of an output pin (led1, led2, hbridge, tx), None if unseen."""
        self.rig.target.require(PIN_EVENTS)
        return self.rig.pin_levels.get((self.index, name))

    @property
    def duty(self) -> float:
        """Last PWM duty the firmware set (0..1, 0.5 = stop)."""
        self.rig.target.require(PWM)
        return self.rig.duty[self.index]

    @property
    def plant(self) -> PlantFeed | EnginePlant:
        """The plant this controller drives."""
        self.rig.target.require(PLANT)
        if not self.rig.feeds:
            raise CapabilityMissing("this rig was built without a plant")
        return self.rig.feeds[self.index]

    @property
    def polls(self):
        """Every `A` reply the supervisor's 10 ms poll got from this controller."""
        return self.line.polls
