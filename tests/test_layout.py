"""The layout is the design (README, Design): each package imports only the packages the
table there allows, so a new engineer finds the room for a change from the folder names and
the seam between the flight controller and its host stays one-way."""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
TOP = "firmware_sim"        # the firmware's top-level modules (types, frames, params, ...)
ALLOWED = {
    "firmware_sim": {TOP},
    "firmware_sim.control": {TOP, "firmware_sim.control"},
    "firmware_sim.nav": {TOP, "firmware_sim.nav"},
    "firmware_sim.estimator": {TOP, "firmware_sim.estimator"},
    "firmware_sim.modes": {TOP, "firmware_sim.modes", "firmware_sim.nav", "firmware_sim.control"},
    "firmware_sim.commander": {TOP, "firmware_sim.commander", "firmware_sim.modes", "firmware_sim.nav",
                               "firmware_sim.control"},
    "firmware_sim.mavlink": {TOP, "firmware_sim.mavlink", "firmware_sim.commander", "firmware_sim.nav"},
    # the package's __init__ imports only the API, lazily (its names on first use)
    "mavquad": {"mavquad.api"},
    "mavquad.sim": {"firmware_sim", "mavquad.sim"},
    "mavquad.transports": {"mavquad.transports"},
    "mavquad.io": {"firmware_sim", "mavquad.io"},
    "mavquad.host": {"firmware_sim", "mavquad.host", "mavquad.sim", "mavquad.io", "mavquad.transports"},
    "mavquad.experiments": {"firmware_sim", "mavquad.experiments", "mavquad.sim", "mavquad.io",
                            "mavquad.host"},
    "mavquad.cli": {"firmware_sim", "mavquad"},
    # the Python API and the pytest plugin: a vehicle in process on the host's session and
    # loop (lockstep), or a `mavquad run` child (host/run_process); truth in firmware frames
    "mavquad.api": {"firmware_sim", "mavquad.api", "mavquad.host", "mavquad.sim", "mavquad.io",
                    "mavquad.transports"},
}
# top-level modules that build on packages below them: the facade (everything), the
# firmware's scheduler (the cascade it runs) and `python -m mavquad` (the command line)
FACADE = "firmware_sim.autopilot"
EXTRA = {"firmware_sim.firmware": {"firmware_sim.control", "firmware_sim.estimator"}, "mavquad.__main__": {"mavquad.cli"}}
# what the MAVLink layer may take from the commander: its seam, api.py, and the parameter
# names it aliases per profile
MAVLINK_FROM_COMMANDER = {"firmware_sim.commander.api", "firmware_sim.commander.param_defs"}


def modules():
    for pkg in ("firmware_sim", "mavquad"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            yield ".".join(parts), path


def package_of(mod: str, is_pkg: bool) -> str:
    parts = mod.split(".")
    if not is_pkg:
        parts = parts[:-1]
    return ".".join(parts[:2])


def imports(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names)


def owner(target: str) -> str | None:
    """The package a firmware_sim/mavquad module belongs to (a top-level firmware module
    counts as TOP)."""
    parts = target.split(".")
    if parts[0] not in ("firmware_sim", "mavquad"):
        return None
    if len(parts) == 1:
        return parts[0]
    candidate = ".".join(parts[:2])
    return candidate if candidate in ALLOWED else parts[0]


@pytest.mark.parametrize("mod, path", list(modules()), ids=lambda v: str(v) if isinstance(v, str) else "")
def test_imports_follow_the_layout(mod, path):
    pkg = package_of(mod, path.name == "__init__.py")
    allowed = (ALLOWED[pkg] or set()) | EXTRA.get(mod, set())
    host_side = pkg.startswith("mavquad")
    for target in imports(path):
        dep = owner(target)
        if dep is None or mod == FACADE:
            continue
        if host_side and (dep.startswith("firmware_sim") and "firmware_sim" in allowed
                          or dep.startswith("mavquad") and "mavquad" in allowed):
            continue                # the whole firmware (or all of mavquad) is allowed
        if pkg.startswith("firmware_sim"):
            assert not target.startswith("mavquad"), f"{mod} imports {target}: the firmware knows no host"
        if pkg == "firmware_sim.mavlink" and dep == "firmware_sim.commander":
            assert target in MAVLINK_FROM_COMMANDER, f"{mod} reaches past the seam: {target}"
        assert dep in allowed or dep == pkg, f"{mod} ({pkg}) may not import {target}"
