"""Transports: the sockets and ports MAVLink travels on (UDP, TCP, serial).

`open_link(url_or_spec, sysid)` opens one; see url.py for the connection-string forms.
"""
from __future__ import annotations

from mavquad.transports.base import Link, LinkError, Received
from mavquad.transports.limits import DEFAULT_LIMITS, LinkLimits
from mavquad.transports.url import LinkSpec, LinkURLError, parse_link_url


def open_link(url: str | LinkSpec, sysid: int = 1, link_id: int = 0,
              limits: LinkLimits | None = None) -> Link:
    """Open a link; raises LinkURLError (bad string) or LinkError (cannot open).
    `limits`: the client and peer bounds of network links (limits.py; None: the defaults)."""
    spec = parse_link_url(url) if isinstance(url, str) else url
    limits = limits or DEFAULT_LIMITS
    if spec.kind == "udpout":
        from mavquad.transports.udp import UdpOutLink
        return UdpOutLink(spec, sysid, link_id, limits)
    if spec.kind == "udpin":
        from mavquad.transports.udp import UdpInLink
        return UdpInLink(spec, sysid, link_id, limits)
    if spec.kind == "tcpin":
        from mavquad.transports.tcp import TcpInLink
        return TcpInLink(spec, sysid, link_id, limits)
    if spec.kind == "serial":
        from mavquad.transports.serial import SerialLink   # pyserial only when needed
        return SerialLink(spec, sysid, link_id)
    raise LinkURLError(f"bad link {spec.url!r}: unknown kind {spec.kind!r}")


__all__ = ["DEFAULT_LIMITS", "Link", "LinkError", "LinkLimits", "LinkSpec", "LinkURLError", "Received", "open_link",
           "parse_link_url"]
