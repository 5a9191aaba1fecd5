"""Flight modes: what each mode asks of the cascade (a PositionSetpoint, an
AttitudeSetpoint) from the estimate, the sticks, the targets and the mission.

Imports control/ (gains only), nav/ and the top-level modules; never commander/ or mavlink/.
"""
