"""The paper's cascade: the PID block (eq. 42), the position loop (eq. 44-45), the attitude
loop (eq. 46-47), the mixer (eq. 40-41), their one-object assembly (cascade.py), the gain
sets (Tables 3.2, 3.3, tuned) and the cascade's parameter table.  batch_cascade.py is the same
cascade for N vehicles in numpy arrays: each formula is written once against an array
namespace (firmware_sim.xp) in its module here and run in scalar or numpy form.

Pure math with time as an argument; imports only firmware_sim's top-level modules (types,
frames, params, airframe, xp).
"""
