"""The `[simulate]` and `[initial]` tables: keyword arguments of `Model.simulate` / `Scenario.run`."""

from __future__ import annotations

from .. import _check
from ..errors import ModelError
from ._read import Table
from ._units import ANGLE, FREQUENCY, SPEED, TIME

#: argument -> (key stem, quantity) for the options that carry a unit
_TIMED = {"t_end": ("t_end", TIME), "sample_rate": ("sample_rate", FREQUENCY),
          "max_step": ("max_step", TIME)}


def read(t: Table, with_end: bool) -> dict:
    """Run options; `t_end` only where the file, not a scenario, sets the end time."""
    out = {"t_end": t.quantity("t_end", TIME, _check.positive)} if with_end else {}
    for arg in ("sample_rate", "max_step"):
        value = t.quantity(*_TIMED[arg], _check.positive, None)
        if value is not None:
            out[arg] = value
    for arg in ("rtol", "atol"):
        value = t.number(arg, _check.positive, None)
        if value is not None:
            out[arg] = value
    steps = t.integer("max_steps", None)
    if steps is not None:
        out["max_steps"] = _check.count(t.key("max_steps"), steps, minimum=1)
    outputs = t.raw("outputs", None)
    if outputs is not None:   # the output groups to record; the run checks their names
        out["outputs"] = [_check.name(f"{t.key('outputs')}[{i}]", name)
                          for i, name in enumerate(_check.sequence(t.key("outputs"), outputs))]
    t.done()
    return out


def read_initial(t: Table, nodes: list[str]) -> dict:
    """node -> (angle [rad], speed [rad/s]) for some of `nodes`; a missing angle or speed is 0."""
    out = {}
    for node in list(t.data):
        if node not in nodes:
            raise ModelError(f"{t.key(node)} is not a node of the model (nodes: {', '.join(nodes)})")
        state = t.table(node)
        out[node] = (state.quantity("angle", ANGLE, default=0.0),
                     state.quantity("speed", SPEED, default=0.0))
        state.done()
    t.done()
    return out


def dump(options: dict) -> dict:
    out = {}
    for arg, value in options.items():
        if arg in _TIMED:
            stem, q = _TIMED[arg]
            out[f"{stem}_{q.si}"] = value
        elif arg != "initial":
            out[arg] = value
    return out


def dump_initial(initial: dict) -> dict:
    return {node: {"angle_rad": a, "speed_rad_per_s": w} for node, (a, w) in initial.items()}
