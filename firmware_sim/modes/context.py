"""What a flight mode may use: one ModeContext, made by the commander and handed to every
mode call, instead of the commander's attributes.  Paper frame, SI, vehicle time.

- the inputs of this update: `t_us`, `sample`, `est` (its estimate), the parameters,
  the profile whose rules the modes follow where the autopilots differ;
- the shared setpoint shapers: `traj` (position, trajectory.py) and `yaw` (heading);
- the flight state every mode reads and writes (`flight`: airborne, take-off in progress,
  lift-off and touchdown times) and the land detector;
- the pilot's sticks, the navigation speeds (DO_CHANGE_SPEED overrides), home and the
  local origin, the mission store;
- what the modes may ask of the others: the cascade's scale and resets (`cascade`, the
  Firmware), a mode change (`request_mode`, through the commander's arbiter), a message,
  a new home (AUTO's DO_SET_HOME) and the geofence when enabled (AUTO's feasibility check,
  rally points inside it, RTL's altitude cap).
"""
from __future__ import annotations

import math
from typing import Callable, Protocol

from firmware_sim.airframe import GRAVITY_M_S2
from firmware_sim.nav.mission import MissionStore
from firmware_sim.nav.trajectory import Trajectory, YawSlew
from firmware_sim.params import ParamStore
from firmware_sim.types import Estimate, SensorSample

NEVER_US = -(1 << 62)


class CascadeScale(Protocol):
    """What the modes read of the cascade they command (firmware_sim.firmware.Firmware)."""
    hover_thrust_n: float
    max_thrust_n: float
    attitude_setpoint: object

    def reset_cascade(self) -> None: ...

    def reset_horizontal_integrators(self) -> None: ...


class NoCascade:
    """A commander without a firmware (tests of the logic alone): the airframe's scale."""
    attitude_setpoint = None

    def __init__(self, params: ParamStore):
        self._params = params

    @property
    def hover_thrust_n(self) -> float:
        return self._params["FRAME_MASS"] * GRAVITY_M_S2

    @property
    def max_thrust_n(self) -> float:
        return 2.0 * self.hover_thrust_n

    def reset_cascade(self) -> None:
        pass

    def reset_horizontal_integrators(self) -> None:
        pass


class FlightState:
    """Airborne or not, and the times around lift-off and touchdown [vehicle us]."""

    def __init__(self) -> None:
        self.flying = False
        self.takeoff_z: float | None = None   # a take-off in progress: its altitude [m, up]
        self.left_ground = False              # the land detector has seen it airborne
        self.liftoff_us = 0
        self.landed_since_us: int | None = None
        self.touchdown_us = 0


class Sticks:
    """The pilot's last MANUAL_CONTROL: x pitch fwd +, y roll right +, z throttle 0..1, r yaw
    right + (normalised, MAVLink axes), and when it came."""

    def __init__(self) -> None:
        self.last: tuple[float, float, float, float, int] | None = None

    def set(self, x: float, y: float, z: float, r: float, t_us: int) -> None:
        self.last = (x, y, z, r, t_us)


class ModeContext:
    """The explicit context of the flight modes (see the module docstring)."""

    def __init__(self, params: ParamStore, origin: tuple[float, float, float],
                 cascade: CascadeScale, land_detector, mission: MissionStore,
                 message: Callable[[int, str], None], profile: str = "ardupilot"):
        self.params = params
        self.profile = profile                # "ardupilot" | "px4": whose rules (estimator resets)
        self.origin = origin                  # the local frame's origin [deg, deg, m AMSL]
        self.cascade = cascade
        self.land_detector = land_detector
        self.mission = mission
        self.message = message
        self.traj = Trajectory()
        self.yaw = YawSlew()
        self.flight = FlightState()
        self.sticks = Sticks()
        self.t_us = 0
        self.sample: SensorSample | None = None
        self.armed = False
        self.home = origin                    # [deg, deg, m AMSL]
        self.home_pos = (0.0, 0.0, 0.0)       # home in the local paper frame [m]
        self.speed_h: float | None = None     # DO_CHANGE_SPEED overrides [m/s]
        self.speed_v: float | None = None
        # set by the commander: its arbiter and the services modes may call
        self.mode = ""
        self.request_mode: Callable[[str], None] = lambda name: None
        self.set_home: Callable[[float, float, float], str | None] = lambda lat, lon, alt: None
        self.set_home_current: Callable[[], str | None] = lambda: None
        self.enabled_fence: Callable[[], object | None] = lambda: None   # nav.geofence.Fence
        self.rtl_z_cap: Callable[[], float] = lambda: math.inf

    @property
    def est(self) -> Estimate:
        return self.sample.estimate

    # --- the cascade's scale -------------------------------------------------------------
    def hover_n(self) -> float:
        return self.cascade.hover_thrust_n

    def max_n(self) -> float:
        return self.cascade.max_thrust_n

    def g(self) -> float:
        return GRAVITY_M_S2

    # --- sticks ------------------------------------------------------------------------
    def sticks_fresh(self) -> bool:
        s = self.sticks.last
        return s is not None and self.t_us - s[4] <= self.params["MAN_TIMEOUT"] * 1e6

    def sticks_now(self) -> tuple[float, float, float, float]:
        """(x, y, z, r) of the last manual input, or centred (throttle mid) when stale."""
        s = self.sticks.last
        if s is None or self.t_us - s[4] > self.params["MAN_TIMEOUT"] * 1e6:
            return (0.0, 0.0, 0.5, 0.0)
        return s[:4]

    # --- navigation limits ----------------------------------------------------------------
    def wp_speeds(self) -> tuple[float, float, float]:
        """(horizontal, up, down) navigation speeds, DO_CHANGE_SPEED overrides applied."""
        p = self.params
        h = min(self.speed_h if self.speed_h is not None else p["WP_SPD"], p["SPD_MAX_MS"])
        up = self.speed_v if self.speed_v is not None else p["WP_SPD_UP"]
        dn = self.speed_v if self.speed_v is not None else p["WP_SPD_DN"]
        return h, up, dn

    def too_far(self, pos_paper) -> str | None:
        """Why a target is refused for its distance from the origin, or None."""
        lim = self.params["HOME_MAX_DIST"]
        if math.hypot(pos_paper[0], pos_paper[1]) > lim or abs(pos_paper[2]) > lim:
            return f"target farther than HOME_MAX_DIST ({lim:g} m)"
        return None
