"""The operator's page in a real headless browser (Debian's Chromium through Playwright).

Four simulated slots are driven through their phases from a thread, as the station's slot
threads do; the page must show each slot's serial, phase, measurements and PASS/FAIL. Then a
real run: `hil bringup run --page 0` on three simulated boards, one faulty, and what its page
shows at the end. `BRINGUP_PAGE_SHOT=docs/img/bringup_page.png` keeps that run's screenshot
(how the one in docs/ was made).
"""

from __future__ import annotations

import json
import os
import queue
import shutil
import signal
import subprocess
import sys
import threading
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from hil.bringup.status import MeasurementView, StationStatus
from hil.bringup.web import serve

CHROMIUM = Path("/usr/bin/chromium")


def _drive(status: StationStatus, go: threading.Event) -> None:
    """Slots 0-3: scanned and powered; at `go`, the step response, then PASS (slot 2 FAIL,
    slot 3 still running)."""
    for i in range(4):
        status.update(i, state="running", serial=f"SN-{1000 + i}", phase="power and identity",
                      started=1.0e9 + i, measurements=(
                          MeasurementView("vbus", 11.9 + 0.1 * i, "V", 11.4, 12.6, "PASS"),))
    go.wait(10)
    for i in range(4):
        rise = 150.0 if i == 2 else 80.0 + i
        view = status.snapshot()[i]
        status.update(i, phase="step response", measurements=view.measurements + (
            MeasurementView("rise_ms", rise, "ms", None, 120.0,
                            "FAIL" if rise > 120 else "PASS"),))
    for i in range(3):  # slot 3 is still in its step response when the page is checked
        if i == 2:
            status.update(i, state="fail", phase=None, finished=1.0e9 + 10,
                          message="step response: rise_ms = 150 ms outside x <= 120: "
                          "check the motor connector J3")
        else:
            status.update(i, state="pass", phase=None, finished=1.0e9 + 10)


@pytest.fixture
def page():
    if not CHROMIUM.exists() or shutil.which("chromium") is None:
        pytest.skip("Chromium is not installed (/usr/bin/chromium); scripts/system-deps.sh "
                    "installs it")
    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="playwright is not installed (pyproject dev extra)")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM),
                                     args=["--no-sandbox", "--disable-gpu"])
        try:
            yield browser.new_page(viewport={"width": 1400, "height": 900})
        finally:
            browser.close()


def test_the_page_shows_every_slot_live(page, tmp_path):
    status = StationStatus(4, station="line-1")
    go = threading.Event()
    driver = threading.Thread(target=_drive, args=(status, go), daemon=True)
    with serve(status, 0) as srv:
        assert srv.url.startswith("http://127.0.0.1:")
        driver.start()
        page.goto(srv.url)
        # the first stage: every slot running, in its first phase
        page.wait_for_function("document.querySelectorAll('.slot.running').length === 4",
                               timeout=10_000)
        assert page.inner_text("#station") == "line-1"
        assert page.inner_text("#slot-1 .serial") == "SN-1001"
        assert page.inner_text("#slot-1 .phase") == "phase: power and identity"
        assert page.inner_text("#slot-1 .state") == "RUNNING"
        row = page.locator("#slot-1 tr[data-name='vbus'] td")
        assert row.all_inner_texts() == ["vbus", "12 V", "[11.4, 12.6]", "PASS"]
        go.set()
        driver.join(10)
        page.wait_for_function(
            f"document.body.dataset.version === '{status.version}'", timeout=10_000)
        assert [page.inner_text(f"#slot-{i} .state") for i in range(4)] == \
            ["PASS", "PASS", "FAIL", "RUNNING"]
        assert page.inner_text("#slot-3 .phase") == "phase: step response"
        assert page.get_attribute("#slot-2", "data-state") == "fail"
        assert "check the motor connector J3" in page.inner_text("#slot-2 .message")
        fail_row = page.locator("#slot-2 tr[data-name='rise_ms'] td").all_inner_texts()
        assert fail_row == ["rise_ms", "150 ms", "\u2264 120", "FAIL"]
        assert page.inner_text("#slot-0 .phase") == ""
        shot = tmp_path / "page.png"
        page.screenshot(path=str(shot))
        assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the station gone: the page says so and keeps the last state on screen
    page.wait_for_function("document.getElementById('stale').textContent !== ''",
                           timeout=10_000)
    assert "station not answering" in page.inner_text("#stale")
    assert page.inner_text("#slot-2 .state") == "FAIL"


def test_status_json_and_unknown_paths():
    status = StationStatus(2, station="line-2")
    status.update(1, state="running", serial="SN-7")
    with serve(status, 0) as srv:
        with urllib.request.urlopen(srv.url + "status.json", timeout=5) as r:
            data = json.load(r)
            assert r.headers["Content-Type"] == "application/json"
        assert data == status.to_json()
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(srv.url + "nope", timeout=5)
        assert err.value.code == 404
        port = srv.port
        with pytest.raises(OSError, match=f"cannot listen on 127.0.0.1:{port}"):
            serve(status, port)
    srv.close()  # idempotent
    with serve(status, port) as again:  # the port is free again
        assert again.port == port


def _lines(stream, out: queue.Queue) -> None:
    for line in stream:
        out.put(line)
    out.put(None)


def _wait_for(lines: queue.Queue, prefix: str, seen: list[str]) -> str:
    while True:
        line = lines.get(timeout=60)
        assert line is not None, f"hil bringup run ended before {prefix!r}: {seen}"
        seen.append(line)
        if line.startswith(prefix):
            return line[len(prefix):].strip()


def test_the_page_of_a_real_run_shows_every_board_at_the_end(page, tmp_path):
    """`hil bringup run --page 0`: three simulated boards, slot 2's motor leads swapped."""
    cmd = [sys.executable, "-m", "hil.cli", "bringup", "run", "--slots", "3",
           "--serial", "SN-2001", "--serial", "SN-2002", "--serial", "SN-2003",
           "--fault", "2:motor_reversed", "--batch", "P1", "--station", "line-1",
           "--out", str(tmp_path / "out"), "--page", "0", "--page-hold", "60"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=_lines, args=(proc.stdout, lines), daemon=True).start()
    seen: list[str] = []
    try:
        url = _wait_for(lines, "operator's page: ", seen)
        assert url.startswith("http://127.0.0.1:") and url.endswith("/")
        page.goto(url)  # while the slots run
        page.wait_for_function("document.querySelectorAll('.slot').length === 3 && "
                               "document.querySelectorAll('.slot.running').length === 0 && "
                               "document.querySelectorAll('.slot.idle').length === 0",
                               timeout=60_000)
        held = _wait_for(lines, "operator's page: kept up 60 s more", seen)
        assert url in held  # the run is over and the page is still there
        assert "2 of 3 board(s) passed" in "".join(seen)
        assert page.inner_text("#station") == "line-1"
        assert [page.inner_text(f"#slot-{i} .serial") for i in range(3)] == \
            ["SN-2001", "SN-2002", "SN-2003"]
        assert [page.inner_text(f"#slot-{i} .state") for i in range(3)] == \
            ["PASS", "PASS", "FAIL"]
        assert page.inner_text("#slot-2 .phase") == "phase: Motor direction"
        assert "motor's leads are swapped" in page.inner_text("#slot-2 .message")
        row = page.locator("#slot-2 tr[data-name='motor_direction'] td").all_inner_texts()
        assert row == ["motor_direction", "-1", "= 1", "FAIL"]
        assert page.inner_text("#slot-0 .message") == "all checks passed"
        ok = page.locator("#slot-0 tr[data-name='encoder_counts_per_mm'] td").all_inner_texts()
        assert ok[0] == "encoder_counts_per_mm" and ok[-1] == "PASS"
        shot = Path(os.environ.get("BRINGUP_PAGE_SHOT") or tmp_path / "page.png")
        page.screenshot(path=str(shot), full_page=True)
        assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        proc.send_signal(signal.SIGINT)  # the operator ends the hold
        assert proc.wait(timeout=20) == 1  # the boards' status: one failed
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert "Traceback" not in "".join(seen) + "".join(iter(lines.get, None))
    # the page's server went with the run: the page says so and keeps the last state
    page.wait_for_function("document.getElementById('stale').textContent !== ''",
                           timeout=10_000)
    assert page.inner_text("#slot-2 .state") == "FAIL"
