"""The operator's page in a real headless browser (Debian's Chromium through Playwright).

Four simulated slots are driven through their phases from a thread, as the station's slot
threads do; the page must show each slot's serial, phase, measurements and PASS/FAIL.
`BRINGUP_PAGE_SHOT=docs/img/bringup_page.png` keeps the final screenshot (how the one in
docs/ was made).
"""

from __future__ import annotations

import json
import os
import shutil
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
            yield browser.new_page(viewport={"width": 1400, "height": 320})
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
        shot = Path(os.environ.get("BRINGUP_PAGE_SHOT") or tmp_path / "page.png")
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
