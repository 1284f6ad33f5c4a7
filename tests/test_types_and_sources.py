"""Types and one source for each fact: mypy passes and runs in CI, the payload stub is current
and typed, the baud and timing constants come from the catalogue, one table renderer, one
progress bar, and the `hil` library API."""

from __future__ import annotations

import io
import re
import subprocess
import sys
import tokenize
import tomllib
from pathlib import Path

import pytest

import hil
import protocol
from hil import tables
from hil.progress import progress_bar
from protocol import codegen, wireshark
from protocol.catalog import default

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
MYPY = [sys.executable, "-m", "mypy"]


def _mypy(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*MYPY, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


# ------------------------------------------------------------------ mypy


def test_mypy_passes_on_the_configured_packages() -> None:
    proc = _mypy()
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Success" in proc.stdout


def test_mypy_checks_the_package_paths_and_runs_in_ci() -> None:
    cfg = PYPROJECT["tool"]["mypy"]
    # packages, not a list of files: a module added under hil/ or protocol/ is checked too.
    assert cfg["packages"] == ["protocol", "hil"]
    assert "files" not in cfg
    strict = [o for o in cfg["overrides"] if o["module"] == "protocol.*"]
    assert strict and strict[0]["disallow_untyped_defs"] and strict[0]["disallow_any_generics"]
    test_sh = (ROOT / "scripts" / "test.sh").read_text(encoding="utf-8")
    ruff, mypy = test_sh.index('echo "== ruff"'), test_sh.index('echo "== mypy"')
    assert ruff < mypy < test_sh.index('echo "== C unit tests')
    assert ".venv/bin/mypy" in test_sh[mypy:]
    assert any(d.startswith("mypy") for d in PYPROJECT["project"]["optional-dependencies"]["dev"])


def test_no_module_is_exempt_from_mypy() -> None:
    """Every module is checked: no override switches a module's errors off."""
    cfg = PYPROJECT["tool"]["mypy"]
    exempt = [o["module"] for o in cfg["overrides"] if o.get("ignore_errors")]
    assert not exempt, f"modules whose mypy errors are switched off: {exempt}"


def test_the_stub_makes_payload_fields_typed(tmp_path: Path) -> None:
    """A wrong type or a misspelt field of a catalogue payload is a mypy error."""
    program = (
        "from protocol import mc, supervisor\n"
        "ok: int = mc.SetSpeed(speed=300).speed\n"
        "bad: str = mc.ReadAllReply(speed=1, current=2, counts=3).counts\n"
        "mc.SetSpeed(sped=300)\n"
        "pose: int = supervisor.ReadMeanReply.of(None).theta\n"  # type-checked, never run
    )
    snippet = tmp_path / "snippet.py"
    snippet.write_text(program, encoding="utf-8")
    proc = _mypy(str(snippet), "--cache-dir", str(tmp_path / "cache"))
    out = proc.stdout.replace(str(snippet), "<string>")
    assert proc.returncode == 1, out
    assert re.search(r"<string>:3: error: Incompatible types in assignment .*\"int\".*\"str\"", out)
    assert re.search(r"<string>:4: error: Unexpected keyword argument \"sped\"", out)
    assert re.search(r"<string>:5: error: Argument 1 to \"of\"", out)
    assert "<string>:2:" not in out


# ------------------------------------------------------------------ generated files


def test_codegen_writes_the_stub_and_the_dissector() -> None:
    outs = codegen.outputs(default())
    assert outs[codegen.STUB] == codegen.STUB.read_text(encoding="utf-8")
    assert outs[wireshark.LUA_PATH] == wireshark.LUA_PATH.read_text(encoding="utf-8")
    stub = outs[codegen.STUB]
    for node in default().nodes.values():
        for c in node.commands:
            assert f"class {''.join(p.capitalize() for p in c.name.split('_'))}(Payload):" in stub


def test_codegen_check_reports_a_stale_stub(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    stale = tmp_path / "nodes.pyi"
    stale.write_text(codegen.STUB.read_text(encoding="utf-8").replace("speed: int", "speed: str"))
    monkeypatch.setattr(codegen, "STUB", stale)
    monkeypatch.setattr(codegen, "ROOT", tmp_path)
    monkeypatch.setattr(codegen, "C_HEADER", tmp_path / "h")
    monkeypatch.setattr(codegen, "DOCS", tmp_path / "d.md")
    (tmp_path / "h").write_text(codegen.c_header(default()), encoding="utf-8")
    (tmp_path / "d.md").write_text(codegen.DOCS.__class__(
        ROOT / "docs" / "protocol.md").read_text(encoding="utf-8"), encoding="utf-8")
    monkeypatch.setattr(wireshark, "LUA_PATH", tmp_path / "x.lua")
    (tmp_path / "x.lua").write_text(wireshark.generate(default()), encoding="utf-8")
    assert codegen.main(["--check"]) == 1
    assert "stale: nodes.pyi" in capsys.readouterr().err


def test_py_typed_markers_ship_with_both_packages() -> None:
    data = PYPROJECT["tool"]["setuptools"]["package-data"]
    for pkg in ("protocol", "hil"):
        assert (ROOT / pkg / "py.typed").is_file()
        assert "py.typed" in data[pkg]
    assert "nodes.pyi" in data["protocol"]


# ------------------------------------------------------------------ one source for the baud

# The baud rate, a byte's time at it, the instruction clock and the crystal: written only in
# protocol/catalog.toml (Python reads them from `protocol`, C from proto_catalog.h).
_DUPLICATES = {"57600", "57_600", "173611", "173_611", "29491200", "29_491_200", "7372800",
               "7_372_800"}
_C_DUPLICATE = re.compile(r"\b(?:57600|173611|29491200|7372800)u?l?\b", re.I)


def _number_tokens(path: Path) -> list[tuple[int, str]]:
    src = path.read_text(encoding="utf-8")
    toks = tokenize.generate_tokens(io.StringIO(src).readline)
    return [(t.start[0], t.string) for t in toks if t.type == tokenize.NUMBER]


def _c_code(text: str) -> str:
    """C source without its comments and string literals."""
    text = re.sub(r"/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m[0]), text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    return re.sub(r'"(?:\\.|[^"\\])*"', '""', text)


def test_no_python_code_writes_the_baud_rate_a_byte_time_or_the_clock() -> None:
    offenders = []
    for d in ("hil", "tests", "bench", "fixtures", "protocol"):
        for path in sorted((ROOT / d).rglob("*.py")):
            for line, num in _number_tokens(path):
                if num in _DUPLICATES:
                    offenders.append(f"{path.relative_to(ROOT)}:{line}: {num}")
    assert not offenders, "use protocol.BAUD / BYTE_NS / FCY_HZ:\n" + "\n".join(offenders)


def test_no_c_code_writes_the_baud_rate_or_the_clock() -> None:
    generated = ROOT / "firmware" / "common" / "proto_catalog.h"
    offenders = []
    for path in sorted((ROOT / "firmware").rglob("*.[ch]")):
        if path == generated:
            continue
        code = _c_code(path.read_text(encoding="utf-8", errors="replace"))
        for i, line in enumerate(code.splitlines(), 1):
            if _C_DUPLICATE.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{i}")
    assert not offenders, "use PROTO_BAUD / PROTO_FCY_HZ (proto_catalog.h):\n" + "\n".join(
        offenders)


def test_the_literal_checks_find_what_they_look_for(tmp_path: Path) -> None:
    p = tmp_path / "x.py"
    p.write_text("# 57600 in a comment\nBAUD = 57600\ns = '57600'\n", encoding="utf-8")
    assert [n for _, n in _number_tokens(p) if n in _DUPLICATES] == ["57600"]
    code = _c_code('/* 57600 */ int b = 57600u; // 57600\nchar *s = "57600";\n')
    assert len(_C_DUPLICATE.findall(code)) == 1


def test_protocol_constants_are_the_catalogue_values() -> None:
    k = default().constants
    assert protocol.BAUD == k["baud"]
    assert protocol.BYTE_NS == pytest.approx(10e9 / k["baud"])
    assert protocol.RX_TIMEOUT_TICKS == k["rx_timeout_ticks"] and protocol.TICK_US == k["tick_us"]
    assert protocol.HEARTBEAT_LOST_MS == k["heartbeat_lost_ms"]
    assert protocol.HEARTBEAT_PERIOD_US == k["heartbeat_period_us"]
    assert protocol.FCY_HZ == k["fcy_hz"] and protocol.XTAL_HZ == k["xtal_hz"]


# ------------------------------------------------------------------ tables and progress


def test_table_widths_alignment_and_rules() -> None:
    rows = [("name", "n"), ("abc", "12"), ("a", "3")]
    assert tables.render(rows, align="<>", rule="columns") == [
        "name   n", "----  --", "abc   12", "a      3"]
    assert tables.render(rows, align="<>", rule="line", closing_rule=True) == [
        "name   n", "--------", "abc   12", "a      3", "--------"]
    assert tables.render(rows) == ["name  n", "abc   12", "a     3"]


def test_table_shared_widths_and_a_free_last_column() -> None:
    rows = [("k", "a", "bbbbbb", "why"), ("x", "1", "2", "a long reason")]
    assert tables.render(rows, align="<>>", pad_last=False, shared=[(1, 2)]) == [
        "k       a  bbbbbb  why", "x       1       2  a long reason"]


def test_table_refuses_a_bad_alignment_or_a_rule_without_header() -> None:
    with pytest.raises(ValueError, match="one '<' .* or '>'"):
        tables.render([("a",)], align="^")
    with pytest.raises(ValueError, match="rule goes under a header"):
        tables.render([("a",)], header=False, rule="line")


def test_the_reports_print_through_the_one_renderer() -> None:
    """The record table, the fuzz summary and the UMBmark table lay out with hil.tables."""
    from hil.report import Measurement, Record, render_table

    rec = Record("photo", (Measurement("overshoot", 3.25, "%", None, 10.0, True),
                           Measurement("settling time", 120, "ms", 0, 100, False)),
                 meta={"seed": 1}, artifacts={"plot": "p.png"})
    assert render_table(rec).splitlines() == [
        "photo: FAIL",
        "  seed: 1",
        "measurement    value   limits       result",
        "-------------  ------  -----------  ------",
        "overshoot      3.25 %  <= 10 %      PASS",
        "settling time  120 ms  0 .. 100 ms  FAIL",
        "  plot: p.png",
    ]
    for path in ("hil/report.py", "hil/fuzz/campaign.py", "hil/robot/umbmark.py"):
        src = (ROOT / path).read_text(encoding="utf-8")
        assert "tables.render(" in src and ".ljust(" not in src, path


def test_progress_bar_draws_when_enabled_and_is_silent_when_not() -> None:
    out = io.StringIO()
    bar = progress_bar(10, unit="case", desc="fuzz", enabled=True, stream=out)
    bar.update(5)
    bar.refresh()
    bar.close()
    assert "fuzz" in out.getvalue() and "5/10" in out.getvalue()
    quiet = io.StringIO()
    bar = progress_bar(10, unit="case", desc="fuzz", enabled=False, stream=quiet)
    bar.update(5)
    bar.close()
    assert quiet.getvalue() == ""
    # None: only on a terminal (a StringIO is none)
    auto = io.StringIO()
    progress_bar(10, unit="ms", desc="t", enabled=None, stream=auto).close()
    assert auto.getvalue() == ""
    assert not (ROOT / "hil" / "fuzz" / "progress.py").exists()


# ------------------------------------------------------------------ the hil API


def test_hil_exports_its_api_lazily_and_each_name_resolves() -> None:
    code = ("import sys, hil; assert 'hil.targets' not in sys.modules; "
            "from hil import Rig; assert 'hil.targets.rig' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, timeout=60)
    for name in hil.__all__:
        assert getattr(hil, name) is not None
    assert hil.__all__ == sorted(hil._EXPORTS)
    assert hil.make_target.__module__ == "hil.targets"
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        hil.nothing  # noqa: B018


def test_the_user_guide_lists_the_api() -> None:
    guide = (ROOT / "docs" / "user-guide.md").read_text(encoding="utf-8")
    section = guide.split("## Use the rig from Python", 1)[1].split("\n## ", 1)[0]
    missing = [n for n in hil.__all__ if f"`{n}`" not in section]
    assert not missing, f"docs/user-guide.md does not list {missing}"


def test_the_api_runs_a_scenario_on_the_simulator() -> None:
    from hil import Heartbeat, Rig, Scenario, make_target, run_scenario

    scenario = Scenario.load("photo2_step")
    target = make_target("sim", mcs=scenario.mcs)
    try:
        rig = Rig(target, plant=scenario.plant, heartbeat=Heartbeat()).start()
        record = run_scenario(scenario, rig)
    finally:
        target.close()
    assert record.measurements and record.passed, hil.render_table(record)


# ------------------------------------------------------------------ one pin-name map

_PIN_TABLE = re.compile(r"\{\"(\w+)\",\s*\"R[A-G]\d+\"")


def _board_pins(board: str) -> tuple[list[str], list[str]]:
    """(inputs, outputs) of a vmcu board file, in table order."""
    text = (ROOT / "firmware" / "vmcu" / f"board_{board}.c").read_text(encoding="utf-8")
    ins = text.split("inputs[] = {", 1)[1].split("};", 1)[0]
    outs = text.split("outputs[] = {", 1)[1].split("};", 1)[0]
    return _PIN_TABLE.findall(ins), _PIN_TABLE.findall(outs)


def test_the_pin_map_matches_the_vmcu_boards() -> None:
    from hil import pins

    assert _board_pins("dspid") == (list(pins.DSPID_INPUTS), list(pins.DSPID_OUTPUTS))
    assert _board_pins("dsodo") == (list(pins.DSODO_INPUTS), list(pins.DSODO_OUTPUTS))
    assert pins.canonical("LED1") == pins.canonical("RE3") == pins.LED1
    assert pins.canonical("INT1") == pins.TX_ENABLE and pins.canonical("mystery") == "mystery"


# Spellings of pin names that only hil/pins.py may write as strings in hil/.
_PIN_STRINGS = {"led1", "led2", "LED1", "LED2", "txen", "cs", "tx_enable", "chip_select",
                "RE2", "RE3", "RE4", "INT1"}
# FirmwareModel's attribute names (led2: its LED2 transitions), not pin names.
_PIN_STRING_EXCEPTIONS = {"hil/fuzz/model.py"}


def test_pin_names_are_written_only_in_the_pin_map() -> None:
    offenders = []
    for path in sorted((ROOT / "hil").rglob("*.py")):
        rel = str(path.relative_to(ROOT))
        if rel == "hil/pins.py" or rel in _PIN_STRING_EXCEPTIONS:
            continue
        src = path.read_text(encoding="utf-8")
        for tok in tokenize.generate_tokens(io.StringIO(src).readline):
            if tok.type == tokenize.STRING and tok.string.strip("\"'") in _PIN_STRINGS:
                offenders.append(f"{rel}:{tok.start[0]}: {tok.string}")
    assert not offenders, "use hil.pins:\n" + "\n".join(offenders)


# ------------------------------------------------------------------ one direction vocabulary

_DIRECTION_STRINGS = {"request", "reply", "tx", "rx"}
# (file, string): pin names and a JSON key that spell the same letters, not directions.
_DIRECTION_EXCEPTIONS = {
    ("hil/pins.py", "tx"),  # the TX pin
    ("hil/sim/cli.py", "tx"),  # `hil sim`'s JSON key of a byte a UART sent
    ("hil/fuzz/model.py", "reply"),  # left to its owner's rework
    ("hil/farm/config.py", "reply"),  # a zenoh access-control message type
}


def test_directions_are_named_only_in_protocol_directions() -> None:
    from protocol import directions

    assert directions.DIRECTIONS == (directions.REQUEST, directions.REPLY) == protocol.DIRECTIONS
    assert directions.canonical("tx") == "request" and directions.canonical("rx") == "reply"
    with pytest.raises(ValueError, match="'request' or 'reply'"):
        directions.canonical("to")
    offenders = []
    for path in sorted((ROOT / "hil").rglob("*.py")):
        rel = str(path.relative_to(ROOT))
        src = path.read_text(encoding="utf-8")
        for tok in tokenize.generate_tokens(io.StringIO(src).readline):
            word = tok.string.strip("\"'")
            if (tok.type == tokenize.STRING and word in _DIRECTION_STRINGS
                    and (rel, word) not in _DIRECTION_EXCEPTIONS):
                offenders.append(f"{rel}:{tok.start[0]}: {tok.string}")
    assert not offenders, "use protocol.directions (REQUEST, REPLY):\n" + "\n".join(offenders)


def test_the_traffic_listing_marks_requests_tx_and_replies_rx() -> None:
    from hil.emulators.supervisor_bus import TrafficRecord
    from protocol.directions import REPLY, REQUEST

    assert TrafficRecord(12_345_000, REQUEST, "@1 W").format() == "    12.345 ms  tx  @1 W"
    assert TrafficRecord(12_345_000, REPLY, "@1 W").format() == "    12.345 ms  rx  @1 W"
    assert TrafficRecord(0, "!", "note").format() == "     0.000 ms  !   note"
