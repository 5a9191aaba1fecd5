"""The simulated hardware: the paper's model (eq. 36 and its simplification eq. 39), the
plant (rotors, ground contact, wind), the battery, the SIM_* parameters, one vehicle (plant
and a flight controller -- a bare Firmware or the whole Autopilot -- stepped together) and
the batch simulator (N vehicles in numpy).

Imports firmware_sim (the airframe, the firmware it hosts) and nothing else of mavquad.
"""
