"""The signing attacks of issue 13 against a `mavquad run` child (tools/signing_attacks.py,
which prints the same list for the README): each is refused, the station is still served,
the refusals are counted once, a zero-key flood logs no line per packet, and after a
restart (stop, then kill -9) an unsigned ARM and a replay of a signed one are refused."""
from __future__ import annotations

import importlib.util
import pathlib
import sys

import pytest

pytestmark = [pytest.mark.blackbox, pytest.mark.xdist_group("signing_blackbox")]

_TOOL = pathlib.Path(__file__).resolve().parent.parent / "tools" / "signing_attacks.py"


def _tool():
    spec = importlib.util.spec_from_file_location("signing_attacks", _TOOL)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod            # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def test_every_signing_attack_fails():
    results = _tool().run(log=lambda line: None)
    assert results.pop("zero-flood-off") == "0 log lines for 1000 packets (signing off)"
    flood = results.pop("zero-flood")
    assert int(flood.split()[0]) <= 1 and flood.endswith("for 1000 packets"), flood
    sent, counted = [int(w) for w in results.pop("counted").split() if w.isdigit()]
    assert counted == sent
    assert results == {
        "replay-udp": "refused", "replay-tcp": "refused", "replay-link": "refused",
        "jam-udpout": "served", "jam-stream": "served", "setup-unsigned": "refused",
        "restart-unsigned": "refused", "restart-replay": "refused",
    }
