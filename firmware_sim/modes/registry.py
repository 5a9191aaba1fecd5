"""The flight modes of a profile: one object per mode name, made once per vehicle.

The firmware's own names (commander/api.py MODES) are ArduCopter's; the px4 profile flies the
same classes under PX4's rules where they differ (GUIDED is PX4's Offboard: it needs a
setpoint stream and a take-off ends in Hold).  How each mode is written on the wire (custom
mode numbers, PX4 main/sub modes, standard modes) is the MAVLink layer's business
(mavlink/identity.py), not the registry's.  The PX4 modes map onto the classes so:

    PX4 (QGC's name)       class (file)                  firmware name
    Stabilized, Manual     Stabilize (stabilize.py)      STABILIZE
    Altitude               AltHold (alt_hold.py)         ALT_HOLD
    Position               Loiter (loiter.py)            LOITER (POSHOLD shows as Position)
    Hold                   Brake (brake.py)              BRAKE
    Offboard, Takeoff      Guided (guided.py)            GUIDED (a take-off, a goto: Hold)
    Mission                Auto (auto.py)                AUTO
    Return                 Rtl (rtl.py)                  RTL
    Land                   Land (land.py)                LAND
    Orbit                  Circle (circle.py)            CIRCLE
    Follow Me              Follow (follow.py)            FOLLOW

The ardupilot profile's FOLLOW is ArduCopter's (FollowLead, follow_lead.py: another system's
GLOBAL_POSITION_INT, FOLL_*), the px4 profile's PX4's Follow Me (Follow, follow.py:
FOLLOW_TARGET, FLW_TGT_*).  `mode_params(profile)` is the parameter table of the profile's
modes, which the commander adds to its store.
"""
from __future__ import annotations

from firmware_sim.modes.alt_hold import AltHold
from firmware_sim.modes.auto import Auto
from firmware_sim.modes.base import Mode
from firmware_sim.modes.brake import Brake
from firmware_sim.modes.circle import CIRCLE_PX4_PARAMS, Circle
from firmware_sim.modes.follow import FOLLOW_PX4_PARAMS, Follow
from firmware_sim.modes.follow_lead import FOLLOW_ARDUPILOT_PARAMS, FollowLead
from firmware_sim.modes.guided import Guided
from firmware_sim.modes.guided_nogps import GuidedNoGps
from firmware_sim.modes.land import Land
from firmware_sim.modes.loiter import Loiter
from firmware_sim.modes.poshold import PosHold
from firmware_sim.modes.rtl import Rtl
from firmware_sim.modes.stabilize import Stabilize
from firmware_sim.params import ParamDef

PROFILES = ("ardupilot", "px4")


def mode_registry(profile: str = "ardupilot") -> dict[str, Mode]:
    """name -> mode object for one vehicle of `profile`."""
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r}")
    ardupilot = profile == "ardupilot"
    brake = Brake()
    brake.armable = not ardupilot            # ArduCopter's ModeBrake::allows_arming is false; PX4 arms in Hold
    modes = (Stabilize(), AltHold(), Loiter(), PosHold(), Guided(offboard=not ardupilot, refuses_takeoff_in_flight=ardupilot),
             Auto(arming_needs_option=ardupilot), Rtl(), Land(), brake, Circle(), GuidedNoGps(),
             FollowLead() if ardupilot else Follow())
    return {m.name: m for m in modes}


def mode_params(profile: str = "ardupilot") -> list[ParamDef]:
    """The parameters of the profile's own modes (ArduCopter's FOLL_*; PX4's FLW_TGT_*, MC_ORBIT_YAW_MOD)."""
    if profile not in PROFILES:
        raise ValueError(f"unknown profile {profile!r}")
    return list(FOLLOW_ARDUPILOT_PARAMS if profile == "ardupilot" else FOLLOW_PX4_PARAMS + CIRCLE_PX4_PARAMS)
