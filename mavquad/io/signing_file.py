"""The signing state file (`--signing-key FILE`, or FILE.signing beside `--params FILE`): the
MAVLink 2 secret key and the last signing timestamp, what ArduPilot keeps in its
StorageKeys area (GCS_Signing.cpp struct SigningKey: magic, timestamp, secret_key) and PX4
in its mavlink secret file (mavlink_sign_control.cpp), here as text:

    # mavquad signing state (MAVLink 2)
    key 000102...1f            64 hex digits; `key off` (or all zero): signing off
    timestamp 339012345678     10 us since 2015-01-01; optional in a file a user writes

A user may write `key HEX` alone to start signed.  The vehicle writes the file atomically
(atomic.py) with mode 0600, when the key changes and as the timestamp advances.  A file
that cannot be read whole is an error (SigningFileError, `FILE:LINE: why`): a vehicle that
was signed must never come up unsigned because its state file was damaged.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from mavquad.io.atomic import atomic_write, clean_stale

HEADER = "# mavquad signing state (MAVLink 2): keep it secret"
MAX_TIMESTAMP = 2 ** 48 - 1


class SigningFileError(ValueError):
    """A signing file that cannot be used: one line, FILE:LINE: why."""


@dataclass
class SigningState:
    key: bytes | None          # None: signing off
    timestamp: int             # 0 when the file gave none


def read_signing_file(path: str | os.PathLike) -> SigningState:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise SigningFileError(f"{p}:1: not a text file") from None
    except OSError as e:
        raise SigningFileError(f"{p}: {e.strerror or e}") from None
    key, timestamp, seen = None, 0, set()
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        word, _, value = line.partition(" ")
        value = value.strip()
        where = f"{p}:{n}"
        if word in seen:
            raise SigningFileError(f"{where}: {word} given twice")
        seen.add(word)
        if word == "key":
            if value == "off":
                continue
            try:
                raw_key = bytes.fromhex(value)
            except ValueError:
                raw_key = b""
            if len(raw_key) != 32:
                raise SigningFileError(f"{where}: the key must be 64 hex digits (32 bytes) or 'off'")
            key = raw_key if any(raw_key) else None
        elif word == "timestamp":
            if not value.isdigit() or int(value) > MAX_TIMESTAMP:
                raise SigningFileError(f"{where}: the timestamp must be a whole number of 10 us "
                                       f"since 2015-01-01 (0 to 2^48-1)")
            timestamp = int(value)
        else:
            raise SigningFileError(f"{where}: expected 'key HEX' or 'timestamp N', got {word!r}")
    if "key" not in seen:
        raise SigningFileError(f"{p}:1: no 'key' line")
    return SigningState(key, timestamp)


def render(state: SigningState) -> str:
    key = state.key.hex() if state.key is not None else "off"
    return f"{HEADER}\nkey {key}\ntimestamp {int(state.timestamp)}\n"


def write_signing_file(path: str | os.PathLike, state: SigningState) -> None:
    """Atomically, readable by the owner only."""
    atomic_write(path, render(state), mode=0o600)


def load_signing_file(path: str | os.PathLike) -> tuple[SigningState | None, list[str]]:
    """At start: (the state, None when there is no file yet; the banner notes).  Removes the
    temporaries of an interrupted save.  SigningFileError for a file that cannot be used."""
    notes = [f"{path}: removed {t.name}, left by an interrupted save" for t in clean_stale(path)]
    if not Path(path).exists():
        return None, notes
    return read_signing_file(path), notes
