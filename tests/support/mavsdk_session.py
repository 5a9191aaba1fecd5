"""The common head of the MAVSDK child-process scripts of the black-box tests: MAVSDK's
C++ core owns threads that must not outlive a test, so each session runs in its own
interpreter (`python -c PREAMBLE + body URL ...`), printing one JSON line per step.

After the preamble: `sdk` connected to sys.argv[1], `system` (first autopilot or None,
already reported as step "autopilot"), `tel` and `act`, and the helpers `say(**kw)` and
`until(predicate, timeout_s)`."""

PREAMBLE = r'''
import json, math, sys, time
from mavsdk import Mavsdk, Configuration, ComponentType
from mavsdk.plugins.action import Action
from mavsdk.plugins.telemetry import Telemetry

def say(**kw):
    print(json.dumps(kw), flush=True)

def until(pred, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            v = pred()
        except Exception:
            v = None
        if v:
            return v
        time.sleep(0.05)
    return None

sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
sdk.add_any_connection(sys.argv[1])
system = sdk.first_autopilot(20.0)
say(step="autopilot", ok=system is not None)
tel, act = Telemetry(system), Action(system)
'''


def read_steps(out, rp) -> tuple[dict, str]:
    """The steps a session printed (its JSON lines, by their "step") and a report for the
    assertions: the steps, the child's stderr tail and the vehicle's (`rp`, a RunProcess)."""
    import json
    steps = {}
    for line in out.stdout.splitlines():
        if line.startswith("{"):
            d = json.loads(line)
            steps[d.pop("step")] = d
    return steps, f"{steps}\n{out.stderr[-3000:]}\n{rp.stderr[-2000:]}"
