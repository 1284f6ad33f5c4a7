"""The station's status: views validated, updates from threads, listeners isolated."""

import threading

import pytest

from hil.bringup.status import MeasurementView, SlotView, StationStatus


def test_update_changes_one_slot_and_bumps_the_version():
    st = StationStatus(3, station="line-1")
    v0 = st.version
    view = st.update(1, state="running", serial="SN001", phase="LED1 alive")
    assert view.serial == "SN001" and st.version == v0 + 1
    snap = st.snapshot()
    assert [s.state for s in snap] == ["idle", "running", "idle"]
    assert st.to_json()["slots"][1]["phase"] == "LED1 alive"


def test_bad_state_slot_and_outcome_are_refused():
    st = StationStatus(2)
    with pytest.raises(ValueError, match="state 'done'"):
        st.update(0, state="done")
    with pytest.raises(IndexError, match="slot 5"):
        st.update(5, state="running")
    with pytest.raises(ValueError, match="outcome"):
        MeasurementView("x", 1, outcome="OK")
    with pytest.raises(ValueError, match="at least one slot"):
        StationStatus(0)
    assert SlotView(0).state == "idle"


def test_a_listener_that_raises_is_dropped_and_others_still_hear():
    st = StationStatus(1)
    heard = []

    def broken(view):
        raise RuntimeError("page gone")

    st.subscribe(broken)
    unsubscribe = st.subscribe(heard.append)
    st.update(0, state="running")
    st.update(0, state="pass")
    assert [v.state for v in heard] == ["running", "pass"]
    unsubscribe()
    st.update(0, state="idle")
    assert len(heard) == 2


def test_updates_from_many_threads_are_all_counted():
    st = StationStatus(8)

    def work(slot):
        for i in range(200):
            st.update(slot, state="running", phase=f"phase {i}")

    threads = [threading.Thread(target=work, args=(s,)) for s in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert st.version == 8 * 200
    assert all(v.phase == "phase 199" for v in st.snapshot())
