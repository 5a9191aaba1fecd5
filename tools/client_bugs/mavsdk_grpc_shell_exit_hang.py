"""Reproduction (no mavquad): MAVSDK-Python (mavsdk_grpc 4.0.5) does not exit when
asyncio.run() returns with a reader on stdin (a pipe) and a streaming subscription task
open -- the shape of MAVSDK-Python's examples/shell.py (observe_shell task, add_reader on
stdin, run() returns after the prompt).  The reader fires while asyncio.run() cancels the tasks and starts a Shell.send call
that is never awaited; with nothing on stdin (or without the add_reader line) it exits.
A pymavlink thread plays a PX4 heartbeat on udp 14540.  Run in its own network namespace:
    unshare -n sh -c 'ip link set lo up; echo ver | timeout 40 python repro_exit_hang.py; echo rc=$?'
Expected rc=0 within a few seconds; observed: rc=124 (killed by timeout) after "returned".
"""
import asyncio, os, sys, threading, time
from pymavlink import mavutil
sys.modules.setdefault("mavsdk", __import__("mavsdk_grpc"))
from mavsdk_grpc import System

def vehicle():
    m = mavutil.mavlink_connection("udpout:127.0.0.1:14540", source_system=1, source_component=1)
    while True:
        m.mav.heartbeat_send(2, 12, 0x81, 0, 3)
        time.sleep(0.5)

threading.Thread(target=vehicle, daemon=True).start()

async def observe(drone):
    async for out in drone.shell.receive():
        print(out)

async def run():
    drone = System()
    await drone.connect(system_address="udpin://0.0.0.0:14540")
    asyncio.create_task(observe(drone))
    async for state in drone.core.connection_state():
        if state.is_connected:
            break
    # examples/shell.py: a reader on stdin, then run() returns
    tasks = set()
    asyncio.get_event_loop().add_reader(
        sys.stdin, lambda: tasks.add(asyncio.create_task(drone.shell.send(sys.stdin.readline()))))
    print("connected; run() returned", flush=True)

asyncio.run(run())
print("asyncio.run() returned", flush=True)
