"""Random API call sequences (with NaN, inf and huge values) never raise, always answer
None or a reason string, and never hand the cascade a non-finite setpoint."""
import math

from hypothesis import given, settings, strategies as st

from firmware_sim.commander.api import MODES
from firmware_sim.types import AttitudeSetpoint, PositionSetpoint
from support.commander_rig import Rig

num = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-50, 50))
opt_num = st.one_of(st.none(), num)
vec = st.one_of(st.none(), st.tuples(num, num, num))

calls = st.one_of(
    st.tuples(st.just("arm"), st.booleans()),
    st.tuples(st.just("disarm"), st.booleans()),
    st.tuples(st.just("set_mode"), st.sampled_from(MODES + ("ACRO", ""))),
    st.tuples(st.just("takeoff"), opt_num),
    st.tuples(st.just("land")),
    st.tuples(st.just("return_to_launch")),
    st.tuples(st.just("reposition"), st.tuples(num, num, num), opt_num),
    st.tuples(st.just("set_speed"), opt_num, opt_num),
    st.tuples(st.just("set_home"), num, num, num),
    st.tuples(st.just("set_position_target"), vec, vec, vec, opt_num, opt_num),
    st.tuples(st.just("set_attitude_target"), num, num, opt_num, opt_num, num),
    st.tuples(st.just("manual_control"), num, num, num, num),
    st.tuples(st.just("reboot")),
    st.tuples(st.just("fly"), st.floats(0, 20)),
    st.tuples(st.just("run"), st.floats(0.02, 3.0)),
)


def finite_setpoint(sp) -> bool:
    if sp is None:
        return True
    if isinstance(sp, AttitudeSetpoint):
        return all(math.isfinite(v) for v in sp)
    assert isinstance(sp, PositionSetpoint)
    return all(math.isfinite(v) for v in sp[3:]) and math.isfinite(sp.z_m)


@settings(max_examples=int(__import__("os").environ.get("FUZZ_N", 60)), deadline=None)
@given(st.lists(calls, min_size=1, max_size=25))
def test_random_call_sequences(seq):
    rig = Rig()
    rig.run(0.1)
    for name, *args in seq:
        if name == "fly":
            rig.state["z_m"] = args[0]
            rig.on_ground = args[0] <= 0.0
            continue
        if name == "run":
            for _ in range(int(args[0] / 0.02) + 1):
                sp = rig.run()
                assert finite_setpoint(sp)
            continue
        result = getattr(rig.c, name)(*args)
        assert result is None or (isinstance(result, str) and result), (name, args, result)
        sp = rig.run()
        assert finite_setpoint(sp), (name, args, sp)
        s = rig.c.status()
        assert s.mode in MODES
        assert math.isfinite(s.home_lat_deg) and math.isfinite(s.home_alt_m)
