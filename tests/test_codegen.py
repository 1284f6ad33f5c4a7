"""The generated C header and docs agree with the catalogue, the only place commands live."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from protocol.catalog import Catalog, CatalogError, default, load

ROOT = Path(__file__).resolve().parent.parent
HEADER = ROOT / "firmware" / "common" / "proto_catalog.h"
PROTOCOL_DIR = ROOT / "protocol"

_CHAR = r"'((?:\\.|[^'\\])+)'"
_ROW = re.compile(rf"^\s*X\((\w+),\s*{_CHAR},\s*([-\w]+),\s*([-\w]+)\)\s*\\$")
_STATUS_ROW = re.compile(r'^\s*X\((\w+),\s*(-?\d+),\s*"(\w+)"\)\s*\\$')
_DEFINE = re.compile(r"^#define (\w+) (.+)$")


def c_char(literal: str) -> str:
    """The character of a C character literal's body ('W', '\\'', '\\\\')."""
    return literal[1] if literal.startswith("\\") else literal


def xmacro_rows(text: str, macro: str) -> list[str]:
    """The continuation lines of one X-macro definition."""
    lines = text.splitlines()
    start = lines.index(f"#define {macro}(X) \\")
    rows = []
    for line in lines[start + 1 :]:
        if not line.rstrip().endswith("\\"):
            break
        rows.append(line)
    return rows


def c_len(token: str) -> int | None:
    """A length column: a number, or PROTO_LEN_ANY for a variable length."""
    return None if token == "PROTO_LEN_ANY" else int(token)


def defines(text: str) -> dict[str, str]:
    """Every simple #define NAME VALUE of the header."""
    return {m[1]: m[2].strip() for line in text.splitlines() if (m := _DEFINE.match(line))}


def test_generated_header_and_docs_are_up_to_date() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "protocol.codegen", "--check"],
        capture_output=True,
        cwd=ROOT,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr.decode()


def test_header_command_xmacros_match_the_catalogue() -> None:
    cat = default()
    text = HEADER.read_text(encoding="utf-8")
    for key, node in cat.nodes.items():
        pfx = key.upper()
        rows = []
        for line in xmacro_rows(text, f"{pfx}_COMMANDS"):
            m = _ROW.match(line)
            assert m, f"{pfx}_COMMANDS: unreadable row {line!r}"
            rows.append((m[1], c_char(m[2]), c_len(m[3]), c_len(m[4])))
        want = [
            (c.name.upper(), c.cmd, c.request_length, c.reply_length if c.has_reply else 0)
            for c in node.commands
        ]
        assert rows == want
        assert defines(text)[f"{pfx}_COMMAND_COUNT"] == str(len(node.commands))


def test_header_per_command_defines_match_the_catalogue() -> None:
    cat = default()
    d = defines(HEADER.read_text(encoding="utf-8"))
    for key, node in cat.nodes.items():
        for c in node.commands:
            nm = f"{key.upper()}_{c.name.upper()}"
            assert c_char(d[f"{nm}_CMD"].strip("'")) == c.cmd
            assert c_len(d[f"{nm}_REQ_LEN"]) == c.request_length
            assert c_len(d[f"{nm}_REPLY_LEN"]) == (c.reply_length if c.has_reply else 0)


def test_header_status_xmacro_matches_the_catalogue() -> None:
    cat = default()
    text = HEADER.read_text(encoding="utf-8")
    rows = []
    for line in xmacro_rows(text, "PROTO_STATUSES"):
        m = _STATUS_ROW.match(line)
        assert m, f"PROTO_STATUSES: unreadable row {line!r}"
        rows.append((m[1], int(m[2]), m[3]))
    assert rows == [(s.name.upper(), s.code, s.name) for s in cat.statuses]
    d = defines(text)
    for s in cat.statuses:
        assert d[f"ST_{s.name.upper()}"] == f"({s.code})"


def test_header_receiver_constants_match_the_catalogue() -> None:
    cat = default()
    d = defines(HEADER.read_text(encoding="utf-8"))
    assert d["PROTO_HEADER"] == f"'{chr(cat.header)}'"
    assert d["PROTO_BROADCAST_ID"] == f"'{chr(cat.broadcast_id)}'"
    assert int(d["PROTO_MAX_RX_BUFF"]) == cat.max_rx_buff
    assert int(d["PROTO_MAX_DATA"]) == cat.max_rx_buff - 1
    assert int(d["PROTO_RX_TIMEOUT_TICKS"]) == cat.rx_timeout_ticks
    assert int(d["PROTO_TICK_US"]) == cat.tick_us
    assert "PROTO_RX_QUEUE_SIZE" not in d, "the queue is sized per node"
    for key, node in cat.nodes.items():
        pfx = key.upper()
        assert int(d[f"PROTO_{pfx}_RX_QUEUE_SIZE"]) == node.rx_queue_size
        assert int(d[f"PROTO_{pfx}_RX_DATA_SIZE"]) == node.rx_data_size
        fixed = [c.request_length for c in node.commands if c.request_length is not None]
        replies = [c.reply_length for c in node.commands
                   if c.has_reply and c.reply_length is not None]
        assert int(d[f"{pfx}_REQ_LEN_MAX"]) == max(fixed)
        assert int(d[f"{pfx}_REPLY_LEN_MAX"]) == max(replies)


def test_the_sequencer_has_as_many_steps_as_set_step_can_address() -> None:
    (index,) = [f for f in default().nodes["supervisor"].by_cmd()["s"].request
                if f.name == "index"]
    seq = defines((ROOT / "firmware" / "dsodo" / "sequencer.h").read_text(encoding="utf-8"))
    assert index.max is not None and int(seq["SEQ_STEPS"]) == index.max + 1
    from hil.robot.driver import SEQ_STEPS
    assert SEQ_STEPS == index.max + 1


def test_each_firmware_sizes_its_ports_with_its_own_nodes_constants() -> None:
    """dsPID's port and dsODO's UART2 port take their queue and receiver sizes from the
    catalogue's [nodes.<node>] (the generated macros), not from a shared constant; dsODO's I2C
    port its receiver's, and a queue of its own (it holds the clock when that is full)."""
    fw = ROOT / "firmware"
    dspid = (fw / "dspid" / "commands.c").read_text(encoding="utf-8")
    assert "PROTO_MC_RX_QUEUE_SIZE" in dspid and "PROTO_MC_RX_DATA_SIZE" in dspid
    telemetry = (fw / "dsodo" / "telemetry.c").read_text(encoding="utf-8")
    i2c = (fw / "dsodo" / "i2c_slave.c").read_text(encoding="utf-8")
    assert "PROTO_SUPERVISOR_RX_QUEUE_SIZE" in telemetry
    assert "I2C_RX_QUEUE_SIZE" in i2c and "held = 1" in i2c
    for text in (telemetry, i2c):
        assert "PROTO_SUPERVISOR_RX_DATA_SIZE" in text and "PROTO_MC_RX" not in text


def test_dspid_limits_come_from_the_catalogue_alone() -> None:
    """The overload guard's limits and the reply buffer's size are defined once (the
    catalogue): the header carries them and dsPID's headers only name the generated macros."""
    k = default().constants
    d = defines(HEADER.read_text(encoding="utf-8"))
    assert int(d["PROTO_MC_CURRENT_LIMIT_MA"]) == k["mc_current_limit_ma"]
    assert int(d["PROTO_MC_CURRENT_LIMIT_MS"]) == k["mc_current_limit_ms"]
    assert d["PROTO_MC_TX_BUFFER_SIZE"] == f"{k['mc_tx_buffer_size']}u"
    dspid = ROOT / "firmware" / "dspid"
    current = defines((dspid / "current.h").read_text(encoding="utf-8"))
    uart1 = defines((dspid / "uart1.h").read_text(encoding="utf-8"))
    assert current["CURRENT_LIMIT_MA"] == "PROTO_MC_CURRENT_LIMIT_MA"
    assert current["CURRENT_LIMIT_MS"] == "PROTO_MC_CURRENT_LIMIT_MS"
    assert uart1["UART1_TX_BUF_SIZE"] == "PROTO_MC_TX_BUFFER_SIZE"
    # the speed loop's power-up values, which a fuzz campaign puts back after every case
    for key in ("kp", "ki", "kd"):
        assert int(d[f"PROTO_MC_{key.upper()}_DEFAULT"]) == k[f"mc_{key}_default"]
    assert d["PROTO_MC_KVEL_DEFAULT"] == f"{k['mc_kvel_default']}L"
    control = defines((dspid / "control.h").read_text(encoding="utf-8"))
    speed = defines((dspid / "speed.h").read_text(encoding="utf-8"))
    assert control["CONTROL_KP_DEFAULT"] == "PROTO_MC_KP_DEFAULT"
    assert speed["SPEED_KVEL_DEFAULT"] == "((int32_t)PROTO_MC_KVEL_DEFAULT)"


def test_catalogue_rejects_node_buffers_the_firmware_cannot_use(tmp_path: Path) -> None:
    text = (PROTOCOL_DIR / "catalog.toml").read_text(encoding="utf-8")
    sv, mc = default().nodes["supervisor"], default().nodes["mc"]
    bad = tmp_path / "catalog.toml"
    for old, new, why in (
        (f"\nrx_queue_size = {sv.rx_queue_size}\n", f"\nrx_queue_size = {sv.rx_queue_size * 3}\n",
         r"nodes.supervisor.rx_queue_size must be a power of two"),
        (f"\nrx_queue_size = {mc.rx_queue_size}\n", "\n",
         r"nodes.mc.rx_queue_size must be a power of two"),
        (f"\nrx_data_size = {sv.rx_data_size}\n", "\nrx_data_size = 11\n",
         r"nodes.supervisor.rx_data_size must be 12..63"),
        (f"\nrx_data_size = {mc.rx_data_size}\n", "\nrx_data_size = 64\n",
         r"nodes.mc.rx_data_size must be 6..63"),
        ("\nbaud = 57600\n", "\nbaud = 57600\nrx_queue_size = 128\n",
         r"rx_queue_size is a per-node setting"),
    ):
        assert old in text, old
        bad.write_text(text.replace(old, new, 1), encoding="utf-8")
        with pytest.raises(CatalogError, match=why):
            load(bad)


def test_catalogue_rejects_a_reply_buffer_the_firmware_cannot_mask(tmp_path: Path) -> None:
    text = (PROTOCOL_DIR / "catalog.toml").read_text(encoding="utf-8")
    assert "\nmc_tx_buffer_size = 256\n" in text
    bad = tmp_path / "catalog.toml"
    bad.write_text(text.replace("\nmc_tx_buffer_size = 256\n", "\nmc_tx_buffer_size = 200\n"),
                   encoding="utf-8")
    with pytest.raises(CatalogError, match=r"mc_tx_buffer_size must be a power of two"):
        load(bad)
    bad.write_text(text.replace("\nmc_current_limit_ma = 2500\n",
                                "\nmc_current_limit_ma = 40000\n"), encoding="utf-8")
    with pytest.raises(CatalogError, match=r"mc_current_limit_ma must be an integer 1..32767"):
        load(bad)
    bad.write_text(text.replace("\nmc_kvel_default = 74634\n", "\nmc_kvel_default = 0\n"),
                   encoding="utf-8")
    with pytest.raises(CatalogError, match=r"mc_kvel_default must be an integer 1..2147483647"):
        load(bad)


# ------------------------------------------------ no letters outside the catalogue


def _letters(cat: Catalog) -> set[str]:
    return {c.cmd for node in cat.nodes.values() for c in node.commands}


def _letter(node: ast.AST, letters: set[str]) -> str | None:
    """The command letter a constant spells ("W" or b"W"), if it is one."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str | bytes):
        v = node.value.decode("latin-1") if isinstance(node.value, bytes) else node.value
        if v in letters:
            return v
    return None


def _operands(node: ast.AST) -> list[ast.AST]:
    """A node, or the elements of a tuple/list/set literal (as in `cmd in ("P", "V")`)."""
    if isinstance(node, ast.Tuple | ast.List | ast.Set):
        return list(node.elts)
    return [node]


def hard_coded_letters(source: str, letters: set[str]) -> list[tuple[int, str]]:
    """(line, letter) where code decides on a command letter literal instead of the catalogue.

    Flags letters compared with == != in / not in, used as dict keys or match-case values,
    or passed to ord(); other one-character strings (argparse's nargs="*", file modes,
    docstrings) are not decisions about commands and are left alone.
    """
    found = []
    for node in ast.walk(ast.parse(source)):
        candidates: list[ast.AST] = []
        if isinstance(node, ast.Compare) and all(
            isinstance(op, ast.Eq | ast.NotEq | ast.In | ast.NotIn) for op in node.ops
        ):
            for operand in [node.left, *node.comparators]:
                candidates += _operands(operand)
        elif isinstance(node, ast.Dict):
            candidates += [k for k in node.keys if k is not None]
        elif isinstance(node, ast.MatchValue):
            candidates.append(node.value)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            if node.func.id == "ord":
                candidates += node.args
        for cand in candidates:
            letter = _letter(cand, letters)
            if letter is not None:
                found.append((cand.lineno, letter))
    return sorted(found)


def test_command_letters_are_only_defined_in_the_catalogue() -> None:
    letters = _letters(default())
    sources = sorted(PROTOCOL_DIR.rglob("*.py"))
    assert any(p.name == "catalog.py" for p in sources)
    offenders = []
    for path in sources:
        for line, letter in hard_coded_letters(path.read_text(encoding="utf-8"), letters):
            offenders.append(f"{path.relative_to(ROOT)}:{line}: {letter!r}")
    assert not offenders, "command letters hard-coded outside catalog.toml:\n" + "\n".join(
        offenders
    )


def test_letter_check_catches_comparisons_keys_and_ord() -> None:
    letters = {"W", "P", "V", "*", "z"}
    source = (
        "if pkt.cmd == 'W':\n    pass\n"
        "if cmd in ('P', 'V'):\n    pass\n"
        "HANDLERS = {b'z': None}\n"
        "x = ord('*')\n"
        "match cmd:\n    case 'W':\n        pass\n"
    )
    assert hard_coded_letters(source, letters) == [
        (1, "W"), (3, "P"), (3, "V"), (5, "z"), (6, "*"), (8, "W"),
    ]


def test_letter_check_ignores_strings_that_are_not_command_decisions() -> None:
    letters = {"W", "*", "a", "e"}
    source = (
        '"""W is the speed command."""\n'
        "ap.add_argument('files', nargs='*')\n"
        "open(path, 'a')\n"
        "label = 'W'\n"
        "if ch == '@':\n    pass\n"
    )
    assert hard_coded_letters(source, letters) == []
