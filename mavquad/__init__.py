"""The emulator that hosts the firmware (firmware_sim): the plant, the clocks, the links, the
run loop, the experiments and the `mavquad` command.

Packages:
- sim/          the simulated hardware: the model (eq. 36 / 39), plant (rotors, ground, wind),
                battery, SIM_* parameters, one vehicle (plant + firmware), the batch simulator
- host/         clocks, the fixed-rate scheduler, the `mavquad run` loop and session, a child
                process on loopback for tests
- transports/   UDP, TCP and serial links, one channel per peer
- experiments/  the step experiment, the paper's experiment, the tuner, step-response metrics
- io/           files: .tlog, CSV flight logs, .parm parameter files, mission files and reports,
                plots
- cli/          the `mavquad` command (click), one module per sub-command group

sim/ imports firmware_sim and nothing else of mavquad; host/ and experiments/ build on sim/,
io/ and transports/; cli/ on all of them.
"""
