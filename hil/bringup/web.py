"""The operator's page: every slot of the station live (docs/bringup.md, "Operator's page").

`serve(status, port)` starts a small HTTP server (stdlib, in a daemon thread) on 127.0.0.1
that serves one page, `/`, and the station's state, `/status.json` (`StationStatus.to_json()`).
The page polls it four times a second and draws one card per slot: the board's serial number,
the phase it is in, its measurements against their limits, and PASS/FAIL in large letters.
Port 0 picks a free port; the handle's `.url` says which.

OpenHTF's own station server shows one running test per process (it warns "does not support
multiple executing tests" and shows the first), so a station with several slots, one OpenHTF
test each, gets this page instead.
"""

from __future__ import annotations

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from hil.bringup.status import StationStatus

#: the address the page listens on: this machine only
HOST = "127.0.0.1"
#: how often the page asks for the state, ms
POLL_MS = 250

PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>Bring-up station</title>
<style>
body{font-family:sans-serif;margin:0;background:#1d2127;color:#eee}
header{padding:.6em 1em;background:#2b3038;font-size:1.3em}
header .stale{color:#f0b030;font-size:.7em;margin-left:1em}
#slots{display:grid;grid-template-columns:repeat(auto-fill,minmax(20em,1fr));gap:1em;
 padding:1em}
.slot{background:#2b3038;border-radius:.5em;padding:.8em;border-top:.5em solid #555}
.slot.running{border-color:#3a7bd5}.slot.pass{border-color:#2a9d2a}
.slot.fail,.slot.error,.slot.aborted{border-color:#d03030}
.head{display:flex;justify-content:space-between;align-items:baseline}
.num{font-size:.9em;color:#aaa}.serial{font-size:1.3em;font-weight:bold}
.state{font-size:2em;font-weight:bold;text-align:center;margin:.3em 0;padding:.1em;
 border-radius:.2em;background:#444}
.pass .state{background:#2a9d2a}.fail .state,.error .state,.aborted .state{background:#d03030}
.running .state{background:#3a7bd5}
.phase{color:#ccc;min-height:1.2em}.message{color:#ffb0a0;min-height:1.2em;margin:.3em 0}
table{width:100%;border-collapse:collapse;font-size:.85em}
td{padding:.1em .3em;border-bottom:1px solid #3a3f47}td.v{text-align:right}
td.FAIL{color:#ff8070;font-weight:bold}td.PASS{color:#80e080}
</style></head>
<body><header>Station <span id="station"></span><span id="stale" class="stale"></span></header>
<div id="slots"></div>
<script>
"use strict";
const POLL_MS = __POLL_MS__;
let version = -1;
function el(tag, cls, text) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined && text !== null) e.textContent = String(text);
  return e;
}
function fmt(v) {
  if (v === null || v === undefined) return "";
  if (typeof v === "number") return String(parseFloat(v.toPrecision(5)));
  return String(v);
}
function limits(m) {
  if (m.low !== null && m.high !== null) return "[" + fmt(m.low) + ", " + fmt(m.high) + "]";
  if (m.low !== null) return "\\u2265 " + fmt(m.low);
  if (m.high !== null) return "\\u2264 " + fmt(m.high);
  return "";
}
const LABEL = {idle: "IDLE", running: "RUNNING", pass: "PASS", fail: "FAIL",
               error: "ERROR", aborted: "ABORTED"};
function card(s) {
  const c = el("div", "slot " + s.state);
  c.id = "slot-" + s.slot;
  c.dataset.state = s.state;
  const head = el("div", "head");
  head.append(el("span", "num", "slot " + s.slot), el("span", "serial", s.serial || "\\u2014"));
  c.append(head, el("div", "state", LABEL[s.state] || s.state),
           el("div", "phase", s.phase ? "phase: " + s.phase : ""),
           el("div", "message", s.message));
  const t = el("table", "measurements");
  for (const m of s.measurements) {
    const r = el("tr");
    r.dataset.name = m.name;
    r.append(el("td", "n", m.name), el("td", "v", fmt(m.value) + (m.units ? " " + m.units : "")),
             el("td", "l", limits(m)), el("td", m.outcome, m.outcome));
    t.append(r);
  }
  c.append(t);
  return c;
}
async function poll() {
  try {
    const r = await fetch("status.json", {cache: "no-store"});
    const st = await r.json();
    document.getElementById("stale").textContent = "";
    if (st.version !== version) {
      version = st.version;
      document.getElementById("station").textContent = st.station;
      document.getElementById("slots").replaceChildren(...st.slots.map(card));
      document.body.dataset.version = String(st.version);
    }
  } catch (e) {
    document.getElementById("stale").textContent = "station not answering: " + e;
  }
  setTimeout(poll, POLL_MS);
}
poll();
</script></body></html>
""".replace("__POLL_MS__", str(POLL_MS))


class PageServer:
    """A running page: `.url` to open, `.close()` to stop (idempotent)."""

    def __init__(self, server: ThreadingHTTPServer, thread: threading.Thread) -> None:
        self._server = server
        self._thread = thread
        host, port = server.server_address[:2]
        self.port = int(port)
        self.url = f"http://{HOST}:{self.port}/"
        self._closed = False

    def close(self) -> None:
        """Stop serving and release the port."""
        if self._closed:
            return
        self._closed = True
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)

    def __enter__(self) -> PageServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _handler(status: StationStatus) -> type[BaseHTTPRequestHandler]:
    page = PAGE.encode("utf-8")

    class Handler(BaseHTTPRequestHandler):
        server_version = "hil-bringup"

        def do_GET(self) -> None:  # noqa: N802 - http.server's name
            path = self.path.split("?", 1)[0]
            if path in ("/", "/index.html"):
                self._send(200, "text/html; charset=utf-8", page)
            elif path == "/status.json":
                body = json.dumps(status.to_json()).encode("utf-8")
                self._send(200, "application/json", body)
            else:
                self._send(404, "text/plain; charset=utf-8",
                           f"no page {path}; the station is at / and /status.json\n"
                           .encode())

        def _send(self, code: int, ctype: str, body: bytes) -> None:
            self.send_response(code)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
            pass  # a poll four times a second would flood the station's console

    return Handler


def serve(status: StationStatus, port: int = 0) -> PageServer:
    """Serve the operator's page for `status` on 127.0.0.1:`port` (0: a free port)."""
    try:
        server = ThreadingHTTPServer((HOST, port), _handler(status))
    except OSError as exc:
        raise OSError(exc.errno, f"operator's page: cannot listen on {HOST}:{port} "
                      f"({exc.strerror}); give another --page-port, or 0 for a free one") \
            from exc
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, name="bringup-page",
                              kwargs={"poll_interval": 0.1}, daemon=True)
    thread.start()
    return PageServer(server, thread)
