"""Model files: the nodes and elements of an `ht.Model`, with the options of `Model.simulate`
and the initial state.

Nodes, shafts, gears, planetaries, clutches and dampers take unit-suffixed keys; a torque
source takes `node`, an optional `sensor`, its `kind` and the fields of its Python class (SI).
A model is saved from its spec, the layout `_spec` hands the core, so what is written is
exactly what the model simulates.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .. import _check, _spec
from ..driveline.damper import Damper, FrictionElement, Limiter, Spring
from ..errors import ModelError
from ..driveline.machines import Engine, HarmonicEngine, Motor, RoadLoad
from ..driveline.model import GROUND, Model
from ..results.result import Result
from ..driveline.sources import Constant, Harmonic, Servo, Table
from . import _options, _typed
from . import damper as damper_table
from ._read import Table as FileTable
from ._read import _MISSING, build
from ._units import DAMPING, INERTIA, RATE, TIME, TORQUE

#: source kind in a file (the core's name) -> its Python class
SOURCES = {"constant": Constant, "table": Table, "harmonic": Harmonic, "servo": Servo,
           "engine": Engine, "harmonic_engine": HarmonicEngine, "motor": Motor, "road": RoadLoad}
#: the keyword arguments of Model.simulate
SIMULATE = tuple(p for p in inspect.signature(Model.simulate).parameters if p != "self")


@dataclass(frozen=True, eq=False)
class ModelFile:
    """A model and how to simulate it: `simulate` holds keyword arguments of `Model.simulate`
    (t_end, sample_rate, rtol, atol, max_step, max_steps, initial, outputs). Two are equal when
    their models have the same spec and their options are the same."""

    model: Model
    simulate: Mapping

    def __post_init__(self):
        if not isinstance(self.model, Model):
            raise ModelError(f"ModelFile.model must be an ht.Model, got {self.model!r}")
        options = dict(self.simulate)
        for name in options:
            if name not in SIMULATE:
                raise ModelError(f"simulate option {name!r} is not one of {', '.join(SIMULATE)}")
        if "t_end" not in options:
            raise ModelError("simulate options need t_end")
        checked = _spec.options(**options)
        if "initial" in options:
            options["initial"] = checked["initial"]
        object.__setattr__(self, "simulate", options)

    def __eq__(self, other) -> bool:
        return (isinstance(other, ModelFile) and self.model.spec() == other.model.spec()
                and self.simulate == other.simulate)

    def run(self, outputs: Sequence[str] | None = None) -> Result:
        """The file's model simulated with its options; `outputs`, when given, replaces the
        file's own (as `Model.simulate` takes them)."""
        options = dict(self.simulate)
        if outputs is not None:
            options["outputs"] = outputs
        return self.model.simulate(**options)


def _named(t: FileTable) -> dict:
    name = t.string("name", default=None)
    return {} if name is None else {"name": name}


def _node(t: FileTable, key: str, nodes: list[str], default: object = ...) -> str | None:
    """A key that names a node, checked against the nodes of the file (and "ground")."""
    name = t.string(key) if default is ... else t.string(key, default=default)
    if name is not None and name not in nodes:
        raise ModelError(f"{t.key(key)} = {name!r} is not a node of the model (nodes: {', '.join(nodes)})")
    return name


def read(t: FileTable, simulate: FileTable, initial: FileTable | None) -> ModelFile:
    m = Model()
    for n in t.tables("nodes"):
        name = n.string("name")
        inertia = n.quantity("inertia", INERTIA, _check.positive, None)
        n.done()
        if inertia is None:
            build(n.path, m.junction, name)
        else:
            build(n.path, m.inertia, name, inertia)
    nodes = [n["name"] for n in m.spec()["nodes"]] + [GROUND]
    for s in t.tables("shafts"):
        args = (_node(s, "a", nodes), _node(s, "b", nodes), s.quantity("stiffness", RATE, _check.nonnegative),
                s.quantity("damping", DAMPING, _check.nonnegative, 0.0))
        build(s.path, m.shaft, *args, **_named(s))
        s.done()
    for g in t.tables("gears"):
        build(g.path, m.gear, _node(g, "a", nodes), _node(g, "b", nodes), g.number("ratio"), **_named(g))
        g.done()
    for p in t.tables("planetaries"):
        args = (_node(p, "sun", nodes), _node(p, "carrier", nodes), _node(p, "ring", nodes), p.number("ratio"))
        build(p.path, m.planetary, *args, **_named(p))
        p.done()
    for c in t.tables("clutches"):
        args = (_node(c, "a", nodes), _node(c, "b", nodes), _capacity(c, "capacity"),
                _capacity(c, "kinetic", None))
        build(c.path, m.clutch, *args, **_named(c))
        c.done()
    for d in t.tables("dampers"):
        ends, name = (_node(d, "input", nodes), _node(d, "output", nodes)), _named(d)
        build(d.path, m.damper, *ends, damper_table.read(d), **name)
    for s in t.tables("sources"):
        node, sensor = _node(s, "node", nodes), _node(s, "sensor", nodes, None)
        source = _typed.read(s, SOURCES[s.string("kind", tuple(SOURCES))])
        build(s.path, m.torque, node, source, sensor=sensor)
    t.done()
    options = _options.read(simulate, with_end=True)
    if initial is not None:
        options["initial"] = _options.read_initial(initial, _nodes(m))
    return ModelFile(m, options)


def _capacity(c: FileTable, stem: str, default: object = _MISSING):
    """A clutch capacity: `<stem>_Nm = number`, or a table in time
    `[<stem>] t_s = [...], torque_Nm = [...]` (an engagement ramp, an `ht.Table`)."""
    if stem not in c.data:
        return c.quantity(stem, TORQUE, _check.nonnegative, default)
    table = c.table(stem)
    out = Table(table.quantities("t", TIME), table.quantities("torque", TORQUE, _check.nonnegative))
    table.done()
    return out


def _dump_capacity(stem: str, value) -> dict:
    if isinstance(value, dict):
        return {stem: {"t_s": value["t"], "torque_Nm": value["torque"]}}
    return {f"{stem}_Nm": value}


def _nodes(m: Model) -> list[str]:
    """The nodes an initial state may name: the model's, and the plate each limiter adds."""
    spec = m.spec()
    return ([n["name"] for n in spec["nodes"]]
            + [f"{d['name']}.plate" for d in spec["dampers"] if d["limiter"] is not None])


def _damper(entry: dict) -> Damper:
    """The `ht.Damper` of a damper's spec entry (the inverse of `_spec.damper`)."""
    spring = Spring(entry["drive_rates"], entry["drive_angles"], entry["coast_rates"],
                    entry["coast_angles"])
    elements = [FrictionElement(f["hysteresis"], f["drive_windows"], f["coast_windows"], f["play"])
                for f in entry["hysteresis"]]
    limiter = None if entry["limiter"] is None else Limiter(**entry["limiter"])
    return Damper(spring, elements, limiter, entry["viscous"])


def _dump_source(i: int, entry: dict) -> dict:
    entry = dict(entry)
    head = {"node": entry.pop("node")}
    if "sensor" in entry:
        head["sensor"] = entry.pop("sensor")
    kind = entry.pop("kind")
    obj = _typed.read(FileTable(f"model.sources[{i}]", entry), SOURCES[kind])
    return {**head, "kind": kind, **_typed.dump(obj)}


def dump(f: ModelFile) -> dict:
    spec = f.model.spec()
    model = {
        "nodes": [{"name": n["name"]} if n["inertia"] is None
                  else {"name": n["name"], "inertia_kgm2": n["inertia"]} for n in spec["nodes"]],
        "shafts": [{"name": s["name"], "a": s["a"], "b": s["b"], "stiffness_Nm_per_rad": s["stiffness"],
                    "damping_Nms_per_rad": s["damping"]} for s in spec["shafts"]],
        "gears": [{"name": g["name"], "a": g["a"], "b": g["b"], "ratio": g["ratio"]}
                  for g in spec["gears"]],
        "planetaries": [{"name": p["name"], "sun": p["sun"], "carrier": p["carrier"], "ring": p["ring"],
                         "ratio": p["ratio"]} for p in spec["planetaries"]],
        "clutches": [{"name": c["name"], "a": c["a"], "b": c["b"], **_dump_capacity("capacity", c["capacity"]),
                      **_dump_capacity("kinetic", c["kinetic"])} for c in spec["clutches"]],
        "dampers": [{"name": d["name"], "input": d["input"], "output": d["output"],
                     **damper_table.dump(_damper(d))} for d in spec["dampers"]],
        "sources": [_dump_source(i, s) for i, s in enumerate(spec["sources"])],
    }
    out = {"model": {k: v for k, v in model.items() if v}, "simulate": _options.dump(f.simulate)}
    if "initial" in f.simulate:         # even when empty, so the options load back equal
        out["initial"] = _options.dump_initial(f.simulate["initial"])
    return out
