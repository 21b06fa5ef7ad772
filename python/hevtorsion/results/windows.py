"""Evaluation windows, declared here and evaluated by the core: as a batch runs
(`ht.sweep`), and on a finished `ht.Result` (`Scenario.windows`, `ht.metrics.evaluate`)
through `_core.evaluate_windows`, which feeds the run's samples through the same code.

A window holds the output samples with start <= t <= end. Each edge is a fixed time
(`Time`), the last output instant less a duration (`End`), or the first output instant, at or
after another edge, where a node's speed is at or above a level (`Crossing`); when the sample
before that instant was below the level, the instant is interpolated linearly between the two.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import _check, _core
from ..errors import ModelError


@dataclass(frozen=True)
class Window:
    """A resolved window: its name and the instants [s] it spans."""

    name: str
    t0: float
    t1: float

    def mask(self, t: np.ndarray) -> np.ndarray:
        return (t >= self.t0) & (t <= self.t1)


@dataclass(frozen=True)
class Time:
    """A fixed instant t [s]."""

    t: float

    def __post_init__(self):
        _check.real("window edge t", self.t)

    def core(self) -> dict:
        return {"kind": "time", "t": float(self.t)}


@dataclass(frozen=True)
class End:
    """The last output instant of the run, less `before` [s]."""

    before: float = 0.0

    def __post_init__(self):
        _check.nonnegative("window edge before", self.before)

    def core(self) -> dict:
        return {"kind": "end", "before": float(self.before)}


@dataclass(frozen=True)
class Crossing:
    """The first instant, at or after the edge `after` (from the start when None), where the
    speed of `node` reaches `level` [rad/s]; `label` says what that level is, for the reader."""

    node: str
    level: float
    after: Time | End | Crossing | None = None
    label: str = ""

    def __post_init__(self):
        _check.name("window edge node", self.node)
        _check.real("window edge level", self.level)

    def core(self) -> dict:
        return {"kind": "crossing", "node": self.node, "level": float(self.level),
                "after": None if self.after is None else self.after.core()}


Edge = Time | End | Crossing


@dataclass(frozen=True)
class WindowSpec:
    """A named window between two edges; `after`, if given, is an edge the window must not
    start before (the engine must be idling before an idle window of fixed length opens)."""

    name: str
    start: Edge
    end: Edge
    after: Edge | None = None

    def __post_init__(self):
        _check.name("window name", self.name)
        for which in ("start", "end", "after"):
            edge = getattr(self, which)
            if not isinstance(edge, (Time, End, Crossing)) and not (which == "after" and edge is None):
                raise ModelError(f"window {self.name!r}: {which} must be a Time, End or Crossing edge, got {edge!r}")

    def core(self) -> dict:
        return {"name": self.name, "start": self.start.core(), "end": self.end.core(),
                "after": None if self.after is None else self.after.core()}


def evaluate_core(specs: Sequence[WindowSpec], result, signals: list[dict], context: str = "window") -> dict:
    """The core's evaluation of the windows `specs` and the core's signal dicts `signals`
    on a run (the dict `_core.evaluate_windows` returns); its errors name `context`."""
    recorded = result._raw.get("outputs")
    if recorded is not None:   # speeds find the crossings; each signal reads its own group
        groups = {"damper_angle": "dampers", "damper_torque": "dampers"}
        for group in dict.fromkeys(["speed"] + [groups.get(s["quantity"], s["quantity"]) for s in signals]):
            if group not in recorded:
                raise ModelError(f'{context}: {group} was not recorded: simulate(..., outputs=...) must'
                                 f' include "{group}" (recorded: {list(recorded)})',
                                 parameter="outputs", value=group)
    try:
        return _core.evaluate_windows(result._raw, {"windows": [s.core() for s in specs], "signals": signals})
    except ModelError as e:
        raise ModelError(f"{context}: {e}", element=e.element, parameter=e.parameter, value=e.value) from None


def evaluate(specs: Sequence[WindowSpec], result, context: str = "window") -> dict[str, Window]:
    """Every window of `specs` resolved on a run, by name. An edge never reached by the end of
    the run, a window starting before its `after` edge or holding no sample is a ModelError."""
    raw = evaluate_core(specs, result, [], context)
    return {str(n): Window(str(n), float(t0), float(t1)) for n, t0, t1 in zip(raw["windows"], raw["t0"], raw["t1"])}
