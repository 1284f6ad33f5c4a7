"""`hil farm watch RIG -o run.mcap`: a remote rig's telemetry in the layout of every other
capture (hil/capture), read back by `hil decode` and `hil stats`, with the loss and reorder
counts in the file's metadata."""

from __future__ import annotations

import json
import signal
import time
from types import SimpleNamespace

import pytest
from farm_support import Proc, hil, needs_sim, serving

from hil.capture import reading
from hil.cli import main as cli_main
from hil.farm import keys
from hil.farm.capture import METADATA
from hil.farm.client import ZenohTarget, query
from hil.farm.config import open_session
from hil.targets.rig import Rig

pytestmark = needs_sim


@pytest.fixture(scope="module")
def farm():
    with serving("cap-1", "--target", "sim", "--mcs", "2") as (proc, ep):
        yield SimpleNamespace(proc=proc, ep=ep)


def test_a_recording_of_a_remote_rig_reads_as_any_capture(farm, tmp_path, capsys):
    out = tmp_path / "run.mcap"
    rec = Proc(hil("farm", "watch", "cap-1", "-o", str(out), "--connect", farm.ep))
    assert rec.first == {"recording": str(out), "rig": "cap-1", "streams": list(keys.STREAMS)}
    session = open_session("client", connect=[farm.ep])
    try:
        time.sleep(0.5)  # the subscriptions reach the serving process
        before = query(session, keys.info("cap-1"))["seq"]
        with Rig(ZenohTarget("cap-1", session=session), plant="rino") as rig:
            rig.start(assign_ids="12")
            version = rig.mcs[0].version()
            rig.set_speed(rig.mcs[0], 200)
            rig.run_ms(100)
        after = query(session, keys.info("cap-1"))["seq"]
    finally:
        session.close()
    time.sleep(1.0)  # the last messages reach the recorder
    rec.p.send_signal(signal.SIGINT)
    assert rec.p.wait(20) == 128 + signal.SIGINT, "".join(rec.stderr)

    meta = reading.metadata(out)
    farm_meta = meta[METADATA]
    assert farm_meta["rig"] == "cap-1" and farm_meta["lost"] == "0"
    sent = {s: after[s] - before.get(s, 0) for s in keys.STREAMS}
    for stream in ("uart", "pins", "pwm"):
        assert sent[stream] > 0
        assert farm_meta[f"{stream}.received"] == str(sent[stream]), (stream, farm_meta)
    assert meta["dsnavcon.run"]["clock"] == "virtual"
    topics = {t for t, _m in reading.channels(out)}
    assert {"/bus/uart1/request/raw", "/bus/uart1/reply/raw"} <= topics, topics
    assert {"/node/mc1/pins", "/node/mc1/pwm"} <= topics, topics

    assert cli_main(["decode", str(out), "--cmd", "R", "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert {r["direction"] for r in rows} == {"request", "reply"}, rows
    assert cli_main(["stats", str(out), "--json"]) == 0
    stats = {(s["bus"], s["direction"]): s for s in json.loads(capsys.readouterr().out)}
    for direction in ("request", "reply"):
        st = stats[("uart1", direction)]
        assert st["bytes"] > 0 and st["packets"] and not st["errors"], st
    assert version.startswith("dsPID")


def test_watch_to_a_file_names_what_is_wrong(farm, tmp_path, capsys):
    assert cli_main(["farm", "watch", "cap-1", "-o", str(tmp_path / "no" / "x.mcap"),
                     "--connect", farm.ep]) == 2
    assert "give a file in an existing folder" in capsys.readouterr().err
    assert cli_main(["farm", "watch", "nobody", "-o", str(tmp_path / "x.mcap"),
                     "--connect", farm.ep]) == 1
    assert "'nobody' did not answer" in capsys.readouterr().err


def test_a_watch_killed_into_an_existing_file_leaves_that_file_whole(farm, tmp_path):
    """-o onto a finished recording: the new one is written beside it and replaces it only when
    it ends well, so a SIGKILL keeps the old file byte for byte (a NAME.*.partial stays)."""
    out = tmp_path / "run.mcap"
    old = b"an earlier recording the user keeps\n" * 100
    out.write_bytes(old)
    rec = Proc(hil("farm", "watch", "cap-1", "-o", str(out), "--connect", farm.ep))
    assert rec.first["recording"] == str(out)
    time.sleep(0.5)
    rec.p.kill()
    rec.p.wait(20)
    assert out.read_bytes() == old
    assert [p.name.endswith(".partial") for p in tmp_path.iterdir() if p != out] == [True]

    # a watch that ends well replaces it, with its mode
    out.chmod(0o640)
    rec = Proc(hil("farm", "watch", "cap-1", "-o", str(out), "--connect", farm.ep,
                   "--seconds", "0.5"))
    assert rec.p.wait(20) == 0, "".join(rec.stderr)
    assert METADATA in reading.metadata(out)
    assert out.stat().st_mode & 0o777 == 0o640
