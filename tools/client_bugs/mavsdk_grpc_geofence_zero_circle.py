"""MAVSDK-Python (mavsdk_grpc 4.0.5, mavsdk_server v4.0.5) alone, no mavquad: a fake PX4
autopilot (pymavlink, heartbeats only, answers nothing else) on udpout:127.0.0.1:14540.
Uploads geofence.py's fence (a polygon + the 'unused' Circle(Point(0,0), 0)) and the polygon
alone, and reports whether the client sent MISSION_COUNT at all.
Run as root: unshare -n sh -c 'ip link set lo up; python geofence_zero_circle.py'"""
import asyncio, threading, time
from pymavlink import mavutil
from mavsdk_grpc import System
from mavsdk_grpc.geofence import Point, Polygon, FenceType, GeofenceData, Circle

seen = []
def fake_autopilot():
    m = mavutil.mavlink_connection("udpout:127.0.0.1:14540", source_system=1, source_component=1)
    last = 0
    while True:
        if time.time() - last > 0.5:
            m.mav.heartbeat_send(2, 12, 0x81, 3 << 16, 3); last = time.time()
        msg = m.recv_match(blocking=True, timeout=0.1)
        if msg is not None and msg.get_type().startswith("MISSION"):
            seen.append(msg.get_type())
            if msg.get_type() == "MISSION_COUNT":        # refuse, so the upload ends at once
                m.mav.mission_ack_send(msg.get_srcSystem(), msg.get_srcComponent(), 1, msg.mission_type)

threading.Thread(target=fake_autopilot, daemon=True).start()

async def main():
    d = System()
    await d.connect(system_address="udpin://0.0.0.0:14540")
    async for s in d.core.connection_state():
        if s.is_connected:
            break
    lat, lon = 47.397742, 8.545594
    poly = Polygon([Point(lat - 1e-4, lon - 1e-4), Point(lat + 1e-4, lon - 1e-4),
                    Point(lat + 1e-4, lon + 1e-4), Point(lat - 1e-4, lon + 1e-4)], FenceType.INCLUSION)
    for name, data in (("polygon + Circle(Point(0,0), 0)", GeofenceData([poly], [Circle(Point(0, 0), 0, FenceType.INCLUSION)])),
                       ("polygon only", GeofenceData([poly], []))):
        seen.clear()
        try:
            await d.geofence.upload_geofence(data)
            r = "SUCCESS"
        except Exception as e:
            r = str(e).split(";")[0]
        await asyncio.sleep(0.5)
        print(f"{name}: {r}; the client sent {seen or 'nothing'}", flush=True)
    import os
    os._exit(0)       # (the program would otherwise hang at exit: see the report)

asyncio.run(main())
