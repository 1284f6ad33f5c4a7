"""`python -m protocol`: the encode/decode/catalog contracts and their error reports."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from protocol import mc, supervisor
from protocol.catalog import default
from protocol.decoder import FAULTS, ReferenceDecoder
from protocol.packet import MAX_DATA, Packet

ROOT = Path(__file__).resolve().parent.parent
CAT = default()
TICK = CAT.tick_us


def cli(*args: str, stdin: bytes = b"") -> subprocess.CompletedProcess:
    """Run the tool as users do; text stdout/stderr."""
    return subprocess.run(
        [sys.executable, "-m", "protocol", *args],
        input=stdin,
        capture_output=True,
        cwd=ROOT,
        check=False,
    )


def out_lines(r: subprocess.CompletedProcess) -> list[str]:
    return r.stdout.decode().splitlines()


def fails(r: subprocess.CompletedProcess, *needles: str) -> str:
    """Assert exit status 2 with every needle in stderr; returns stderr."""
    err = r.stderr.decode()
    assert r.returncode == 2, (r.returncode, err)
    for n in needles:
        assert n in err, (n, err)
    return err


def reference_json(data: bytes, node=None) -> list[str]:
    d = ReferenceDecoder() if node is None else ReferenceDecoder(node=node[0], node_id=node[1])
    return [e.to_json() for e in d.feed(data)]


# ---------------------------------------------------------------------------- encode


def test_encode_prints_the_packet_as_lowercase_hex():
    r = cli("encode", "--id", "1", "--cmd", "W", "--data-hex", "012C")
    assert r.returncode == 0
    assert out_lines(r) == [Packet("1", "W", b"\x01\x2c").encode().hex()]


def test_encode_without_data_gives_a_cmdlen_1_packet():
    assert out_lines(cli("encode", "--id", "0", "--cmd", "H")) == [Packet("0", "H").encode().hex()]


def test_encode_takes_unprintable_id_and_cmd_as_0x_bytes():
    r = cli("encode", "--id", "0x05", "--cmd", "0xff")
    assert out_lines(r) == [Packet(5, 0xFF).encode().hex()]


def test_typed_encode_goes_through_the_catalogue():
    r = cli("encode", "--node", "mc", "--id", "1", "--cmd", "W", "--field", "speed=300")
    assert out_lines(r) == [mc.SetSpeed(speed=300).encode(id="1").hex()]


def test_typed_encode_takes_char_int_and_hex_bytes_fields_and_command_names():
    r = cli(
        "encode",
        "--node",
        "supervisor",
        "--id",
        "2",
        "--cmd",
        "set_step",
        "--field",
        "index=0x0f",
        "--field",
        "primitive=o",
        "--field",
        "p1=-5",
        "--field",
        "p2=7",
    )
    want = supervisor.SetStep(index=15, primitive="o", p1=-5, p2=7).encode(id="2").hex()
    assert out_lines(r) == [want]
    cells = bytes(range(25))
    r = cli(
        "encode",
        "--node",
        "supervisor",
        "--id",
        "2",
        "--cmd",
        "$",
        "--reply",
        "--field",
        "row=3",
        "--field",
        "x_shift=4",
        "--field",
        "y_shift=5",
        "--field",
        f"cells={cells.hex()}",
    )
    assert out_lines(r) == [supervisor.ReadMapRowReply(3, 4, 5, cells).encode(id="2").hex()]


def test_typed_encode_takes_ascii_text_for_ascii_fields():
    r = cli(
        "encode",
        "--node",
        "mc",
        "--id",
        "1",
        "--cmd",
        "R",
        "--reply",
        "--field",
        "version=dsPID 1.2",
    )
    assert out_lines(r) == [mc.ReadVersionReply(version="dsPID 1.2").encode(id="1").hex()]


def test_typed_encode_checks_data_hex_against_the_catalogue():
    r = cli("encode", "--node", "mc", "--id", "1", "--cmd", "W", "--data-hex", "012c")
    assert out_lines(r) == [mc.SetSpeed(speed=300).encode(id="1").hex()]
    fails(
        cli("encode", "--node", "mc", "--id", "1", "--cmd", "W", "--data-hex", "01"),
        "--data-hex",
        "data is 1 bytes; it must be exactly 2",
    )


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--cmd", "X"], ["--cmd X", "mc has no command 'X'", "W (set_speed)"]),
        (["--cmd", ""], ["--cmd", "not one"]),
        (["--cmd", "W"], ["missing field 'speed'", "add --field"]),
        (["--cmd", "W", "--field", "speed=1", "--field", "speed=2"], ["#2", "given twice"]),
        (["--cmd", "H", "--field", "speed=1"], ["has no field 'speed'", "fields: none"]),
        (["--cmd", "W", "--field", "sped=1"], ["#1 'sped=1'", "no field 'sped'", "speed"]),
        (["--cmd", "W", "--field", "speed=1000"], ["'speed' = 1000", "-999..999"]),
        (["--cmd", "W", "--field", "speed=fast"], ["'fast' is not an integer"]),
        (["--cmd", "W", "--field", "speed"], ["expected NAME=VALUE"]),
        (["--cmd", "I", "--field", "new_id=9"], ["'new_id' = '9'", "12345678"]),
        (["--cmd", "W", "--reply"], ["'W' (set_speed) has no reply"]),
        (["--cmd", "W", "--field", "speed=1", "--data-hex", "0001"], ["not both"]),
    ],
)
def test_bad_typed_encode_input_exits_2_with_a_useful_message_and_no_output(args, needles):
    r = cli("encode", "--node", "mc", "--id", "1", *args)
    fails(r, *needles)
    assert r.stdout == b""


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--id", "1", "--cmd", "W", "--data-hex", "01x2"], ["--data-hex", "'x' at position 2"]),
        (["--id", "1", "--cmd", "W", "--data-hex", "012"], ["odd number of hex digits (3)"]),
        (["--id", "12", "--cmd", "W"], ["--id", "'12' is not one character"]),
        (["--id", "1", "--cmd", "W", "--field", "speed=1"], ["--field needs --node"]),
        (["--id", "1", "--cmd", "z", "--data-hex", "00" * (MAX_DATA + 1)], ["at most 63"]),
        (["--id", "1"], ["--cmd"]),
        (["--id", "1", "--cmd", "W", "--node", "dsodo"], ["invalid choice: 'dsodo'"]),
    ],
)
def test_bad_raw_encode_input_exits_2_with_a_useful_message_and_no_output(args, needles):
    r = cli("encode", *args)
    fails(r, *needles)
    assert r.stdout == b""


# ---------------------------------------------------------------------------- decode


STREAM = (
    b"xy"
    + mc.SetSpeed(speed=300).encode(id="1")
    + b"@1W\x03\x01\x2c\x00"
    + b"@1W\x00"
    + mc.ReadAll().encode(id="2")
    + mc.ReadAllReply(1, 2, 3).encode(id="2")
    + Packet("1", "?", b"").encode()
    + Packet("0", "W", b"\x01").encode()
)


def test_decode_json_prints_the_reference_events_for_hex_and_for_raw_stdin():
    want = reference_json(STREAM)
    assert out_lines(cli("decode", "--hex", STREAM.hex(), "--json")) == want
    assert out_lines(cli("decode", "--json", stdin=STREAM)) == want
    spaced = " ".join(STREAM.hex()[i : i + 6] for i in range(0, len(STREAM) * 2, 6))
    assert out_lines(cli("decode", "--hex", spaced, "--json")) == want


def test_decode_as_a_node_adds_layer_4():
    r = cli("decode", "--node", "mc", "--id", "1", "--json", stdin=STREAM)
    lines = out_lines(r)
    assert lines == reference_json(STREAM, ("mc", "1"))
    names = [json.loads(line).get("name") for line in lines]
    assert "unknown_command" in names and "parse_incomplete" in names


def test_decode_of_a_big_capture_prints_one_line_per_packet():
    data = mc.SetSpeed(speed=-7).encode(id="1") * 50_000
    r = cli("decode", "--json", stdin=data)
    lines = out_lines(r)
    assert len(lines) == 50_000
    assert json.loads(lines[-1])["offset"] == len(data) - 7


def test_decode_table_names_payload_fields_when_a_node_is_given():
    table = cli("decode", "--node", "mc", stdin=STREAM).stdout.decode()
    assert "set_speed request: speed=300 mm/s" in table
    assert "read_all reply: speed=1 mm/s current=2 mA counts=3 counts" in table
    assert "read_all request: (no data)" in table
    assert "checksum" in table and "buffer_overflow" in table
    assert "(no mc command '?')" in table


def test_decode_table_says_when_request_and_reply_meanings_are_both_possible():
    data = Packet("1", "R", b"").encode() + Packet("1", "z", b"hi").encode()
    table = cli("decode", "--node", "mc", stdin=data).stdout.decode()
    assert "read_version: ambiguous (fits both request and reply)" in table
    table = cli("decode", "--node", "supervisor", stdin=data).stdout.decode()
    assert "echo request or reply: payload=6869" in table


def test_decode_table_reports_a_stream_that_ends_inside_a_packet():
    table = cli("decode", "--hex", "40315703").stdout.decode()
    assert "end of input inside a packet opened at offset 0" in table


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--hex", "4g"], ["--hex", "'g' at position 1"]),
        (["--hex", "40", "--timed"], ["--timed reads JSON lines from stdin"]),
        (["--id", "1"], ["--id needs --node"]),
        (["--node", "mc", "--json"], ["--node mc without --id", "add --id"]),
        (["--node", "mc", "--id", "12"], ["--id", "not one character"]),
    ],
)
def test_bad_decode_arguments_exit_2(args, needles):
    r = cli("decode", *args)
    fails(r, *needles)
    assert r.stdout == b""


# ---------------------------------------------------------------------------- decode --timed


def timed(*lines: dict) -> bytes:
    return "".join(json.dumps(line) + "\n" for line in lines).encode()


def test_timed_decode_applies_ticks_and_faults_and_stamps_every_event():
    good = mc.SetSpeed(speed=300).encode(id="1")
    stdin = timed(
        {"t_us": 1500, "hex": good.hex()},
        {"t_us": 1600, "hex": "403157"},
        {"t_us": 9000},
        {"t_us": 9100, "fault": "framing", "hex": "55"},
        {"t_us": 9200, "hex": "4031"},
        {"t_us": 9200, "fault": "overrun"},
        {"t_us": 9300, "fault": "rx_queue_overflow"},
    )
    ref = ReferenceDecoder()
    want = ref.feed(good, 1500) + ref.feed(b"@1W", 1600) + ref.advance(9000)
    want += ref.fault("framing", 9100) + ref.feed(b"@1", 9200) + ref.fault("overrun", 9200)
    want += ref.fault("rx_queue_overflow", 9300)
    lines = out_lines(cli("decode", "--timed", "--json", stdin=stdin))
    assert lines == [e.to_json() for e in want]
    # The packet opened at 1600 times out on the fifth tick after it, at 6000.
    assert json.loads(lines[1]) == {
        "event": "error",
        "offset": 7,
        "t_us": 6000,
        "code": -2,
        "name": "timeout",
    }
    assert [json.loads(x)["name"] for x in lines[2:]] == list(FAULTS)


def test_timed_decode_prints_the_events_before_an_input_error_then_exits_2():
    good = mc.SetSpeed(speed=300).encode(id="1").hex()
    stdin = timed({"t_us": 1000, "hex": good}, {"t_us": 2000, "hex": good}) + b"{oops\n"
    r = cli("decode", "--timed", "--json", stdin=stdin)
    fails(r, "line 3: not valid JSON")
    assert [json.loads(x)["offset"] for x in out_lines(r)] == [0, 7]


@pytest.mark.parametrize(
    ("lines", "needles"),
    [
        ([{"t_us": 5}, {"t_us": 4}], ["line 2", "before the previous line's 5"]),
        ([{"hex": "40"}], ["line 1", '"t_us" is missing']),
        ([{"t_us": -1}], ["non-negative integer"]),
        ([{"t_us": 1.5}], ["non-negative integer"]),
        ([{"t_us": 1, "hex": "4"}], ['line 1: "hex"', "odd number"]),
        ([{"t_us": 1, "hex": 64}], ['"hex" must be a string']),
        ([{"t_us": 1, "fault": "parity"}], ["unknown fault 'parity'", "framing, overrun"]),
        ([{"t_us": 1, "fault": "framing"}], ["exactly one byte", "got 0"]),
        ([{"t_us": 1, "fault": "framing", "hex": "4040"}], ["exactly one byte", "got 2"]),
        ([{"t_us": 1, "fault": "overrun", "hex": "40"}], ["overrun fault carries no bytes"]),
        ([{"t_us": 1, "bytes": "40"}], ["unknown key 'bytes'"]),
        ([[1, 2]], ["expected a JSON object"]),
    ],
)
def test_bad_timed_lines_are_reported_with_their_line_number(lines, needles):
    fails(cli("decode", "--timed", "--json", stdin=timed(*lines)), *needles)


def test_timed_table_has_a_time_column():
    stdin = timed({"t_us": 1500, "hex": mc.Halt().encode(id="1").hex()})
    lines = out_lines(cli("decode", "--timed", "--node", "mc", "--id", "1", stdin=stdin))
    assert "t_us" in lines[0]
    assert "1500" in lines[1] and "halt request" in lines[1]


# ---------------------------------------------------------------------------- catalog


def test_catalog_json_lists_every_command_status_and_constant():
    doc = json.loads(cli("catalog", "--json").stdout)
    assert doc["constants"] == CAT.constants
    assert [s["code"] for s in doc["statuses"]] == [s.code for s in CAT.statuses]
    for key, node in CAT.nodes.items():
        listed = doc["nodes"][key]["commands"]
        assert [c["cmd"] for c in listed] == [c.cmd for c in node.commands]
        assert [c["request_length"] for c in listed] == [c.request_length for c in node.commands]
    (set_speed,) = [c for c in doc["nodes"]["mc"]["commands"] if c["cmd"] == "W"]
    speed = set_speed["request"][0]
    assert (speed["name"], speed["min"], speed["max"]) == ("speed", -999, 999)
    assert speed["unit"] == "mm/s"


def test_catalog_for_one_node_lists_only_that_node():
    text = cli("catalog", "--node", "mc").stdout.decode()
    for c in CAT.nodes["mc"].commands:
        assert c.name in text
    assert "read_map_row" not in text
    assert "speed (int16 mm/s -999..999)" in text
    assert "timeout" in text and "max_rx_buff" in text
