"""The parameter table: one definition per parameter (name, type, default, unit, range,
description) that feeds the MAVLink parameter protocol, the parameter file and the docs.

A `ParamStore` holds the live values.  `set()` validates (finite, in range, integral for
integer types, and the definition's `rule` where the range cannot say it all, e.g. a loop
rate that must divide a second into whole microseconds and stay at or below another) and
on refusal keeps the old value and returns the reason; subscribers are called after every
accepted change, so a gain set in flight acts at once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping

# A rule over several parameters (ParamDef.rule): rule(name, value, values) -> None if
# `name = value` may be set while the others hold `values` (the store's values with the
# candidate in), else the reason.  For what a range cannot say, e.g. POS_RATE_HZ <= ATT_RATE_HZ.
Rule = Callable[[str, float, Mapping[str, float]], "str | None"]

PARAM_TYPE_FLOAT = "float"
PARAM_TYPE_INT = "int"

MAX_NAME_LEN = 16  # MAVLink param_id is char[16]


@dataclass(frozen=True)
class ParamDef:
    """One parameter: its name, type, default, unit, inclusive range and description."""
    name: str
    type: str
    default: float
    unit: str
    min: float
    max: float
    description: str
    reboot_required: bool = False
    rule: Rule | None = None      # what the range cannot say (see Rule); the store runs it

    def __post_init__(self) -> None:
        if not 0 < len(self.name) <= MAX_NAME_LEN or not self.name.isascii():
            raise ValueError(f"bad parameter name {self.name!r}")
        if self.type not in (PARAM_TYPE_FLOAT, PARAM_TYPE_INT):
            raise ValueError(f"{self.name}: bad type {self.type!r}")
        if not self.min <= self.default <= self.max:
            raise ValueError(f"{self.name}: default {self.default} outside [{self.min}, {self.max}]")

    def check(self, value: float) -> str | None:
        """None if `value` is acceptable, else the reason it is refused."""
        try:
            v = float(value)
        except (TypeError, ValueError):
            return f"{self.name}: not a number"
        if not math.isfinite(v):
            return f"{self.name}: value must be finite"
        if self.type == PARAM_TYPE_INT and v != round(v):
            return f"{self.name}: must be an integer"
        if not self.min <= v <= self.max:
            return f"{self.name}: {v:g} outside [{self.min:g}, {self.max:g}]"
        return None


class ParamError(ValueError):
    """A refused parameter name or value; the message says why."""


class ParamStore:
    """Live parameter values over an ordered table of `ParamDef`s (dense indices 0..n-1)."""

    def __init__(self, defs: Iterable[ParamDef]):
        self._defs: list[ParamDef] = []
        self._index: dict[str, int] = {}
        self._values: dict[str, float] = {}
        self._subscribers: list[Callable[[str, float], None]] = []
        self.add(defs)

    def add(self, defs: Iterable[ParamDef]) -> None:
        """Append definitions (the host adds its SIM_* parameters this way)."""
        for d in defs:
            if d.name in self._index:
                raise ValueError(f"duplicate parameter {d.name}")
            self._index[d.name] = len(self._defs)
            self._defs.append(d)
            self._values[d.name] = float(d.default)

    # --- reading ---------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._defs)

    def __contains__(self, name: str) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def get(self, name: str) -> float:
        return self._values[name]

    def definition(self, name: str) -> ParamDef:
        return self._defs[self._index[name]]

    def definitions(self) -> list[ParamDef]:
        return list(self._defs)

    def index_of(self, name: str) -> int:
        return self._index[name]

    def by_index(self, index: int) -> ParamDef:
        if not 0 <= index < len(self._defs):
            raise IndexError(index)
        return self._defs[index]

    def as_dict(self) -> dict[str, float]:
        return {d.name: self._values[d.name] for d in self._defs}

    # --- writing ---------------------------------------------------------------------
    def subscribe(self, callback: Callable[[str, float], None]) -> None:
        """Call `callback(name, value)` after every accepted change."""
        self._subscribers.append(callback)

    def check(self, name: str, value: float) -> str | None:
        """None if `name = value` would be accepted, else the reason."""
        if name not in self._index:
            return f"unknown parameter {name!r}"
        d = self.definition(name)
        reason = d.check(value)
        if reason is None and d.rule is not None:
            reason = d.rule(name, float(value), {**self._values, name: float(value)})
        return reason

    def _check_together(self, values: dict[str, float]) -> str | None:
        """None if all of `values` may be set at once (each rule sees them all), else the
        first reason."""
        for name, value in values.items():
            if name not in self._index:
                return f"unknown parameter {name!r}"
            reason = self.definition(name).check(value)
            if reason is not None:
                return reason
        together = {**self._values, **{n: float(v) for n, v in values.items()}}
        for name in values:
            rule = self.definition(name).rule
            reason = rule(name, together[name], together) if rule is not None else None
            if reason is not None:
                return reason
        return None

    def set(self, name: str, value: float) -> float:
        """Set a value; raise ParamError (old value kept) when refused. Returns the value."""
        reason = self.check(name, value)
        if reason is not None:
            raise ParamError(reason)
        v = float(value)
        if self.definition(name).type == PARAM_TYPE_INT:
            v = float(round(v))
        if self._values[name] != v:
            self._values[name] = v
            for cb in self._subscribers:
                cb(name, v)
        return v

    def update(self, values: dict[str, float]) -> list[str]:
        """Set many values; all-or-nothing (rules judge the values together, so
        ATT_RATE_HZ and POS_RATE_HZ may rise in one update). Returns the names changed;
        raises ParamError."""
        reason = self._check_together(values)
        if reason is not None:
            raise ParamError(reason)
        changed = [n for n, v in values.items() if self._values[n] != float(v)]
        for name in changed:       # no rule is asked again half-way through
            v = float(values[name])
            if self.definition(name).type == PARAM_TYPE_INT:
                v = float(round(v))
            self._values[name] = v
        for name in changed:
            for cb in self._subscribers:
                cb(name, self._values[name])
        return changed

    def reset_defaults(self) -> None:
        self.update({d.name: d.default for d in self._defs})
