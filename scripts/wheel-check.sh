#!/usr/bin/env bash
# The rig as a user installs it (docs/packaging.md): build the wheel from this checkout,
# install it into a fresh virtual environment in a temporary folder outside the repository
# (its dependencies from the package index), and from a temporary working folder run
# `hil --version`, `hil --help`, a short `hil demo`, `hil run photo2_step`, a short
# `hil fuzz` and a small pytest file on the plugin's fixtures (--hil-target sim). Nothing of
# the checkout is on the path there, so everything comes from the wheel.
#
#   scripts/wheel-check.sh            (after scripts/bootstrap.sh: reuses build/host)
#   KEEP=1 scripts/wheel-check.sh     keep the temporary folder and say where it is
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || { echo "wheel-check: no .venv: run scripts/bootstrap.sh first" >&2
                             exit 1; }
t0=$(date +%s%N)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/hil-wheel-check.XXXXXX")
case "$tmp/" in
    "$repo"/*) echo "wheel-check: $tmp is inside the repository; set TMPDIR elsewhere" >&2
               exit 1 ;;
esac
if [ -n "${KEEP:-}" ]; then
    echo "wheel-check: keeping $tmp" >&2
else
    trap 'rm -rf "$tmp"' EXIT
fi
# One line per step with the seconds since the start.
step() {
    local ms=$((($(date +%s%N) - t0) / 1000000))
    printf 'wheel-check: %-44s %4d.%d s\n' "$1" $((ms / 1000)) $((ms % 1000 / 100))
}

# The build step compiles the firmware's host build into build/host (make: only what is stale).
"$repo/.venv/bin/python" -m pip wheel -q --no-deps -w "$tmp/dist" "$repo" >&2
wheels=("$tmp"/dist/dsnavcon_hil-*.whl)
[ ${#wheels[@]} -eq 1 ] || { echo "wheel-check: expected one wheel, got: ${wheels[*]}" >&2; exit 1; }
wheel=${wheels[0]}
case "$(basename "$wheel")" in
    *-py3-none-any.whl) echo "wheel-check: $wheel is tagged pure Python; it carries programs" >&2
                        exit 1 ;;
esac
step "built $(basename "$wheel")"

"$PY" -m venv "$tmp/venv"
# --no-compile: byte-compiling every dependency (numpy, matplotlib, rerun) takes longer than
# the checks; what runs is compiled when imported.
"$tmp/venv/bin/python" -m pip install -q --no-compile "$wheel" pytest >&2
step "installed into a fresh venv"

work="$tmp/work"
mkdir -p "$work"
cd "$work"
bin="$tmp/venv/bin"
want=$("$bin/python" -c 'import importlib.metadata as m; print(m.version("dsnavcon-hil"))')
got=$("$bin/hil" --version)
[ "$got" = "hil $want" ] || { echo "wheel-check: hil --version said '$got', want 'hil $want'" >&2
                              exit 1; }
# The installed package, not the checkout, and its packaged fixtures and programs.
"$bin/python" - "$repo" <<'EOF'
import sys
from pathlib import Path

import hil
from hil import fixtures, locations
from hil.engine.process import build_dir

repo = Path(sys.argv[1])
pkg = Path(hil.__file__).resolve().parent
assert repo not in pkg.parents, f"hil imported from the checkout: {pkg}"
assert locations.checkout() is None, locations.checkout()
assert fixtures.root() == pkg / "_data" / "fixtures", fixtures.root()
assert build_dir() == pkg / "_data" / "host", build_dir()
assert "photo2_step" in fixtures.known("scenarios"), fixtures.known("scenarios")
EOF
"$bin/hil" --help >/dev/null
step "hil --version, --help, the package's files"

"$bin/hil" demo --fuzz-cases 200 --robot-side 500 --no-progress --out demo >demo.log 2>&1 \
    || { cat demo.log >&2; exit 1; }
for f in report.txt photo2_step.png run.mcap fuzz.json robot.mcap; do
    [ -s "demo/$f" ] || { cat demo.log >&2; echo "wheel-check: hil demo wrote no $f" >&2; exit 1; }
done
step "hil demo (200 fuzz cases, 500 mm square)"

"$bin/hil" run photo2_step --no-progress --no-plot >run.log 2>&1 || { cat run.log >&2; exit 1; }
step "hil run photo2_step"

"$bin/hil" fuzz --cases 300 --jobs 1 --out fuzz >fuzz.log 2>&1 || { cat fuzz.log >&2; exit 1; }
grep -q "300 cases in" fuzz.log || { cat fuzz.log >&2; echo "wheel-check: no fuzz summary" >&2
                                     exit 1; }
step "hil fuzz (300 cases)"

cat >test_installed.py <<'EOF'
"""The rig's pytest plugin, installed from the wheel: its fixtures on the simulator."""


def test_the_controller_holds_a_speed(rig, mc, limits):
    assert mc.id == "1" and mc.version()
    mc.set_speed(200)
    rig.run_ms(1200)
    tol = limits["closed_loop"]["speed_error"]
    polls = mc.polls[-20:]
    err = sum(p.speed for p in polls) / len(polls) - 200
    assert tol.check(err), f"speed error {err:.1f} mm/s, limit {tol.describe()}"
    assert mc.read_status() == 0
EOF
"$bin/python" -m pytest -q -p no:cacheprovider --hil-target sim test_installed.py >pytest.log \
    2>&1 || { cat pytest.log >&2; exit 1; }
grep -q "1 passed" pytest.log || { cat pytest.log >&2; exit 1; }
step "pytest --hil-target sim on the plugin"
echo "wheel-check: ok, $(basename "$wheel") works installed outside the repository"
