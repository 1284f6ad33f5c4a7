# GENERATED from protocol/catalog.toml by `python -m protocol.codegen`: do not edit.
# The payload classes protocol/commands.py makes at import, as type checkers see them.
from dataclasses import dataclass

from .commands import NodeCommands, Payload

class _McCommands(NodeCommands):
    """Motor controller (dsPID, dsPIC30F4012)."""

    @dataclass(frozen=True, repr=False)
    class SetId(Payload):
        # 'I' set_id request
        new_id: str

    @dataclass(frozen=True, repr=False)
    class SetSpeed(Payload):
        # 'W' set_speed request
        speed: int

    @dataclass(frozen=True, repr=False)
    class SetSpeedNoRearm(Payload):
        # 'S' set_speed_no_rearm request
        speed: int

    @dataclass(frozen=True, repr=False)
    class Halt(Payload):
        # 'H' halt request
        pass

    @dataclass(frozen=True, repr=False)
    class SetGains(Payload):
        # 'K' set_gains request
        kp: int
        ki: int
        kd: int

    @dataclass(frozen=True, repr=False)
    class SetKvel(Payload):
        # 'L' set_kvel request
        kvel: int

    @dataclass(frozen=True, repr=False)
    class ReadCounts(Payload):
        # 'P' read_counts request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadCountsReply(Payload):
        # 'P' read_counts reply
        counts: int

    @dataclass(frozen=True, repr=False)
    class ReadSpeed(Payload):
        # 'V' read_speed request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadSpeedReply(Payload):
        # 'V' read_speed reply
        speed: int

    @dataclass(frozen=True, repr=False)
    class ReadCurrent(Payload):
        # 'C' read_current request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadCurrentReply(Payload):
        # 'C' read_current reply
        current: int

    @dataclass(frozen=True, repr=False)
    class ReadAll(Payload):
        # 'A' read_all request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadAllReply(Payload):
        # 'A' read_all reply
        speed: int
        current: int
        counts: int

    @dataclass(frozen=True, repr=False)
    class ReadAllState(Payload):
        # 'G' read_all_state request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadAllStateReply(Payload):
        # 'G' read_all_state reply
        speed: int
        current: int
        counts: int
        state: int

    @dataclass(frozen=True, repr=False)
    class ReadVersion(Payload):
        # 'R' read_version request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadVersionReply(Payload):
        # 'R' read_version reply
        version: str

    @dataclass(frozen=True, repr=False)
    class ReadStatus(Payload):
        # 'e' read_status request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadStatusReply(Payload):
        # 'e' read_status reply
        status: int

class _SupervisorCommands(NodeCommands):
    """Supervisor (dsODO, dsPIC30F3013)."""

    @dataclass(frozen=True, repr=False)
    class ReadMean(Payload):
        # 'A' read_mean request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadMeanReply(Payload):
        # 'A' read_mean reply
        vmean: int
        ctotal: int
        x: int
        y: int
        theta: int
        idle: int

    @dataclass(frozen=True, repr=False)
    class ReadDetail(Payload):
        # 'a' read_detail request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadDetailReply(Payload):
        # 'a' read_detail reply
        vr: int
        cr: int
        vl: int
        cl: int
        pulses_r: int
        pulses_l: int

    @dataclass(frozen=True, repr=False)
    class SetTelemetry(Payload):
        # 'c' set_telemetry request
        mode: int

    @dataclass(frozen=True, repr=False)
    class RunFree(Payload):
        # 'S' run_free request
        speed: int

    @dataclass(frozen=True, repr=False)
    class SetHeading(Payload):
        # 'O' set_heading request
        heading: int

    @dataclass(frozen=True, repr=False)
    class TurnBy(Payload):
        # 'o' turn_by request
        delta: int

    @dataclass(frozen=True, repr=False)
    class GotoXy(Payload):
        # 'P' goto_xy request
        x: int
        y: int

    @dataclass(frozen=True, repr=False)
    class GoDistance(Payload):
        # 'D' go_distance request
        distance: int

    @dataclass(frozen=True, repr=False)
    class SetSpeedGains(Payload):
        # 'K' set_speed_gains request
        kp: int
        ki: int
        kd: int

    @dataclass(frozen=True, repr=False)
    class SetAngleGains(Payload):
        # 'k' set_angle_gains request
        kp: int
        ki: int
        kd: int

    @dataclass(frozen=True, repr=False)
    class SetDistanceGains(Payload):
        # 'J' set_distance_gains request
        kp: int
        ki: int
        kd: int

    @dataclass(frozen=True, repr=False)
    class SetKvel(Payload):
        # 'L' set_kvel request
        kvel: int

    @dataclass(frozen=True, repr=False)
    class SetGeometry(Payload):
        # 'M' set_geometry request
        axle: int
        ksp_r: int
        ksp_l: int

    @dataclass(frozen=True, repr=False)
    class ReadMapRow(Payload):
        # '$' read_map_row request
        row: int

    @dataclass(frozen=True, repr=False)
    class ReadMapRowReply(Payload):
        # '$' read_map_row reply
        row: int
        x_shift: int
        y_shift: int
        cells: bytes

    @dataclass(frozen=True, repr=False)
    class SetStep(Payload):
        # 's' set_step request
        index: int
        primitive: str
        p1: int
        p2: int

    @dataclass(frozen=True, repr=False)
    class StartSequence(Payload):
        # '#' start_sequence request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadStatus(Payload):
        # 'e' read_status request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadStatusReply(Payload):
        # 'e' read_status reply
        status: int

    @dataclass(frozen=True, repr=False)
    class ReadVersion(Payload):
        # 'R' read_version request
        pass

    @dataclass(frozen=True, repr=False)
    class ReadVersionReply(Payload):
        # 'R' read_version reply
        version: str

    @dataclass(frozen=True, repr=False)
    class Echo(Payload):
        # 'z' echo request
        payload: bytes

    @dataclass(frozen=True, repr=False)
    class EchoReply(Payload):
        # 'z' echo reply
        payload: bytes

    @dataclass(frozen=True, repr=False)
    class Reset(Payload):
        # '*' reset request
        pass


mc: _McCommands
supervisor: _SupervisorCommands

__all__ = ["mc", "supervisor"]
