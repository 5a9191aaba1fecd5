"""MAVSDK-Python (mavsdk_grpc 4.0.5) alone, no mavquad: a program whose coroutine raises
while its System is alive never exits.  System starts mavsdk_server with a non-daemon
_LoggingThread reading its stdout (system.py); the server is killed only in System.__del__,
but the traceback keeps the coroutine's frame (and the System) alive until after
threading._shutdown() has joined every non-daemon thread, which waits for the server's
stdout to close: a deadlock.  A fake autopilot (heartbeats) lets mavsdk_server start.
Run as root: unshare -n sh -c 'ip link set lo up; timeout -s INT 30 python exit_hang_after_exception.py; echo rc=$?'
(rc=124 from timeout: it hung; a fixed client exits with 1 at once)."""
import asyncio, threading, time
from pymavlink import mavutil
from mavsdk_grpc import System

def fake_autopilot():
    m = mavutil.mavlink_connection("udpout:127.0.0.1:14540", source_system=1, source_component=1)
    while True:
        m.mav.heartbeat_send(2, 12, 0x81, 3 << 16, 3)
        time.sleep(0.5)

threading.Thread(target=fake_autopilot, daemon=True).start()

async def run():
    drone = System()
    await drone.connect(system_address="udpin://0.0.0.0:14540")
    async for s in drone.core.connection_state():
        if s.is_connected:
            break
    print("connected; raising", flush=True)
    raise RuntimeError("any error in an example program")

asyncio.run(run())
