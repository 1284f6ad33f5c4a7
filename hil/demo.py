"""`hil demo` and `hil run`: a closed-loop run on the simulator with a report, a plot, a capture.

The demo brings up two motor controllers on one bus (ID assignment under chip select), runs
the seed's Photo 2 step (fixtures/scenarios/photo2_step.toml) on the bench plant, and writes
into --out (default out/demo/): report.txt (and report.json with --json), step_response.png
(speed setpoint, measured speed and PWM against time) and run.mcap when hil/capture is there.
`hil run SCENARIO` does the same for any scenario file.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hil.capture import run_data
from hil.capture.rerun_view import write_rrd
from hil.emulators.heartbeat import Heartbeat
from hil.engine.bench import Bench
from hil.fuzz import campaign
from hil.report import Limits, Measurement, Record, render_table
from hil.scenario import Scenario, ScenarioError, run_scenario
from hil.targets import make_target
from hil.targets.base import NS_PER_MS, PLANT
from hil.targets.capture_observer import CaptureObserver
from hil.targets.observer import RigObserver
from hil.targets.rig import Rig

DEFAULT_OUT = Path("out/demo")


def _capture(out: Path, target_desc: str, scenario: str) -> RigObserver:
    return CaptureObserver(out / "run.mcap", metadata={"target": target_desc, "scenario": scenario})


def _rerun_view(mcap: Path) -> Path:
    """Turn the capture into a rerun recording next to it (virtual-time timeline)."""
    rrd = mcap.with_suffix(".rrd")
    write_rrd(run_data.load(mcap), rrd)
    return rrd


def plot_run(rig: Rig, path: Path, title: str) -> Path:
    """PNG of the run: setpoint, measured speed (A polls), true speed, and PWM duty."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = rig.trace
    n = len(rig.mcs)
    fig, axes = plt.subplots(n, 1, figsize=(10, 3.2 * n), sharex=True, squeeze=False)
    for i, mc in enumerate(rig.mcs):
        ax = axes[i][0]
        ax.plot(tr.t_ms, tr.setpoint[i], color="0.4", ls="--", lw=1, label="setpoint (W)")
        ax.plot(tr.t_ms, tr.speed[i], color="tab:green", lw=0.8, alpha=0.7, label="plant speed")
        polls = mc.polls
        ax.plot([p.t_ns / NS_PER_MS for p in polls], [p.speed for p in polls], ".",
                color="tab:blue", ms=3, label="measured (A poll)")
        ax.set_ylabel(f"{mc.name} speed, mm/s")
        ax.grid(alpha=0.3)
        pwm = ax.twinx()
        pwm.plot(tr.t_ms, [d * 100 for d in tr.duty[i]], color="tab:red", lw=0.7, alpha=0.6)
        pwm.set_ylabel("PWM duty, %", color="tab:red")
        pwm.set_ylim(0, 100)
        if i == 0:
            ax.legend(loc="upper left", fontsize=8)
    axes[-1][0].set_xlabel("virtual time, ms")
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _progress(total_ms: int, enabled: bool):
    if not enabled:
        return None, None
    from tqdm import tqdm

    # disable=None: a bar on a terminal, nothing when stderr is a file or a pipe (CI logs).
    bar = tqdm(total=total_ms, unit="ms", desc="virtual time", leave=False, file=sys.stderr,
               disable=None)
    return bar, bar.update


def run(
    scenario_name: str,
    *,
    target_spec: str = "sim",
    out: Path = DEFAULT_OUT,
    plot: bool = True,
    capture: bool = True,
    progress: bool = True,
    id_check: bool = True,
    fuzz_cases: int = 0,
    bench: str | None = None,
) -> Record:
    """Run one scenario on a fresh rig (on `bench`, a bench file, when given); write the
    outputs into `out`; return the record."""
    scenario = Scenario.load(scenario_name)
    if bench is not None and target_spec != "sim":
        raise ScenarioError(f"--bench {bench}: a bench file runs on the sim target only")
    if bench is not None:
        Bench.load(bench)  # a bad bench file is refused before anything is written
    out.mkdir(parents=True, exist_ok=True)
    opts = ({"bench": bench} if bench else {"mcs": scenario.mcs}) if target_spec == "sim" else {}
    target = make_target(target_spec, **opts)
    observers = []
    cap = _capture(out, target.description, scenario.name) if capture else None
    if cap is not None:
        observers.append(cap)
    rig = Rig(
        target,
        plant=scenario.plant if target.has(PLANT) else None,
        heartbeat=Heartbeat(jitter_ns=scenario.heartbeat_jitter_ns),
        observers=observers,
        trace=True,
    )
    bar = None
    try:
        if len(rig.mcs) < scenario.mcs:
            raise ScenarioError(f"{scenario.name} needs {scenario.mcs} controller(s); "
                                f"{target.description} has {len(rig.mcs)}")
        rig.start(assign_ids="12"[: len(rig.mcs)])
        pre: list[Measurement] = []
        if id_check:
            pre.append(_ids_answer(rig))
        bar, update = _progress(scenario.duration_ms, progress)
        record = run_scenario(scenario, rig, limits=Limits.load(), progress=update)
    finally:
        if bar is not None:
            bar.close()
        rig.close()
        if cap is not None:
            cap.close()
    artifacts = {}
    if plot and rig.trace is not None and rig.trace.t_ms:
        title = scenario.doc or scenario.name
        artifacts["plot"] = plot_run(rig, out / f"{scenario.name}.png", title)
    if cap is not None:
        artifacts["capture"] = cap.path
        artifacts["rerun"] = _rerun_view(cap.path)
    post: list[Measurement] = []
    if fuzz_cases:
        post.append(_fuzz(out, fuzz_cases, progress))
        artifacts["fuzz"] = out / "fuzz.json"
    measurements = tuple(pre) + record.measurements + tuple(post)
    return Record(record.name, measurements, record.meta, artifacts)


def _fuzz(out: Path, cases: int, progress: bool) -> Measurement:
    """A short fault-injection campaign on one simulated controller: every case must pass."""
    result = campaign.run(
        campaign.Config(
            cases=cases, seed=1, reproducers=out / "reproducers", progress=progress
        )
    )
    summary = result.to_json()
    (out / "fuzz.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return Measurement(
        "fuzz_failed_cases",
        result.failed,
        f"of {result.cases}",
        0,
        0,
        result.failed == 0 and result.cases == cases,
        {"faults": len(summary["faults"]), "cases_per_s": summary["cases_per_s"]},
    )


def _ids_answer(rig: Rig) -> Measurement:
    """Every controller answers `e` under its new ID (the ID assignment worked)."""
    answered = 0
    for mc in rig.mcs:
        try:
            mc.read_status()
            answered += 1
        except AssertionError:
            pass
    n = len(rig.mcs)
    return Measurement("ids_assigned", answered, "of " + str(n), n, n, answered == n,
                       {"ids": "".join(mc.id for mc in rig.mcs)})


def write_report(record: Record, out: Path, as_json: bool) -> str:
    """Write report.txt (and report.json); return the table text."""
    table = render_table(record)
    (out / "report.txt").write_text(table + "\n", encoding="utf-8")
    if as_json:
        (out / "report.json").write_text(record.to_json() + "\n", encoding="utf-8")
    return table
