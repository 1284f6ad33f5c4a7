"""`hil bringup run` on rigs of the farm: a slot per free rig (`--farm`), each locked by its
slot for the run, the instruments of a simulated rig through the farm (the plant of the
client's rig, the LED latch by `read_sfr`), and a rig whose serving process dies mid-board
ends its own slot only, with ERROR."""

from __future__ import annotations

import io
import os
import signal
from types import SimpleNamespace

import pytest
from farm_support import free_rigs, needs_sim, routed_rigs

from hil.bringup import procedure
from hil.bringup.cli import InputError, plan
from hil.bringup.station import quiet_openhtf
from hil.cli import build_parser
from hil.cli import main as cli_main
from hil.farm.client import list_rigs, shared_session

pytestmark = needs_sim

# the phases the tests run (the whole procedure is `hil bringup`'s own tests'): the supply and
# the LED latch, the bus up to the ID and the version, the motor and the reference encoder
# (the plant)
CHECKS = ("power_up", "uart_receive", "chip_select_id", "firmware_version", "motor_direction")
TITLES = {procedure.CHECK_BY_ID[c].title for c in CHECKS}


@pytest.fixture(scope="module")
def farm():
    """A router and two serving processes, bf-1 and bf-2, one simulated board each."""
    with routed_rigs(("bf-1", "bf-2"), "--target", "sim") as (ep, servers):
        yield SimpleNamespace(ep=ep, servers=servers)


def _station(ep: str, tmp_path, *extra: str):
    args = build_parser().parse_args(
        ["bringup", "run", "--farm", "bf-*", "--connect", ep, "--serial", "SN-F001",
         "--serial", "SN-F002", "--out", str(tmp_path), "--batch", "F1",
         "--phase-timeout", "30", *extra])
    station = plan(args, io.StringIO())
    station.phases = [p for p in station.phases if p.name in TITLES]
    assert len(station.phases) == len(CHECKS)
    return station


def test_a_slot_per_free_rig_each_locked_for_the_run_and_both_boards_pass(farm, tmp_path):
    quiet_openhtf()
    station = _station(farm.ep, tmp_path)
    assert [c.target for c in station.slots] == [f"zenoh://bf-{i}?connect={farm.ep}"
                                                 for i in (1, 2)]
    seen: dict[str, str] = {}

    def look(view):  # while a board is measured, its rig is held by the station
        if view.phase == procedure.CHECK_BY_ID["firmware_version"].title and not seen:
            for r in list_rigs(shared_session([farm.ep])):
                seen[r["name"]] = r["state"]

    station.status.subscribe(look)
    results = station.run()
    assert [r.outcome for r in results] == ["PASS", "PASS"], [r.message for r in results]
    assert seen.get("bf-1") == "locked" or seen.get("bf-2") == "locked", seen
    # the locks went with the run
    states = {r["name"]: r["state"] for r in free_rigs("bf-*", farm.ep)}
    assert states == {"bf-1": "free", "bf-2": "free"}


def test_farm_slots_are_checked_before_anything_runs(farm, tmp_path, capsys):
    with pytest.raises(InputError, match="only 2 free rig"):
        _station(farm.ep, tmp_path, "--slots", "3")
    assert cli_main(["bringup", "run", "--farm", "none-*", "--connect", farm.ep, "--serial",
                     "SN-F001", "--out", str(tmp_path)]) == 2
    assert "--farm none-*: no free rig matches" in capsys.readouterr().err
    assert cli_main(["bringup", "run", "--farm", "--target", "/dev/ttyUSB0", "--connect",
                     farm.ep, "--serial", "SN-F001", "--out", str(tmp_path)]) == 2
    assert "drop --target" in capsys.readouterr().err


def test_a_rig_that_dies_mid_board_ends_its_slot_with_error_and_the_other_passes(farm,
                                                                                tmp_path):
    quiet_openhtf()
    station = _station(farm.ep, tmp_path)
    motor = procedure.CHECK_BY_ID["motor_direction"].title
    killed: list[int] = []

    def kill(view):
        if view.slot == 1 and view.phase == motor and not killed:
            server = farm.servers["bf-2"]
            killed.append(server.pid)
            os.kill(server.pid, signal.SIGKILL)

    station.status.subscribe(kill)
    good, dead = station.run()
    assert killed
    assert good.outcome == "PASS", good.message
    assert dead.outcome == "ERROR" and dead.failed_phase == motor, dead.message
    assert "bf-2" in dead.message
