"""Closed-loop flights on the lockstep vehicle (plant + firmware, as fast as possible) with
the Commander as the setpoint source: the rig of the flight, failsafe and fence tests."""
from firmware_sim.commander.commander import Commander
from firmware_sim.frames import ned_from_paper
from mavquad.sim.battery import Battery, BatteryConfig
from mavquad.sim.plant import hover_state
from mavquad.sim.vehicle import build_vehicle, cascade_params

HOME = (47.397742, 8.545594, 488.0)


PHYSICS_HZ = 400


class Flight:
    def __init__(self, soc: float = 1.0, plant_kw=None, **params):
        self.params = cascade_params()
        self.vehicle = build_vehicle(None, params=self.params, physics_hz=PHYSICS_HZ, **(plant_kw or {}))
        self.vehicle.battery = Battery(self.vehicle.plant.airframe.d_nm_s2, BatteryConfig(initial_soc=soc))
        self.vehicle.plant.reset(hover_state(z_m=0.0), on_ground=True)
        self.c = Commander(self.params, *HOME, firmware=self.vehicle.firmware)
        for name, value in params.items():
            self.params.set(name, value)
        self.sticks = None
        self.log = []          # (t_s, status) at 10 Hz
        self.run(0.2)

    @property
    def t_s(self) -> float:
        return self.vehicle.t_us / 1e6

    def ned(self):
        """True position [m; NED] from the plant."""
        s = self.vehicle.plant.state
        return ned_from_paper(s[0], s[1], s[2])

    def run(self, seconds: float, until=None) -> bool:
        """Step for `seconds` (or until `until(status)` holds); sticks resent at 25 Hz."""
        v = self.vehicle
        n = int(round(seconds * PHYSICS_HZ))
        for i in range(n):
            if self.sticks is not None and v.t_us % 40_000 == 0:
                self.c.manual_control(*self.sticks)
            v.step()
            if v.t_us % 100_000 == 0:
                s = self.c.status()
                self.log.append((self.t_s, s))
                if until is not None and until(s):
                    return True
        return until is None

    def takeoff(self, alt: float = 5.0) -> None:
        assert self.c.set_mode("GUIDED") is None
        assert self.c.arm() is None
        assert self.c.takeoff(alt) is None
        assert self.run(15.0, until=lambda s: not s.in_takeoff)
        self.run(2.0)


def alt(s) -> float:
    return -s.pos_ned_m[2]
