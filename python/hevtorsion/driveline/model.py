"""`ht.Model`: a driveline built from nodes and elements, simulated in one call to the core."""

from __future__ import annotations

import copy
from collections.abc import Sequence

from .. import _core, _spec
from .damper import Damper
from ..errors import ModelError
from ..analysis.modal import Modal, modal
from ..results.result import Result

GROUND = "ground"


class Model:
    """A driveline: inertias joined by shafts, gears, planetary sets, dampers and clutches.

    Nodes are named; "ground" exists and never moves. Elements get names like "shaft0",
    "damper0" unless given one; a name is what results and events refer to. Every method
    returns the model, so calls can be chained.
    """

    def __init__(self):
        self._spec = _spec.empty()
        self._nodes: set[str] = {GROUND}
        self._elements: set[str] = set()
        self._counters: dict[str, int] = {}

    def _name(self, kind: str, name: str | None) -> str:
        if name is None:
            n = self._counters.get(kind, 0)
            while f"{kind}{n}" in self._elements:
                n += 1
            name = f"{kind}{n}"
        elif not isinstance(name, str) or not name:
            raise ModelError(f"{kind} name must be a non-empty string, got {name!r}")
        if name in self._elements:
            raise ModelError(f"element name {name!r} is used twice")
        return name

    def _add(self, key: str, entry: dict) -> Model:
        """Have the core check the entry's parameters now, as its own builder does, then keep it."""
        _core.check({key: [entry]})
        self._spec[key].append(entry)
        return self

    def _element(self, key: str, kind: str, name: str | None, make) -> Model:
        """Name, check and keep an element; a refused one takes no name, not even a default."""
        given = self._name(kind, name)
        self._add(key, make(given))
        self._elements.add(given)
        if name is None:
            self._counters[kind] = int(given[len(kind):]) + 1
        return self

    def _node(self, entry: dict) -> Model:
        name = entry["name"]
        if name in self._nodes:
            raise ModelError(f"node {name!r} is defined twice" if name != GROUND
                             else "node name 'ground' is reserved for the fixed reference")
        self._add("nodes", entry)
        self._nodes.add(name)
        return self

    def inertia(self, name: str, J: float) -> Model:
        """A node of inertia J [kg m^2] (finite and > 0)."""
        return self._node(_spec.node(name, J))

    def junction(self, name: str) -> Model:
        """A massless node, where the rigid constraints tie it to nodes that have inertia
        (an idler gear, a shaft end inside a gear train). Left free to move on its own, the
        model is refused, as its motion would be undetermined."""
        return self._node(_spec.junction(name))

    def shaft(self, a: str, b: str, stiffness: float, damping: float = 0.0,
              name: str | None = None) -> Model:
        """A linear spring [N m/rad] with a viscous damper [N m s/rad] in parallel, a to b.
        `res.torque(name)` is k (angle_a - angle_b) + c (speed_a - speed_b), a to b."""
        return self._element("shafts", "shaft", name,
                             lambda n: _spec.shaft(n, a, b, stiffness, damping))

    def gear(self, a: str, b: str, ratio: float, name: str | None = None) -> Model:
        """A rigid gear pair: omega_a = ratio * omega_b. `res.torque(name)` is the torque it
        takes from a; b receives ratio times that."""
        return self._element("gears", "gear", name, lambda n: _spec.gear(n, a, b, ratio))

    def planetary(self, sun: str, carrier: str, ring: str, ratio: float,
                  name: str | None = None) -> Model:
        """A rigid planetary set with signed Willis ratio i0: omega_s = omega_c (1 - i0) + omega_r i0.
        `res.torque(name)` is the torque the sun puts in; the carrier puts in -(1 - i0) and the
        ring -i0 times that."""
        return self._element("planetaries", "planetary", name,
                             lambda n: _spec.planetary(n, sun, carrier, ring, ratio))

    def damper(self, input: str, output: str, damper: Damper, name: str | None = None) -> Model:
        """A clutch torsional damper; wind-up = angle(input) - angle(output)."""
        return self._element("dampers", "damper", name,
                             lambda n: _spec.damper(n, input, output, damper))

    def clutch(self, a: str, b: str, capacity, kinetic=None, name: str | None = None) -> Model:
        """A Coulomb friction coupling: static capacity [N m] and kinetic torque (defaults to
        the capacity), each a number or an `ht.Table` of torque in time (an engagement ramp);
        0 <= kinetic <= capacity at every instant. At zero capacity it slips carrying nothing."""
        return self._element("clutches", "clutch", name,
                             lambda n: _spec.clutch(n, a, b, capacity, kinetic))

    def torque(self, node: str, source, sensor: str | None = None) -> Model:
        """Apply a torque source to a node (ht.Constant, ht.Table, ht.Harmonic, ht.Servo,
        ht.Engine, ht.HarmonicEngine, ht.Motor, ht.RoadLoad). `sensor` is the node a
        controller measures when it is not the one it acts on (a motor's speed loop). The
        source's ranges are checked by the core at once, as every element's are."""
        return self._add("sources", _spec.source(node, source, sensor))

    def spec(self) -> dict:
        """The model as the core's spec dict (a copy: editing it leaves the model alone)."""
        return copy.deepcopy(self._spec)

    def simulate(self, t_end: float, sample_rate: float | None = None, rtol: float = 1e-6,
                 atol: float = 1e-9, max_step: float | None = None, initial: dict | None = None,
                 max_steps: int = 1_000_000, method: str = "esdirk32",
                 outputs: Sequence[str] | None = None) -> Result:
        """Integrate from t = 0 to t_end [s].

        sample_rate [Hz] gives output on a uniform grid from the dense output; None gives the
        accepted steps. initial maps node -> (angle, speed); other nodes start at rest at 0.
        max_steps bounds the work of one call. method: "esdirk32" (third order), "esdirk43"
        (fourth order, fewer steps at tight tolerances) or "rodas5p" (fifth-order Rosenbrock;
        docs/numerics.md compares them).

        outputs names the groups to record: "angle", "speed", "accel" (node accelerations),
        "dampers" (wind-up, torque, limiter slip), "friction" (coupling states and torques),
        "source_torque", "torques" (every element's torque) and "energy" (the ledger). By
        default every group but "energy" (`ht.OUTPUTS` records them all): the ledger checks the
        integration, and its quadrature costs three force evaluations a step. A group left out
        is not computed, so a run that needs only speeds (outputs=("speed",)) is cheaper per
        sample, and the recorded columns are the same bit for bit; t, stats and events are
        always there.
        """
        options = _spec.options(t_end, sample_rate=sample_rate, rtol=rtol, atol=atol,
                                max_step=max_step, initial=initial, max_steps=max_steps,
                                method=method, outputs=outputs)
        return Result(_core.simulate(self._spec, options))

    def modal(self, stuck: dict | None = None, wind_up: dict | None = None) -> Modal:
        """Natural frequencies, damping ratios and mode shapes about a state: every friction
        coupling stuck unless `stuck` says otherwise, dampers in the stage of `wind_up`."""
        return modal(self._spec, stuck=stuck, wind_up=wind_up)
