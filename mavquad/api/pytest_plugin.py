"""mavquad's pytest plugin, registered by `pip install mavquad` (entry point `pytest11`).

Fixtures (function scope, one vehicle per test):

- `mavquad_vehicle`: a `mavquad.Vehicle` -- `mavquad run` in a child process on free
  loopback ports; connect with `mavquad_vehicle.connection_string("pymavlink")` (or
  "mavsdk", "mavproxy", "dronekit").
- `mavquad_lockstep`: a `mavquad.connect()` lockstep connection -- pymavlink's mavfile on
  an in-process vehicle on vehicle time (deterministic, faster than real time).
- `mavquad_fleet`: a `mavquad.Fleet` -- `mavquad run --count N` in a child process, N
  vehicles (sysids 1..N) each on its own free ports: `mavquad_fleet[i].connection_string()`.
  N is the marker's `count` (default 3).

Options: `--mavquad-profile ardupilot|px4` (default ardupilot), `--mavquad-speed X` (the
process vehicle's pace, default 1), `--mavquad-seed N`.  One test can ask for its own
with the marker `@pytest.mark.mavquad(profile=, speed=, seed=, home=, params=, sensors=)`
(the fleet: `count=`, `spacing_m=` instead of `params=`).  The vehicles fly as `mavquad
run` does, on realistic sensors and the estimator (arming waits about 1.2 s of vehicle
time for it); `sensors="ideal"` in the marker flies them on the true state.

Each vehicle writes a .tlog into the test's own temporary directory (pytest's
tmp_path_factory: unique per test and per xdist worker; ports come from the vehicle's
banner, never guessed, so `-n auto` is safe).  When the test fails, the tlog is kept and
named in the failure report ("mavquad tlog kept: PATH"); when it passes, it is deleted.

Importing this module imports neither pymavlink nor the vehicle: a pytest run that uses no
mavquad fixture is unaffected.
"""
from __future__ import annotations

import os
from typing import Any, Iterator

import pytest

PROFILES = ("ardupilot", "px4")        # as mavquad.api.options; kept here to stay light
DEFAULT_FLEET_SIZE = 3
_TLOGS = pytest.StashKey[list]()
_FAILED = pytest.StashKey[bool]()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("mavquad", "mavquad vehicles (mavquad_vehicle, mavquad_lockstep, "
                                       "mavquad_fleet)")
    group.addoption("--mavquad-profile", default="ardupilot", choices=PROFILES,
                    help="autopilot profile of the mavquad fixtures' vehicles [ardupilot]")
    group.addoption("--mavquad-speed", type=float, default=1.0, metavar="X",
                    help="pace of mavquad_vehicle, times real time [1]")
    group.addoption("--mavquad-seed", type=int, default=0, metavar="N",
                    help="seed of the mavquad fixtures' plant noise [0]")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "mavquad(profile=, speed=, seed=, home=, params=, sensors=, count=, spacing_m=): the "
                   "vehicle(s) of this test's mavquad_vehicle / mavquad_lockstep / mavquad_fleet")
    speed = config.getoption("mavquad_speed", 1.0)
    if speed is not None and not 0.01 <= speed <= 1000.0:
        raise pytest.UsageError(f"--mavquad-speed {speed:g}: out of range 0.01 .. 1000")


def _settings(request: pytest.FixtureRequest, lockstep: bool, fleet: bool = False) -> dict[str, Any]:
    cfg = request.config
    s: dict[str, Any] = {"profile": cfg.getoption("mavquad_profile"),
                         "seed": cfg.getoption("mavquad_seed")}
    if not lockstep:
        s["speed"] = cfg.getoption("mavquad_speed")
    if fleet:
        s["count"] = DEFAULT_FLEET_SIZE
    marker = request.node.get_closest_marker("mavquad")
    if marker is not None:
        if marker.args:
            pytest.fail("mavquad marker: keywords only, e.g. @pytest.mark.mavquad(profile='px4')",
                        pytrace=False)
        allowed = {"profile", "seed", "home", "sensors"} | (set() if lockstep else {"speed"}) | (
            {"count", "spacing_m"} if fleet else {"params"})
        ignored = ({"speed"} if lockstep else set()) | ({"params"} if fleet else {"count", "spacing_m"})
        unknown = set(marker.kwargs) - allowed - ignored
        if unknown:
            pytest.fail(f"mavquad marker: unknown keyword(s) {', '.join(sorted(unknown))} "
                        f"(use {', '.join(sorted(allowed))})", pytrace=False)
        s.update({k: v for k, v in marker.kwargs.items() if k in allowed})
    if s["profile"] not in PROFILES:
        pytest.fail(f"mavquad: unknown profile {s['profile']!r} (choose from "
                    f"{', '.join(PROFILES)})", pytrace=False)
    return s


def _log_dir(request: pytest.FixtureRequest, name: str) -> str:
    return str(request.getfixturevalue("tmp_path_factory").mktemp(name, numbered=True))


def _keep_or_drop(request: pytest.FixtureRequest, tlog: str | None) -> None:
    if tlog is None:
        return
    if request.node.stash.get(_FAILED, False):
        return                                   # named in the report by the hook below
    try:
        os.remove(tlog)
        os.rmdir(os.path.dirname(tlog))
    except OSError:
        pass


def _served(request: pytest.FixtureRequest, name: str, make, *, lockstep: bool, close,
            fleet: bool = False):
    """The body of the fixtures: make it with the test's settings (a bad one fails the test
    with one line), register its tlogs, close it after the test, keep the tlogs on failure."""
    try:
        thing = make(log_dir=_log_dir(request, name.replace("_", "-")),
                     **_settings(request, lockstep=lockstep, fleet=fleet))
    except ValueError as e:
        pytest.fail(f"{name}: {e}", pytrace=False)
    tlogs = list(thing.tlog_paths) if fleet else [thing.tlog_path]
    request.node.stash.setdefault(_TLOGS, []).extend(tlogs)
    try:
        yield thing
    finally:
        close(thing)
        for tlog in tlogs:
            _keep_or_drop(request, tlog)


@pytest.fixture
def mavquad_vehicle(request: pytest.FixtureRequest) -> Iterator[Any]:
    """A `mavquad.Vehicle` (a `mavquad run` child on free loopback ports), started,
    stopped after the test; its .tlog kept and named in the report if the test fails."""
    from mavquad.api.process import Vehicle
    yield from _served(request, "mavquad_vehicle", Vehicle, lockstep=False, close=Vehicle.stop)


@pytest.fixture
def mavquad_lockstep(request: pytest.FixtureRequest) -> Iterator[Any]:
    """A `mavquad.connect()` lockstep connection (pymavlink's mavfile on an in-process
    vehicle on vehicle time), closed after the test; its .tlog kept on failure."""
    from mavquad.api.lockstep import connect
    yield from _served(request, "mavquad_lockstep", connect, lockstep=True,
                       close=lambda c: c.close())


@pytest.fixture
def mavquad_fleet(request: pytest.FixtureRequest) -> Iterator[Any]:
    """A `mavquad.Fleet` (`mavquad run --count N` in a child on free loopback ports; N from
    the marker's `count`, default 3), stopped after the test; each vehicle's .tlog kept and
    named in the report if the test fails."""
    from mavquad.api.process import Fleet
    yield from _served(request, "mavquad_fleet", Fleet, lockstep=False, close=Fleet.stop,
                       fleet=True)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    tlogs = [t for t in item.stash.get(_TLOGS, []) if t]
    if tlogs and call.excinfo is not None and call.when in ("setup", "call"):
        item.stash[_FAILED] = True
        for t in tlogs:
            item.add_report_section(call.when, "mavquad", f"mavquad tlog kept: {t}")
    return (yield)
