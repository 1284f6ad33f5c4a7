"""Farm security: loopback by default, a network listener needs authentication, and a
client without credentials can neither lock nor drive a rig (zenoh usrpwd + access control,
tested on loopback)."""

from __future__ import annotations

import json

import pytest
from farm_support import free_port, needs_sim, serving

from hil.cli import main as cli_main
from hil.farm import keys
from hil.farm.client import Lock, ZenohTarget
from hil.farm.config import (
    FarmConfigError,
    Security,
    acl,
    is_loopback,
    make_config,
    open_session,
)
from hil.targets.base import StepInputs, StepOutputs


def test_every_session_has_explicit_endpoints_and_no_scouting():
    cfg = make_config("peer", listen=["tcp/127.0.0.1:7000"])
    def get(key: str) -> object:
        return json.loads(cfg.get_json(key))

    assert get("scouting/multicast/enabled") is False
    assert get("scouting/gossip/enabled") is False
    assert get("listen/endpoints") == ["tcp/127.0.0.1:7000"]
    assert get("connect/endpoints") == []


@pytest.mark.parametrize(("ep", "loop"), [("tcp/127.0.0.1:1", True), ("tcp/[::1]:1", True),
                                          ("tcp/localhost:1", True), ("tcp/0.0.0.0:1", False),
                                          ("tcp/10.1.2.3:7447", False), ("tls/lab:7447", False)])
def test_loopback_endpoints_are_told_apart(ep, loop):
    assert is_loopback(ep) is loop


def test_a_network_listener_without_authentication_is_refused():
    with pytest.raises(FarmConfigError, match="without authentication is refused"):
        make_config("peer", listen=["tcp/0.0.0.0:7447"])
    with pytest.raises(FarmConfigError, match="PROTO/HOST:PORT"):
        make_config("peer", connect=["127.0.0.1:7447"])


def test_serve_on_the_network_without_auth_exits_2_saying_why(capsys):
    assert cli_main(["farm", "serve", "--name", "open-rig", "--target", "sim",
                     "--listen", f"tcp/0.0.0.0:{free_port()}"]) == 2
    err = capsys.readouterr().err
    assert "without authentication is refused" in err
    assert "--auth-dictionary" in err


def test_the_acl_lets_only_the_lab_users_reach_the_farm():
    rules = acl(["alice"])
    assert rules["default_permission"] == "deny"
    assert rules["rules"][0]["key_exprs"] == [f"{keys.ROOT}/**"]
    assert rules["subjects"][0]["usernames"] == ["alice"]


def test_a_bad_dictionary_is_named(tmp_path):
    bad = tmp_path / "users.txt"
    bad.write_text("alice-without-password\n")
    with pytest.raises(FarmConfigError, match="users.txt:1: write one `user:password`"):
        make_config("peer", listen=["tcp/127.0.0.1:1"], security=Security(dictionary=bad))


@needs_sim
def test_without_credentials_a_client_can_neither_lock_nor_step(tmp_path):
    users = tmp_path / "users.txt"
    users.write_text("alice:wonderland\n")
    with serving("secure-1", "--target", "sim", "--auth-dictionary", str(users)) as (_p, ep):
        alice = Security(user="alice", password="wonderland")
        s = open_session("client", connect=[ep], security=alice)
        try:
            t = ZenohTarget("secure-1", session=s, owner="alice")
            t.open()
            t.step(1_000_000, StepInputs(), StepOutputs())
            t.close()
        finally:
            s.close()
        for who in (None, Security(user="alice", password="guess"),
                    Security(user="mallory", password="x")):
            with pytest.raises(FarmConfigError, match="could not open a session"):
                s = open_session("client", connect=[ep], security=who)
                try:  # never reached when the farm refuses the session
                    Lock(s, "secure-1").acquire()
                finally:
                    s.close()
