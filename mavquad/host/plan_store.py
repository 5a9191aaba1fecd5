"""The mission, fence and rally kept beside `--params FILE` (FILE.mission, FILE.fence,
FILE.rally: QGC WPL 110, mission_file.py), and `--mission FILE` loaded over them.

At start: temporaries of an interrupted save are removed; each stored file is loaded
whole, or -- if the vehicle cannot take it (a bad line, an item it refuses) -- reported,
kept aside as FILE.x.bad and left out (that type starts empty: a half mission is not
flown).  A `--mission` file the vehicle cannot take is reported the same way (each bad line
as FILE:LINE, the file copied to FILE.bad) and the vehicle starts without it, with what is
stored beside --params.  While running: a type whose items changed (an upload, a clear) is saved
atomically before the protocol acknowledges it (save_type, MissionStore.saver), and
any change the protocol did not announce at the next housekeeping (save_changed).
"""
from __future__ import annotations

import os

from firmware_sim.nav.mission import FENCE, MISSION, RALLY, MissionStore
from mavquad.io.atomic import clean_stale, keep_aside
from mavquad.io.mission_file import (TYPE_NAMES, MissionFile, MissionFileError, as_uploaded, describe,
                                     read_checked, save_items)

SUFFIXES = {MISSION: ".mission", FENCE: ".fence", RALLY: ".rally"}
ALL_TYPES = 255          # MAV_MISSION_TYPE_ALL (MISSION_CLEAR_ALL of every type)


class PlanStore:
    def __init__(self, store: MissionStore, params_path: str | None):
        self.store = store
        self.paths = {t: f"{params_path}{s}" for t, s in SUFFIXES.items()} if params_path else {}
        self._saved: dict[int, object] = {}
        self.loaded: MissionFile | None = None      # the --mission file, once loaded

    def _mark_saved(self, t: int) -> None:
        # the store replaces a type's list on every change: its identity tells a change
        self._saved[t] = self.store.version if t == MISSION else self.store.items[t]

    def _changed(self, t: int) -> bool:
        now = self.store.version if t == MISSION else self.store.items[t]
        return now is not self._saved.get(t) and now != self._saved.get(t)

    def load(self, mission_path: str | None) -> list[str]:
        """Stored files, then --mission; the lines for the banner (a file the vehicle
        cannot take is reported there and left out)."""
        notes = []
        for t, path in self.paths.items():
            notes += [f"{path}: removed {p.name}, left by an interrupted save" for p in clean_stale(path)]
            if not os.path.exists(path):
                continue
            try:
                mf = read_checked(path, t)
            except MissionFileError as e:
                notes += [f"stored {TYPE_NAMES[t]} not loaded: {line}" for line in e.errors]
                try:
                    notes.append(f"{path}: kept as {keep_aside(path).name}")
                except OSError as err:
                    notes.append(f"{path}: cannot keep it aside ({err.strerror or err})")
                continue
            self.store.replace(t, mf.items[t])
        mf = self._read_given(mission_path, notes) if mission_path else None
        if mf is not None:
            for t, items in mf.items.items():
                self.store.replace(t, as_uploaded(mf, self.store.home_at_0) if t == MISSION else items)
            self.loaded = mf
            notes.append(f"mission {mission_path}: {describe(mf)}")
            notes += mf.notes
        for t in self.paths:
            if t == MISSION and self.loaded or (self.loaded and t in self.loaded.items):
                continue         # taken from --mission: saved beside --params at the first save
            self._mark_saved(t)
        return notes

    @staticmethod
    def _read_given(mission_path: str, notes: list[str]) -> MissionFile | None:
        """The --mission file, or None when the vehicle cannot take it: every reason
        reported (FILE:LINE), the file copied to FILE.bad, the vehicle starts without it."""
        try:
            return read_checked(mission_path)
        except MissionFileError as e:
            notes += [f"--mission not loaded: {line}" for line in e.errors]
        if os.path.isfile(mission_path):
            try:
                notes.append(f"{mission_path}: kept as {keep_aside(mission_path).name}")
            except OSError as err:
                notes.append(f"{mission_path}: cannot keep it aside ({err.strerror or err})")
        return None

    def save_type(self, mission_type: int) -> str | None:
        """MissionStore.saver: write a type that changed (MAV_MISSION_TYPE_ALL: every type)
        now, before the protocol's MISSION_ACK; why it failed, or None once it is on disk."""
        for t, path in self.paths.items():
            if mission_type in (t, ALL_TYPES) and self._changed(t):
                try:
                    save_items(path, self.store.items[t])
                except OSError as e:
                    return f"{path}: {e.strerror or e}"
                self._mark_saved(t)
        return None

    def save_changed(self) -> None:
        """Save each type that changed since it was loaded or saved (OSError propagates;
        the type is retried at the next call)."""
        for t, path in self.paths.items():
            if self._changed(t):
                save_items(path, self.store.items[t])
                self._mark_saved(t)
