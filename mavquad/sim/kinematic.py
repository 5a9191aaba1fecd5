"""A vehicle that is exactly where its setpoint says, one position-loop period later: no
cascade lag, no overshoot, no physics.  It stands in for the cascade and the plant when a
host wants to know what the firmware's navigation would fly (`mavquad mission check`), so
the answer comes from the firmware's own AUTO mode, not from a second copy of its rules.

Paper frame (x north, y west, z up), SI; the ground is the plane z = 0 (home at boot).
It offers what the commander reads of a cascade (modes/context.py CascadeScale).
"""
from __future__ import annotations

import math

from firmware_sim.types import NAN, AttitudeSetpoint, Estimate, PositionSetpoint, SensorSample


class KinematicVehicle:
    def __init__(self, hover_thrust_n: float = 1.0, max_thrust_n: float = 2.0):
        self.hover_thrust_n = hover_thrust_n
        self.max_thrust_n = max_thrust_n
        self.attitude_setpoint: AttitudeSetpoint | None = None
        self.position_setpoint: PositionSetpoint | None = None
        self.motor_command = None                   # no rotors (the commander's status: 0)
        self.motor_w_sq_max = 0.0
        self.setpoint_source = None                 # set by Commander.attach
        self.pos = [0.0, 0.0, 0.0]
        self.vel = [0.0, 0.0, 0.0]
        self.psi = 0.0
        self.psi_rate = 0.0                         # the setpoint's yaw rate [rad/s]

    # --- what the commander may ask of a cascade -------------------------------------------
    def reset_cascade(self) -> None:
        pass

    def estimator_status(self, t_us: int):
        """None: the kinematic vehicle's estimate is its own true state (ideal sensors)."""
        return None

    def estimator_resets(self):
        """None: no estimator, nothing ever resets."""
        return None

    def reset_horizontal_integrators(self) -> None:
        pass

    # --- the vehicle ------------------------------------------------------------------------
    @property
    def on_ground(self) -> bool:
        return self.pos[2] <= 0.0

    def sample(self, t_us: int) -> SensorSample:
        e = Estimate(self.pos[0], self.pos[1], self.pos[2], self.vel[0], self.vel[1], self.vel[2],
                     0.0, 0.0, self.psi, 0.0, 0.0, 0.0)
        return SensorSample(t_us, e, self.on_ground, NAN, NAN)

    def follow(self, sp: PositionSetpoint | AttitudeSetpoint | None) -> None:
        """Be where a position setpoint is (its NaN axes hold), hover thrust; an attitude
        setpoint (ground idle, STABILIZE) or None (disarmed) leaves the vehicle where it is."""
        self.position_setpoint = sp if isinstance(sp, PositionSetpoint) else None
        if not isinstance(sp, PositionSetpoint):
            self.attitude_setpoint = sp
            self.vel = [0.0, 0.0, 0.0]
            self.psi_rate = 0.0
            return
        new = (sp.x_m, sp.y_m, sp.z_m)
        vel = (sp.vx_m_s, sp.vy_m_s, sp.vz_m_s)
        for i in range(3):
            if math.isfinite(new[i]):
                self.pos[i] = new[i]
            self.vel[i] = vel[i] if math.isfinite(vel[i]) else 0.0
        if self.pos[2] <= 0.0:                      # the ground stops it
            self.pos[2] = 0.0
            self.vel[2] = max(0.0, self.vel[2])
        if math.isfinite(sp.psi_rad):
            self.psi = sp.psi_rad
        self.psi_rate = sp.psi_rate_rad_s if math.isfinite(sp.psi_rate_rad_s) else 0.0
        self.attitude_setpoint = AttitudeSetpoint(0.0, 0.0, self.psi, 0.0, self.hover_thrust_n)
