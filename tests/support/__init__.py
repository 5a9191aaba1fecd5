"""Shared test harnesses, imported by the test modules as `support.<module>` (pytest puts
tests/ on sys.path: the test files are rootdir-relative modules, there is no package
tests/).  Nothing here is collected as tests: no file is named test_*.py.

- mavlink_fakes: a fake CommanderAPI and a wire round-tripping client (in-process).
- observer: the one background thread that reads a pymavlink connection and records.
- pymavlink_client: synchronous pymavlink client helpers for a `mavquad run` process.
- failsafe_harness: `mavquad run` at a --speed with a client whose waits are vehicle time.
- mavproxy_driver: MAVProxy driven through its stdin.
- mavsdk_session: the common head of the MAVSDK child-process scripts.
- lockstep_hover: a lockstep vehicle armed and hovering after a take-off (failure tests).
"""
