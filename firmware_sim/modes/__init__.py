"""Flight modes, one class per mode (as ArduCopter's `Mode` subclasses, PX4's flight tasks):
what each asks of the cascade (a PositionSetpoint, or an AttitudeSetpoint for the attitude
loop alone) from the estimate, the sticks, the targets and the mission.  Paper frame, SI.

- base.py       the Mode interface (enter, run(ctx, dt), exit, ...) and the shared pieces
- context.py    ModeContext: everything a mode may read or ask for, made by the commander
- registry.py   the modes of a profile, and how PX4's names map onto them
- stabilize.py, alt_hold.py, loiter.py, poshold.py, guided.py, auto.py, rtl.py, land.py,
  brake.py      one mode each (pilot.py, pilot_hold.py: what the stick-driven ones share)

Imports control/ (gains only), nav/ and the top-level modules; never commander/ or mavlink/.
"""
