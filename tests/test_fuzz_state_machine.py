"""A Hypothesis state machine over the packet layer of the simulated dsPID: send valid
requests, send faulty ones, read the status; after every step the firmware's replies, status
and LED2 must be what the model says (hil/fuzz/model.py)."""

from __future__ import annotations

import hypothesis.strategies as st
from fuzz_support import sim_exe
from hypothesis import HealthCheck, settings
from hypothesis.stateful import RuleBasedStateMachine, invariant, rule

from hil.fuzz.case import READ, Case, Send
from hil.fuzz.drivers import SimDriver
from hil.fuzz.model import CODE, FirmwareModel
from hil.fuzz.oracle import Judge
from hil.fuzz.packets import PacketFactory
from hil.fuzz.schedule import CASE_GAP_NS, Planned, segments

ID = ord("1")
F = PacketFactory()
FAULTY = ("checksum", "stray", "cmd_len", "unknown", "wrong_length", "other_id")
KNOWN_CODES = set(CODE.values())


class PacketLayer(RuleBasedStateMachine):
    """One firmware process for the whole run; each rule is one case in virtual time."""

    def __init__(self) -> None:
        super().__init__()
        self.target = SimDriver(ID, str(sim_exe()))
        session = self.target.open()
        self.model = FirmwareModel(ID, version=session.version,
                                   heartbeat_phase_ns=session.heartbeat_phase_ns)
        self.judge = Judge(self.model)
        self.t = session.t0_ns
        self.n = 0
        self.last = None

    def _case(self, actions: list[Send]) -> None:
        case = Case(self.n, "state_machine", actions)
        self.n += 1
        exp = self.model.apply(self.t, actions)
        case.start_ns = self.t
        case.duration_ns = exp.end_ns - self.t + CASE_GAP_NS
        self.t += case.duration_ns
        (seg,) = segments([Planned(case, exp)], case.start_ns)
        (self.last,) = self.judge.segment(seg, self.target.run(seg))

    @rule(cmd=st.sampled_from(F.commands), seed=st.integers(0, 2**32 - 1),
          broadcast=st.booleans())
    def send_valid(self, cmd, seed, broadcast):
        import random

        raw = F.request(random.Random(seed), ord("0") if broadcast else ID, cmd)
        self._case([Send(0, raw)])

    @rule(kind=st.sampled_from(FAULTY), seed=st.integers(0, 2**32 - 1))
    def send_faulty(self, kind, seed):
        import random

        rng = random.Random(seed)
        if kind == "checksum":
            raw = F.raw(ID, ord("H"), b"", checksum_delta=rng.randint(1, 255))
        elif kind == "stray":
            raw = bytes(rng.choice([b for b in range(256) if b != 0x40]) for _ in range(3))
        elif kind == "cmd_len":
            raw = bytes((0x40, ID, ord("W"), F.bad_cmd_len(rng)))
        elif kind == "unknown":
            raw = F.unknown_command(rng, ID)
        elif kind == "wrong_length":
            raw = F.wrong_length(rng, ID)
        else:
            raw = F.request(rng, ord("2"))
        self._case([Send(0, raw)])

    @rule()
    def read_status(self):
        self._case([Send(0, F.status_read(ID), role=READ)])

    @invariant()
    def firmware_agrees_with_the_model(self):
        if self.last is not None:
            assert self.last.passed, [f.to_json() for f in self.last.failures]
        assert self.model.status in KNOWN_CODES

    def teardown(self):
        self.target.close()


PacketLayer.TestCase.settings = settings(
    max_examples=8, stateful_step_count=15, deadline=None,
    suppress_health_check=[HealthCheck.too_slow])
test_packet_layer_state_machine = PacketLayer.TestCase
