#!/usr/bin/env bash
# The whole test suite: bootstrap, generated files up to date, lint, C unit tests (host build
# with -Werror), the chips' sources compiled with a 16-bit int and their resource budgets, the
# C unit tests under ASan+UBSan, Python tests (pytest; "no tests collected" fails too), the
# integration tests under interrupt-arrival fuzzing over three seeds, the firmware-on-vmcu tests
# once more against the sanitizer build, and the wheel installed outside the repository.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/system-deps.sh
scripts/bootstrap.sh
py=.venv/bin/python

echo "== generated files are up to date"
$py -m protocol.codegen --check

echo "== ruff"
.venv/bin/ruff check protocol hil tests bench fixtures

echo "== mypy"
.venv/bin/mypy

echo "== C unit tests (host, -Wall -Wextra -Werror)"
make -s -C firmware test -j"$(nproc)"

echo "== the chips' sources with a 16-bit int (avr-gcc, -Werror)"
make -s -C firmware check16 -j"$(nproc)"

echo "== RAM, stack and flash of dsPID and dsODO against their chips (fails on excess)"
make -s -C firmware budget

echo "== C unit tests (ASan+UBSan)"
make -s -C firmware SAN=1 all -j"$(nproc)"
make -s -C firmware SAN=1 test

echo "== libFuzzer on the receive path (ASan+UBSan), a short run from the corpus"
make -s -C firmware fuzz-run FUZZ_SECONDS="${FUZZ_SECONDS:-15}"

echo "== pytest"
# One worker per core (pytest-xdist), each test file whole on one worker (its module fixtures
# set up once): the wall-clock tests mostly wait, the simulator-bound ones use the cores
# meanwhile. Arguments replace this (`scripts/test.sh -n0 -x` runs in one process).
if [ $# -eq 0 ]; then
    set -- -n "$(nproc)" --dist loadfile
fi
$py -m pytest "$@"

echo "== the integration tests again under interrupt-arrival fuzzing, three seeds"
# Seeded jitter (0-3 cycles a block) and stretch (a pause of up to 100 cycles, as if an unseen
# ISR ran) move where asynchronous inputs land in the code (docs/vmcu.md "The timed mode").
# Not here: the timing-contract and kinematics tests, whose figures are exact by design.
for seed in 1 2 3; do
    HIL_ARRIVAL="jitter=3,stretch=100,seed=$seed" $py -m pytest -q -n "$(nproc)" --dist loadfile \
        tests/test_closed_loop.py tests/test_robot.py tests/test_dspid_safety.py \
        tests/test_dspid_commands.py tests/test_dspid_receive_errors.py \
        tests/test_robot_emulated.py tests/test_engine_plant.py tests/test_vmcu_resets.py \
        tests/test_dspid_startup.py tests/test_dspid_mutants.py
done

echo "== firmware-on-the-engine tests again, on the ASan+UBSan build"
HIL_BUILD=build/asan $py -m pytest -q -n "$(nproc)" --dist loadfile tests/test_vmcu_link.py tests/test_vmcu_crash.py \
    tests/test_dspid_startup.py tests/test_dspid_commands.py tests/test_dspid_receive_errors.py \
    tests/test_dspid_safety.py tests/test_closed_loop.py tests/test_engine_sync.py \
    tests/test_engine_plant.py tests/test_engine_kinematics.py tests/test_robot.py \
    tests/test_robot_emulated.py tests/test_vmcu_resets.py

echo "== the wheel: built, installed into a fresh venv outside the repository, hil and the plugin run there"
scripts/wheel-check.sh
