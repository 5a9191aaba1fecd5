"""The client side of the mission protocol (upload, download, items as tuples) and QGC WPL
110 text, for the mission tests."""
import math

from support.mavlink_fakes import of_type
from support.stack import HOME, ll

NAN = math.nan
LAT, LON = 473977420, 85455940

def wp(seq, lat=LAT, lon=LON, alt=10.0, frame=6, command=16, p1=0.0, p2=0.0, p4=NAN, mission_type=0):
    return (seq, frame, command, p1, p2, p4, lat, lon, alt, mission_type)


def send_item(rig, it, plain=False):
    seq, frame, command, p1, p2, p4, lat, lon, alt, mt = it
    if plain:
        rig.send(rig.gcs.mav.mission_item_encode(1, 1, seq, frame, command, 0, 1, p1, p2, 0, p4,
                                                 lat * 1e-7, lon * 1e-7, alt, mt))
    else:
        rig.send(rig.gcs.mav.mission_item_int_encode(1, 1, seq, frame, command, 0, 1, p1, p2, 0, p4,
                                                     lat, lon, alt, mt))


def requests(out):
    """The vehicle's item requests: MISSION_REQUEST (ardupilot) or MISSION_REQUEST_INT (px4)."""
    return of_type(out, "MISSION_REQUEST_INT") or of_type(out, "MISSION_REQUEST")


def upload(rig, items, mission_type=0, plain=False):
    """The client side of an upload: answers each request; returns (final ack, all output)."""
    rig.send(rig.gcs.mav.mission_count_encode(1, 1, len(items), mission_type))
    seen = []
    for _ in range(len(items) + 2):
        out = rig.poll()
        seen += out
        acks = of_type(out, "MISSION_ACK")
        if acks:
            return acks[0], seen
        # ArduPilot asks with MISSION_REQUEST, PX4 with MISSION_REQUEST_INT (personality.py)
        req, = of_type(out, "MISSION_REQUEST_INT") or of_type(out, "MISSION_REQUEST")
        assert req.mission_type == mission_type and req.target_system == rig.gcs.mav.srcSystem
        send_item(rig, items[req.seq], plain)
    raise AssertionError("no MISSION_ACK")


def download(rig, mission_type=0, request="MISSION_REQUEST_INT", request_first=False):
    """Items 0..count-1; `request_first`: ask for seq 0 even if the count is 0 (DroneKit does)."""
    rig.send(rig.gcs.mav.mission_request_list_encode(1, 1, mission_type))
    count = of_type(rig.poll(), "MISSION_COUNT")[0].count
    if request_first:
        count = max(count, 1)
    got = []
    for seq in range(count):
        enc = rig.gcs.mav.mission_request_int_encode if request == "MISSION_REQUEST_INT" \
            else rig.gcs.mav.mission_request_encode
        rig.send(enc(1, 1, seq, mission_type))
        got += of_type(rig.poll(), "MISSION_ITEM_INT" if request == "MISSION_REQUEST_INT" else "MISSION_ITEM")
    return got


def wpl_text(rows):
    """QGC WPL 110 lines: seq current frame command p1 p2 p3 p4 lat lon alt autocontinue."""
    lines = ["QGC WPL 110"]
    for r in rows:
        lines.append("\t".join(str(v) for v in r))
    return "\n".join(lines) + "\n"


def home_first_rows():
    lat0, lon0 = HOME[0], HOME[1]
    pts = [ll(15.0, 0.0), ll(15.0, 15.0), ll(0.0, 15.0)]
    rows = [(0, 1, 0, 16, 0, 0, 0, 0, lat0, lon0, HOME[2], 1),            # home, AMSL
            (1, 0, 3, 22, 0, 0, 0, 0, 0, 0, 8, 1)]
    for i, (la, lo) in enumerate(pts):
        rows.append((2 + i, 0, 3, 16, 0, 1.5, 0, 0, la * 1e-7, lo * 1e-7, 8, 1))   # radius 1.5 m
    rows.append((5, 0, 3, 20, 0, 0, 0, 0, 0, 0, 0, 1))
    return rows, pts


def started_without(path, words):
    """A Session given `path` with --mission starts without it, says why with `words`, and
    keeps the file as FILE.bad."""
    from mavquad.host.session import Session
    s = Session([], mission_path=str(path))
    try:
        assert s.commander.mission.mission == [], s.warnings
        assert any(words in w and w.startswith("--mission not loaded") for w in s.warnings), s.warnings
        assert any(w == f"{path}: kept as {path.name}.bad" for w in s.warnings), s.warnings
        assert path.with_name(path.name + ".bad").read_bytes() == path.read_bytes()
    finally:
        s.close()
