"""pytest plugin of the rig: --hil-target, fixtures for the rig and its parts, capability
markers, and what a failed test leaves behind.

Registered through the `pytest11` entry point (`hil = "hil.pytest_plugin"`), or with
`-p hil.pytest_plugin`. A test asks for what it needs and is skipped with the reason where
the target lacks it:

    @pytest.mark.needs("plant", "pins", mcs=2)
    def test_broadcast_reaches_both(rig, mc1, mc2): ...

Fixtures: `rig` (started: IDs assigned, `A` polled; options per test with
`@pytest.mark.rig(plant="rino", assign_ids=None, trace=True)`), `rig_factory`, `mc1`, `mc2`,
`mc` (= mc1), `bus`, `plant` (mc1's), `limits`, `hil_target` (the --hil-target spec).

Every option is in the `hil` group and starts with `--hil-` (pytest-embedded, among others,
has a `--target` of its own). The plugin keeps its state in `pytest.StashKey`s: the rigs a
test made in `item.stash[RIGS]`, the failure-capture folder in `config.stash[FAILURE_DIR]`.

When a test that used a rig fails, its report gets, per rig, the test's own requests and
their replies first, then the rig's start-up, then the bus's last lines (hil/targets/
rig_report.py), as a section in the terminal and the property `hil_bus_traffic` in
--junitxml; and the rig's traffic, kept in memory while the test ran, is written as an MCAP
capture (hil/pytest_failure_capture.py says where), named in the report and in the property
`hil_failure_capture`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from hil.pytest_failure_capture import OFF, FailureCaptureError, capture_dir, capture_name
from hil.report import Limits
from hil.targets import make_target
from hil.targets.base import CAPABILITY_HELP, VIRTUAL_TIME, CapabilityMissing, Target
from hil.targets.buffer_observer import BufferObserver
from hil.targets.rig import Rig
from hil.targets.rig_report import failure_report
from protocol import BAUD

VERDICT_DETAIL_CHARS = 2000  # of the failure's message, in the capture's /verdict


@dataclass
class UsedRig:
    """A rig a test made, what it recorded, and how many requests its start-up sent."""

    rig: Rig
    recording: BufferObserver | None
    startup_requests: int = 0


RIGS = pytest.StashKey[list[UsedRig]]()  # item.stash: the rigs the test made, in order
REPORTED = pytest.StashKey[bool]()  # item.stash: its failure is reported (once per test)
FAILURE_DIR = pytest.StashKey["Path | None"]()  # config.stash: failure captures; None: off
PROBE = pytest.StashKey[Target]()  # config.stash: an unopened target, for capabilities


def pytest_addoption(parser: pytest.Parser) -> None:
    """The plugin's options, all in the `hil` group and prefixed `--hil-`."""
    group = parser.getgroup("hil", "dsNavCon HIL rig")
    group.addoption(
        "--hil-target",
        default="sim",
        help="target to run on: sim (default), pty-sim, a pyserial URL or a device path",
    )
    group.addoption("--hil-baud", type=int, default=BAUD, help="baud rate of a serial target")
    group.addoption(
        "--hil-bench",
        default=None,
        help="sim: run on this bench (fixtures/benches/NAME.toml or a path) instead of the "
        "default motor-controller bus",
    )
    group.addoption(
        "--hil-mcs",
        type=int,
        default=None,
        help="motor controllers on the target's bus (sim: 2, serial and pty-sim: 1)",
    )
    group.addoption(
        "--hil-failure-capture",
        default=None,
        metavar=f"DIR|{OFF}",
        help="where a failed test's MCAP capture goes (default: hil-failures/ next to the "
        f"--junitxml file, else out/pytest-failures/); {OFF}: record nothing",
    )


def pytest_configure(config: pytest.Config) -> None:
    """Declare the markers (the suite runs with --strict-markers); check --hil-mcs and
    --hil-failure-capture."""
    from hil.schemas import MAX_MCS

    mcs = config.getoption("--hil-mcs", None)
    if mcs is not None and not 1 <= mcs <= MAX_MCS:
        raise pytest.UsageError(
            f"--hil-mcs {mcs}: the dsNavCon bus has 1 to {MAX_MCS} motor controllers (IDs 1 "
            f"and 2); use --hil-mcs 1 or --hil-mcs {MAX_MCS}, or leave it out for the default"
        )
    try:
        config.stash[FAILURE_DIR] = capture_dir(
            config.getoption("--hil-failure-capture", None),
            config.getoption("xmlpath", None),
            config.invocation_params.dir,
        )
    except FailureCaptureError as e:
        raise pytest.UsageError(str(e)) from None
    config.addinivalue_line(
        "markers",
        "needs(*capabilities, mcs=1): skip unless the target has these capabilities "
        f"({', '.join(CAPABILITY_HELP)}) and at least mcs motor controllers",
    )
    config.addinivalue_line(
        "markers",
        "rig(plant='rino', assign_ids='12', poll=True, trace=False, heartbeat=None): "
        "options of the test's rig",
    )
    config.addinivalue_line(
        "markers",
        "soak: a bounded soak run (HIL_SOAK_S seconds of wall time); -m 'not soak' leaves it out",
    )


def _target_options(config: pytest.Config, spec: str) -> dict:
    opts: dict = {}
    mcs = config.getoption("--hil-mcs")
    if spec == "sim":
        bench = config.getoption("--hil-bench")
        if bench:
            opts["bench"] = bench
        else:
            opts["mcs"] = mcs or 2
    elif spec != "pty-sim":
        opts["baud"] = config.getoption("--hil-baud")
        opts["mcs"] = mcs or 1
    return opts


def new_target(config: pytest.Config) -> Target:
    """A fresh (unopened) target as the command line selects it."""
    spec = config.getoption("--hil-target")
    return make_target(spec, **_target_options(config, spec))


def _probe(config: pytest.Config) -> Target:
    """The session's unopened target: enough to read its capabilities (made once)."""
    probe = config.stash.get(PROBE, None)
    if probe is None:
        probe = config.stash[PROBE] = new_target(config)
    return probe


@pytest.fixture(scope="session")
def hil_target(request: pytest.FixtureRequest) -> str:
    """The --hil-target spec of this session."""
    return request.config.getoption("--hil-target")


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    """Start the test's plugin state afresh (a rerun plugin runs an item again); skip a test
    whose needs(...) the target does not meet, naming what is missing."""
    item.stash[RIGS] = []
    item.stash[REPORTED] = False
    marks = list(item.iter_markers(name="needs"))
    if not marks:
        return
    probe = _probe(item.config)
    for m in marks:
        for cap in m.args:
            if cap not in CAPABILITY_HELP:
                raise pytest.UsageError(f"{item.nodeid}: unknown capability {cap!r}")
            if not probe.has(cap):
                pytest.skip(f"target {probe.description!r} lacks {cap!r} ({CAPABILITY_HELP[cap]})")
        want = m.kwargs.get("mcs", 1)
        if probe.mc_count < want:
            pytest.skip(
                f"target {probe.description!r} has {probe.mc_count} motor controller(s); "
                f"this test needs {want}"
            )


@pytest.fixture
def rig_factory(request: pytest.FixtureRequest):
    """Make rigs on the session's target (closed at teardown): rig_factory(**options).
    Unless --hil-failure-capture is off, each rig also records into memory, for the capture
    written if the test fails."""
    made: list[UsedRig] = []
    request.node.stash[RIGS] = made
    record = request.config.stash[FAILURE_DIR] is not None

    def factory(
        *,
        plant: str | None = "rino",
        assign_ids: str | None = "12",
        poll: bool = True,
        trace: bool = False,
        heartbeat=None,
        observers=None,
        start: bool = True,
    ) -> Rig:
        target = new_target(request.config)
        recording = BufferObserver() if record else None
        rig = Rig(
            target,
            plant=plant,
            heartbeat=heartbeat,
            observers=[*(observers or ()), *(() if recording is None else (recording,))],
            trace=trace,
        )
        used = UsedRig(rig, recording)
        made.append(used)
        if start:
            rig.start(assign_ids=assign_ids, poll=poll)
            used.startup_requests = rig.bus.requests.total
        return rig

    yield factory
    for used in made:
        used.rig.close()


@pytest.fixture
def rig(request: pytest.FixtureRequest, rig_factory) -> Rig:
    """The test's rig, started: IDs assigned under chip select, `A` polled every 10 ms."""
    opts: dict = {}
    for m in reversed(list(request.node.iter_markers(name="rig"))):
        opts.update(m.kwargs)
    return rig_factory(**opts)


@pytest.fixture
def mc1(rig: Rig):
    """The first motor controller (ID '1' once assigned)."""
    return rig.mcs[0]


@pytest.fixture
def mc(mc1):
    """The first motor controller, for tests that need only one."""
    return mc1


@pytest.fixture
def mc2(rig: Rig):
    """The second motor controller; skipped on a target with only one."""
    if len(rig.mcs) < 2:
        pytest.skip(f"target {rig.target.description!r} has one motor controller")
    return rig.mcs[1]


@pytest.fixture
def bus(rig: Rig):
    """The supervisor bus emulator of the rig."""
    return rig.bus


@pytest.fixture
def plant(mc1):
    """mc1's plant; skipped where the harness does not own the plant."""
    try:
        return mc1.plant
    except CapabilityMissing as e:
        pytest.skip(str(e))


@pytest.fixture(scope="session")
def limits() -> Limits:
    """The tolerances of fixtures/limits/*.toml: limits["step_response"]["overshoot"]."""
    return Limits.load()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """On the first failed phase of a test that made rigs: per rig, write its capture and
    attach its traffic, the test's own requests first."""
    outcome = yield
    report = outcome.get_result()
    used = item.stash.get(RIGS, None)
    if report.failed and used and not item.stash.get(REPORTED, False):
        item.stash[REPORTED] = True
        _report_failure(item, report, call, used)
    if call.when == "teardown" and used is not None:
        # Items live as long as the session: let the rigs and their recordings go.
        item.stash[RIGS] = []


def _report_failure(item: pytest.Item, report: pytest.TestReport, call: pytest.CallInfo,
                    used: list[UsedRig]) -> None:
    """Per rig: write its capture (unless off) and attach its traffic to the report."""
    folder = item.config.stash[FAILURE_DIR]
    for i, u in enumerate(used):
        suffix = f"_rig{i + 1}" if i else ""
        capture = None
        if folder is not None and u.recording is not None:
            capture = _write_capture(item, report, call, u, folder / capture_name(item.nodeid, i))
            if isinstance(capture, Path):
                item.user_properties.append((f"hil_failure_capture{suffix}", str(capture)))
        text = failure_report(u.rig, startup_requests=u.startup_requests, capture=capture)
        title = "hil bus traffic" + (f" (rig {i + 1})" if i else "")
        report.sections.append((f"{title}: the test's requests first, then the bus", text))
        # junitxml writes the properties of the teardown report, made from the item's list.
        item.user_properties.append((f"hil_bus_traffic{suffix}", text))


def _write_capture(item: pytest.Item, report: pytest.TestReport, call: pytest.CallInfo,
                   used: UsedRig, path: Path) -> Path | str:
    """Write one rig's recording; the path, or why it was not written."""
    rig = used.rig
    detail = call.excinfo.exconly() if call.excinfo is not None else report.longreprtext
    if used.recording is None:
        return "the rig was not recorded"
    try:
        return used.recording.write_mcap(
            path,
            clock="virtual" if rig.target.has(VIRTUAL_TIME) else "wall",
            metadata={"test": item.nodeid, "phase": report.when,
                      "target": rig.target.description},
            verdict=(rig.now_ns, item.nodeid, detail[:VERDICT_DETAIL_CHARS]),
        )
    except Exception as e:  # noqa: BLE001 - a capture that fails must not hide the failure
        return f"not written ({path}: {type(e).__name__}: {e})"
