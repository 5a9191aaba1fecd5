"""Reproduction (no vehicle, no mavquad): two of DroneKit-Python's example programs stop
inside pymavlink 2.4.50 before anything is sent, whatever autopilot they talk to.

- examples/play_tune/play_tune.py: vehicle.play_tune("AAAA") -> play_tune_encode(0, 0, "AAAA")
  -> TypeError in MAVLink_play_tune_message.__init__ (it splits the str on b"\\x00");
- examples/guided_set_speed_yaw/guided_set_speed_yaw.py: set_position_target_global_int_encode
  with lat * 1e7 as a float -> struct.error "required argument is not an integer" at pack().

(examples/vehicle_state/vehicle_state.py reads THR_MIN, which ArduCopter dropped in 3.4:
a KeyError against a real ArduCopter 4.x as against mavquad; no reproduction needed.)

    python tools/client_bugs/dronekit_examples.py
"""
from pymavlink.dialects.v20 import ardupilotmega as m

mav = m.MAVLink(None)
try:
    mav.play_tune_encode(0, 0, "AAAA")
    print("play_tune: encoded")
except TypeError as e:
    print(f"play_tune: TypeError: {e}")
msg = mav.set_position_target_global_int_encode(
    0, 0, 0, 6, 0b0000111111111000, -35.363261 * 1e7, 149.165230 * 1e7, 20, 0, 0, 0, 0, 0, 0, 0, 0)
try:
    msg.pack(mav)
    print("set_position_target_global_int: packed")
except Exception as e:  # noqa: BLE001 - the point is which error
    print(f"set_position_target_global_int: {type(e).__name__}: {e}")
