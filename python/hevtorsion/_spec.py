"""The one place where Python objects become the plain dicts of the core's contract (`_core.pyi`).

The builder, the bench and later the scenarios and sweeps all go through here, so the
layout of `spec` and `options` is written down once. Values are only type-checked here;
ranges are checked by the core (`_core.check`, as each builder call is made), which names
the element and the value.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping

from . import _check
from .driveline.damper import Damper
from .errors import ModelError
from .driveline.sources import Constant, Harmonic, Servo, Table

KINDS = ("nodes", "shafts", "gears", "planetaries", "clutches", "dampers", "sources")


def empty() -> dict:
    return {kind: [] for kind in KINDS}


def node(name: str, inertia) -> dict:
    return {"name": _check.name("node name", name),
            "inertia": _check.number(f"inertia of node {name!r}", inertia)}


def junction(name: str) -> dict:
    return {"name": _check.name("node name", name), "inertia": None}


def shaft(name: str, a: str, b: str, stiffness, damping) -> dict:
    return {"name": name, "a": _check.name(f"{name}.a", a), "b": _check.name(f"{name}.b", b),
            "stiffness": _check.number(f"{name}.stiffness", stiffness),
            "damping": _check.number(f"{name}.damping", damping)}


def gear(name: str, a: str, b: str, ratio) -> dict:
    return {"name": name, "a": _check.name(f"{name}.a", a), "b": _check.name(f"{name}.b", b),
            "ratio": _check.number(f"{name}.ratio", ratio)}


def planetary(name: str, sun: str, carrier: str, ring: str, ratio) -> dict:
    return {"name": name, "sun": _check.name(f"{name}.sun", sun),
            "carrier": _check.name(f"{name}.carrier", carrier),
            "ring": _check.name(f"{name}.ring", ring),
            "ratio": _check.number(f"{name}.ratio", ratio)}


def _capacity(param: str, value) -> float | dict:
    if isinstance(value, Table):
        return {"t": list(value.t), "torque": list(value.torque)}
    if isinstance(value, (str, bytes, bool)) or not isinstance(value, numbers.Real):
        raise ModelError(f"{param} must be a real number or an ht.Table, got {value!r}")
    return _check.number(param, value)


def clutch(name: str, a: str, b: str, capacity, kinetic) -> dict:
    capacity = _capacity(f"{name}.capacity", capacity)
    return {"name": name, "a": _check.name(f"{name}.a", a), "b": _check.name(f"{name}.b", b),
            "capacity": capacity,
            "kinetic": capacity if kinetic is None else _capacity(f"{name}.kinetic", kinetic)}


def _windows(windows):
    return None if windows is None else [[lo, hi] for lo, hi in windows]


def damper(name: str, input: str, output: str, d: Damper) -> dict:
    if not isinstance(d, Damper):
        raise ModelError(f"{name}: damper must be an ht.Damper, got {d!r}")
    s = d.spring
    return {
        "name": name,
        "input": _check.name(f"{name}.input", input),
        "output": _check.name(f"{name}.output", output),
        "drive_rates": list(s.drive_rates), "drive_angles": list(s.drive_angles),
        "coast_rates": list(s.coast_rates), "coast_angles": list(s.coast_angles),
        "viscous": d.viscous,
        "hysteresis": [{"hysteresis": e.hysteresis,
                        "drive_windows": _windows(e.drive_windows),
                        "coast_windows": _windows(e.coast_windows),
                        "play": e.play} for e in d.hysteresis],
        "limiter": None if d.limiter is None else {
            "static": d.limiter.static, "kinetic": d.limiter.kinetic,
            "plate_inertia": d.limiter.plate_inertia},
    }


def source(node: str, src, sensor: str | None = None) -> dict:
    node = _check.name("torque node", node)
    entry = _source(node, src)
    if sensor is not None:
        entry["sensor"] = _check.name("torque sensor", sensor)
    return entry


def _source(node: str, src) -> dict:
    if hasattr(src, "_core_dict"):
        return {"node": node, **src._core_dict()}
    if isinstance(src, Constant):
        return {"node": node, "kind": "constant", "torque": src.torque}
    if isinstance(src, Table):
        return {"node": node, "kind": "table", "t": list(src.t), "torque": list(src.torque)}
    if isinstance(src, Harmonic):
        return {"node": node, "kind": "harmonic", "mean": src.mean,
                "amplitudes": list(src.amplitudes), "omegas": list(src.omegas),
                "phases": list(src.phases)}
    if isinstance(src, Servo):
        return {"node": node, "kind": "servo", "t": list(src.t), "angle": list(src.angle),
                "stiffness": src.stiffness, "damping": src.damping}
    raise ModelError(
        f"torque source on node {node!r} must be ht.Constant, ht.Table, ht.Harmonic, ht.Servo,"
        f" ht.Engine, ht.HarmonicEngine, ht.Motor or ht.RoadLoad, got {src!r}")


def _optional(param: str, value):
    return None if value is None else _check.number(param, value)


def options(t_end, *, sample_rate=None, rtol=1e-6, atol=1e-9, max_step=None,
            initial: Mapping | None = None, max_steps=1_000_000, method="esdirk32",
            outputs=None) -> dict:
    if initial is not None and not isinstance(initial, Mapping):
        raise ModelError(f"initial must be a dict of node -> (angle, speed), got {initial!r}")
    start = {}
    for key, state in (initial or {}).items():
        _check.name("initial node", key)
        try:
            angle, speed = state
        except (TypeError, ValueError):
            raise ModelError(
                f"initial[{key!r}] must be an (angle, speed) pair, got {state!r}") from None
        start[key] = (_check.number(f"initial[{key!r}] angle", angle),
                      _check.number(f"initial[{key!r}] speed", speed))
    out = {"t_end": _check.number("t_end", t_end),
           "rtol": _check.number("rtol", rtol), "atol": _check.number("atol", atol),
           "max_step": _optional("max_step", max_step),
           "sample_rate": _optional("sample_rate", sample_rate),
           "max_steps": _check.count("max_steps", max_steps, minimum=1), "initial": start,
           "method": method}
    if outputs is not None:   # absent: every group; the core checks the names
        out["outputs"] = [_check.name(f"options.outputs[{i}]", name)
                          for i, name in enumerate(_check.sequence("options.outputs", outputs))]
    return out
