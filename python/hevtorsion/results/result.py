"""`ht.Result`: the core's columnar output as numpy arrays, looked up by node and element name."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ModelError

@dataclass(frozen=True)
class Event:
    """A change of state: at time t, element went from state `before` to state `after`."""

    t: float
    element: str
    before: str
    after: str


@dataclass(frozen=True)
class Energy:
    """The energy ledger [J], each an array over the output instants.

    kinetic and potential are stored energy; viscous and friction the energy dissipated so far;
    source the work done by the torque sources so far. residual is what fails to balance,
    a measure of the integration error.
    """

    kinetic: np.ndarray
    potential: np.ndarray
    viscous: np.ndarray
    friction: np.ndarray
    source: np.ndarray
    residual: np.ndarray


#: the output groups a run can record (`Model.simulate(..., outputs=...)`), in the core's order
OUTPUTS = ("angle", "speed", "accel", "dampers", "friction", "source_torque", "torques", "energy")
#: what a run records unless `outputs` is given: every group but the energy ledger, a check on
#: the integration that costs a quadrature per step and two energies per sample
DEFAULT_OUTPUTS = tuple(g for g in OUTPUTS if g != "energy")


class Result:
    """Time histories of one simulation. Columns are numpy views into the core's arrays.

    `outputs` lists the groups the run recorded (`DEFAULT_OUTPUTS`, every group but "energy",
    unless `simulate` was given `outputs`); reading a group that was not recorded raises a
    ModelError that says how to record it.
    """

    def __init__(self, raw: dict):
        self._raw = raw
        self.t: np.ndarray = raw["t"]
        self.node_names: list[str] = list(raw["node_names"])
        self.damper_names: list[str] = list(raw["damper_names"])
        self.friction_names: list[str] = list(raw["friction_names"])
        self.torque_names: list[str] = list(raw["torque_names"])
        self._node = {n: i for i, n in enumerate(self.node_names)}
        self._damper = {n: i for i, n in enumerate(self.damper_names)}
        self._friction = {n: i for i, n in enumerate(self.friction_names)}
        self._torque = {n: i for i, n in enumerate(self.torque_names)}
        self.events: list[Event] = [Event(float(t), str(e), str(b), str(a))
                                    for t, e, b, a in raw["events"]]
        self.stats: dict = dict(raw["stats"])
        self.outputs: tuple[str, ...] = tuple(raw["outputs"])

    @property
    def energy(self) -> Energy:
        """The energy ledger (the "energy" group)."""
        self._need("energy")
        return Energy(**{k: self._raw["energy"][k] for k in
                         ("kinetic", "potential", "viscous", "friction", "source", "residual")})

    def __repr__(self) -> str:
        recorded = "" if self.outputs == DEFAULT_OUTPUTS else f", outputs {list(self.outputs)}"
        return (f"<ht.Result {len(self.t)} samples to t={self.t[-1]:g} s, nodes {self.node_names},"
                f" {len(self.events)} events{recorded}>")

    def _need(self, group: str) -> None:
        if group not in self.outputs:
            raise ModelError(f'{group} was not recorded: simulate(..., outputs=...) must include'
                             f' "{group}" (recorded: {list(self.outputs)})',
                             parameter="outputs", value=group)

    def _column(self, group: str, key: str, index: int) -> np.ndarray:
        self._need(group)
        return self._raw[key][:, index]

    @staticmethod
    def _index(table: dict[str, int], what: str, name: str) -> int:
        try:
            return table[name]
        except (KeyError, TypeError):
            raise ModelError(f"no {what} named {name!r}; known: {sorted(table)}") from None

    def _damper_index(self, name: str | None) -> int:
        if name is not None:
            return self._index(self._damper, "damper", name)
        if len(self.damper_names) != 1:
            raise ModelError(f"the model has {len(self.damper_names)} dampers"
                             f" {self.damper_names}; name the one you mean")
        return 0

    def angle(self, node: str) -> np.ndarray:
        """Angle [rad] of a node."""
        return self._column("angle", "angle", self._index(self._node, "node", node))

    def speed(self, node: str) -> np.ndarray:
        """Speed [rad/s] of a node."""
        return self._column("speed", "speed", self._index(self._node, "node", node))

    def accel(self, node: str) -> np.ndarray:
        """Acceleration [rad/s^2] of a node, from the equations of motion at each output instant."""
        return self._column("accel", "accel", self._index(self._node, "node", node))

    def source_torque(self, node: str) -> np.ndarray:
        """Torque [N m] the torque sources on a node put on it (engine, motor, road load),
        summed, positive in the node's positive sense of rotation."""
        return self._column("source_torque", "source_torque", self._index(self._node, "node", node))

    def damper_angle(self, name: str | None = None) -> np.ndarray:
        """Wind-up angle [rad] across the springs; name may be left out when there is one damper."""
        return self._column("dampers", "damper_angle", self._damper_index(name))

    def damper_torque(self, name: str | None = None) -> np.ndarray:
        """Torque [N m] the damper passes to its output: springs, friction and viscous term."""
        return self._column("dampers", "damper_torque", self._damper_index(name))

    def limiter_slip(self, name: str | None = None) -> np.ndarray:
        """Accumulated slip [rad] of the damper's torque limiter (zero without a limiter)."""
        return self._column("dampers", "limiter_slip", self._damper_index(name))

    def friction_state(self, name: str) -> np.ndarray:
        """State of a friction coupling: 0 stuck, 1 slipping forward, -1 slipping backward.

        Couplings are the clutches by name and, per damper, "<damper>.hysteresis" (its friction
        elements together; none without friction elements) and "<damper>.limiter"; see
        `friction_names`. A free-play plate's
        own contacts ("<damper>.hysteresis[i]": free, contact+, contact-) are in `events`.
        """
        return self._column("friction", "friction_state", self._index(self._friction, "friction element", name))

    def friction_torque(self, name: str) -> np.ndarray:
        """Torque [N m] a friction coupling transmits."""
        return self._column("friction", "friction_torque", self._index(self._friction, "friction element", name))

    def torque(self, name: str) -> np.ndarray:
        """Torque [N m] an element carries, on the output grid: a shaft, gear, planetary set,
        clutch or damper by its name (`torque_names`), or a damper's "<damper>.limiter" or
        "<damper>.hysteresis" coupling. Positive when the element passes torque from its first
        node to its second (a to b, a damper's input to its output); a gear's is the torque
        at a (b receives ratio times it), a planetary set's the torque the sun puts in (the
        carrier puts in -(1 - i0) times it, the ring -i0 times it). Rigid gears and planetary
        sets report their constraint reaction; docs/conventions.md has the details."""
        if name in self._torque:
            return self._column("torques", "torque", self._torque[name])
        if name in self._friction:
            return self.friction_torque(name)
        known = self.torque_names + [n for n in self.friction_names if n not in self._torque]
        raise ModelError(f"no element named {name!r} carries a torque; known: {known}")

    def columns(self) -> dict[str, np.ndarray]:
        """Every recorded time history by name, t first: one column per node quantity, damper,
        friction coupling, element torque and energy term, named like "speed[engine]" (SI
        units); the groups not recorded are left out."""
        rec = set(self.outputs)
        columns: dict[str, np.ndarray] = {"t": self.t}
        for q in ("angle", "speed", "accel"):
            for n in self.node_names if q in rec else ():
                columns[f"{q}[{n}]"] = getattr(self, q)(n)
        for q in ("damper_angle", "damper_torque", "limiter_slip"):
            for n in self.damper_names if "dampers" in rec else ():
                columns[f"{q}[{n}]"] = getattr(self, q)(n)
        for q in ("friction_state", "friction_torque"):
            for n in self.friction_names if "friction" in rec else ():
                columns[f"{q}[{n}]"] = getattr(self, q)(n)
        for n in self.torque_names if "torques" in rec else ():
            columns[f"torque[{n}]"] = self.torque(n)
        if "energy" in rec:
            for k, v in vars(self.energy).items():
                columns[f"energy[{k}]"] = v
        return columns

    def to_pandas(self):
        """The columns as a wide table indexed by t."""
        import pandas as pd

        columns = self.columns()
        return pd.DataFrame(columns, index=pd.Index(columns.pop("t"), name="t"))

    def plot(self, nodes: list[str] | None = None):
        """Speed and acceleration of the nodes (all by default) against time and, when the model
        has dampers, their wind-up angle and torque, each as far as it was recorded; returns
        the figure."""
        import matplotlib.pyplot as plt

        nodes = self.node_names if nodes is None else list(nodes)
        rec = set(self.outputs)
        rows = []
        if "speed" in rec:
            rows.append(("speed [rad/s]", [(n, self.speed(n)) for n in nodes]))
        if "accel" in rec:
            rows.append(("acceleration [rad/s²]", [(n, self.accel(n)) for n in nodes]))
        if self.damper_names and "dampers" in rec:
            rows += [("damper angle [rad]", [(n, self.damper_angle(n)) for n in self.damper_names]),
                     ("damper torque [N m]", [(n, self.damper_torque(n)) for n in self.damper_names])]
        if not rows:
            raise ModelError(f"nothing to plot: the run recorded {list(self.outputs)}; plot needs"
                             f" simulate(..., outputs=...) to include 'speed', 'accel' or 'dampers'")
        fig, axes = plt.subplots(len(rows), 1, sharex=True, figsize=(8, 2.5 * len(rows)), squeeze=False)
        axes = axes[:, 0]
        for ax, (label, lines) in zip(axes, rows):
            for name, y in lines:
                ax.plot(self.t, y, label=name)
            ax.set_ylabel(label)
            ax.legend(loc="upper left", fontsize="small", ncol=min(len(lines), 5))
        axes[-1].set_xlabel("t [s]")
        fig.tight_layout()
        return fig
