"""Connection strings in pymavlink's forms (and MAVSDK's `scheme://` spelling of them).

    udpout:HOST:PORT        the vehicle sends first, to a station that listens there
    udpin:HOST:PORT         the vehicle listens there and answers whoever writes (udp: is
                            pymavlink's alias)
    tcpin:HOST:PORT         TCP server, several clients
    /dev/ttyUSB0,57600      serial port through pyserial (baud optional, default 57600)
    serial:/dev/ttyUSB0:57600

MAVSDK writes the same as `udpin://HOST:PORT`, `serial:///dev/ttyUSB0:57600`: accepted too.
Parsing never touches the network or the file system; errors are `LinkURLError` with a
one-line reason that names the URL.
"""
from __future__ import annotations

import re
from typing import NamedTuple

DEFAULT_BAUD = 57600
UDP_KINDS = ("udpin", "udpout")
ALIASES = {"udp": "udpin"}
KINDS = ("udpin", "udpout", "tcpin", "serial")
_HOST_RE = re.compile(r"^[A-Za-z0-9_.\-]+$")


class LinkURLError(ValueError):
    """A connection string that cannot be understood; the message says why."""


class LinkSpec(NamedTuple):
    """A parsed connection string. `host`/`port` for network kinds, `device`/`baud` for serial."""
    kind: str              # one of KINDS
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 0
    url: str = ""          # as the user wrote it

    def __str__(self) -> str:
        if self.kind == "serial":
            return f"serial:{self.device}:{self.baud}"
        return f"{self.kind}:{self.host}:{self.port}"


def _parse_port(text: str, url: str) -> int:
    if not text.isdigit():
        raise LinkURLError(f"bad link {url!r}: port {text!r} is not a number")
    port = int(text)
    if not 0 <= port <= 65535:
        raise LinkURLError(f"bad link {url!r}: port {port} outside 0..65535")
    return port


def _parse_baud(text: str, url: str) -> int:
    if not text.isdigit() or int(text) <= 0:
        raise LinkURLError(f"bad link {url!r}: baud rate {text!r} is not a positive integer")
    return int(text)


def _parse_serial(rest: str, url: str, sep: str) -> LinkSpec:
    """`DEVICE[<sep>BAUD]` (sep ',' for the bare form, ':' after `serial:`)."""
    device, baud_text = rest, ""
    if sep in rest:
        device, baud_text = rest.rsplit(sep, 1)
    if not device:
        raise LinkURLError(f"bad link {url!r}: no serial device")
    baud = _parse_baud(baud_text, url) if baud_text else DEFAULT_BAUD
    return LinkSpec("serial", device=device, baud=baud, url=url)


def parse_link_url(url: str) -> LinkSpec:
    """Parse one connection string; raise LinkURLError with a one-line reason."""
    text = url.strip()
    if not text:
        raise LinkURLError("bad link '': empty")
    if text.startswith("/") or text.upper().startswith("COM"):   # bare serial device
        return _parse_serial(text, url, ",")
    if ":" not in text:
        raise LinkURLError(f"bad link {url!r}: expected KIND:HOST:PORT (udpout, udpin, tcpin) "
                           "or a serial device")
    kind, rest = text.split(":", 1)
    kind = kind.lower()
    if rest.startswith("//"):                  # MAVSDK spelling udpin://HOST:PORT
        rest = rest[2:]
    kind = ALIASES.get(kind, kind)
    if kind == "serial":
        return _parse_serial(rest, url, ":")
    if kind in ("tcp", "tcpout"):
        raise LinkURLError(f"bad link {url!r}: the vehicle does not dial out over TCP; "
                           "use tcpin:HOST:PORT and let the station connect")
    if kind not in KINDS:
        raise LinkURLError(f"bad link {url!r}: unknown kind {kind!r} "
                           f"(use {', '.join(KINDS)})")
    if rest.startswith("["):
        raise LinkURLError(f"bad link {url!r}: IPv6 addresses are not supported")
    if rest.count(":") != 1:
        raise LinkURLError(f"bad link {url!r}: expected {kind}:HOST:PORT")
    host, port_text = rest.split(":")
    if not host:
        # pymavlink's udpin::14550 means every interface; keep the loopback default instead,
        # so nothing listens beyond loopback unless an address says so.
        host = "127.0.0.1"
    if not _HOST_RE.match(host):
        raise LinkURLError(f"bad link {url!r}: bad host {host!r}")
    port = _parse_port(port_text, url)
    if kind == "udpout" and port == 0:
        raise LinkURLError(f"bad link {url!r}: udpout needs the station's port, not 0")
    return LinkSpec(kind, host=host, port=port, url=url)
