"""Type stubs for the compiled Rust core (`hevtorsion._core`).

The Python layer talks to Rust through one call per simulation, `simulate(spec, options)`,
or one per batch of cases, `simulate_batch`.
`spec` and `options` are plain dicts built in one place (`hevtorsion/_spec.py`); the core
reads them into the structs of rust/spec.rs, the same structs the benches' fixtures and the
fuzz target are read into. Every list of `spec` may be left out (empty); inside an entry every
key is required unless marked optional. A key of the wrong type, a missing one or an unknown
kind raises ModelError naming the entry (its name, or "source on <node>"), the key path inside
it (`parameter`, e.g. "hysteresis[1].play") and the value given. Keys are the public names of
the Python classes: a damper's `hysteresis` (ht.FrictionElement), a limiter's `static` and
`kinetic`, a clutch's `capacity` and `kinetic`. The result is a dict of numpy arrays that the
Rust side hands over without copying.

spec = {
  "nodes":       [{"name": str, "inertia": float | None}],           # None: massless junction; "ground" is implicit
  "shafts":      [{"name": str, "a": str, "b": str, "stiffness": float, "damping": float}],
  "gears":       [{"name": str, "a": str, "b": str, "ratio": float}],   # omega_a = ratio * omega_b
  "planetaries": [{"name": str, "sun": str, "carrier": str, "ring": str, "ratio": float}],
  "clutches":    [{"name": str, "a": str, "b": str, "capacity": capacity, "kinetic": capacity}],
                 # capacity = float | {"t": [float], "torque": [float]} (a table in time); "capacity" is the static one
  "dampers":     [{"name": str, "input": str, "output": str,
                   "drive_rates": [float], "drive_angles": [float],   # len(rates) == len(angles) + 1
                   "coast_rates": [float], "coast_angles": [float],   # angles as positive magnitudes
                   "viscous": float,
                   "hysteresis": [{"hysteresis": float,                # H, full loop width [N m]; optional list
                                   "drive_windows": [[lo, hi]] | None, # None: everywhere on that side
                                   "coast_windows": [[lo, hi]] | None, # magnitudes, lo < hi (hi may be inf)
                                   "play": float}],                    # total free play [rad], 0 = none
                   "limiter": None | {"static": float, "kinetic": float, "plate_inertia": float}}],  # optional
  "sources":     [{"node": str, "kind": "constant", "torque": float}
                | {"node": str, "kind": "table", "t": [float], "torque": [float]}
                | {"node": str, "kind": "harmonic", "mean": float, "amplitudes": [float],
                   "omegas": [float], "phases": [float]}
                | {"node": str, "kind": "servo", "t": [float], "angle": [float],
                   "stiffness": float, "damping": float}
                | {"node": str, "kind": "engine", **engine_defaults()}        # four-stroke engine, the keys of engine_defaults()
                | {"node": str, "kind": "harmonic_engine", "speeds": [float], "mean": [float],
                   "orders": [float], "amplitudes": [[float]], "phases": [float]}
                | {"node": str, "kind": "motor", "max_torque": float, "max_power": float,
                   "control": {"kind": "torque", "t": [float], "torque": [float]}
                            | {"kind": "speed", "t": [float], "target": [float], "kp": float, "ki": float,
                               "enable_t": [float], "enable": [float],
                               "feedforward_t": [float], "feedforward": [float]}
                            | {"kind": "carrier", "i0_own": float, "i0_other": float,
                               "other_max_torque": float, "other_max_power": float,
                               "start": float, "duration": float, "speed": float, "angle0": float,
                               "inertia": float, "ring_coupling": float, "drag_const": float,
                               "drag_smoothing_speed": float, "drag_viscous": float,
                               "ring_demand": float, "kp": float, "ki": float, "integral_limit": float,
                               "enable_t": [float], "enable": [float]},
                   "ripple": [(order, amplitude, phase)]}
                | {"node": str, "kind": "road", "mass": float, "wheel_radius": float,
                   "rolling_resistance": float, "drag_area": float, "air_density": float,
                   "grade": float}],
                 # every source may add "sensor": str | None, the node it measures (a speed controller);
                 # inside a source or a control, a key of the wrong type is named by its entry only
}

options = {"t_end": float, "rtol": float, "atol": float, "max_step": float | None,
           "sample_rate": float | None, "max_steps": int, "method": "esdirk32" | "esdirk43",
           "initial": {node_name: (angle, speed)}}                 # every key but t_end optional
"""

from typing import Any

import numpy as np

# --- exceptions (the classes of hevtorsion/errors.py; see there for their attributes) ---

from .errors import ModelError as ModelError
from .errors import SolverError as SolverError

# --- constants ---

#: Largest number of output values (samples x columns) one call may produce; a request for
#: more is refused up front with a ModelError that names the sizes.
MAX_OUTPUT_VALUES: float

# --- simulation ---

def simulate(spec: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    """Run one simulation. Returns a dict with keys:

    t (n,), node_names [str], angle/speed/accel (n, nodes),
    damper_names [str], damper_angle/damper_torque/limiter_slip (n, dampers),
    friction_names [str] (clutches by name, "<damper>.hysteresis", "<damper>.limiter"),
    friction_state (n, couplings) int8 (0 stuck, 1 slip+, -1 slip-); a damper's friction
    elements form its one hysteresis coupling (none without elements), their free-play states are in the event log,
    friction_torque (n, couplings), source_torque (n, nodes) (the sources' torque on each node),
    torque_names [str] (shafts, gears, planetaries, clutches, dampers by name),
    torque (n, elements): each element's torque, first node to second (docs/conventions.md),
    events [(t, element, before, after)], stats {str: int | float},
    energy {kinetic, potential, viscous, friction, source, residual: (n,)},
    outputs [str]: the groups recorded. options["outputs"] (optional, absent: all but
    "energy") lists the groups to record, "angle", "speed", "accel", "dampers", "friction",
    "source_torque", "torques", "energy"; a group not recorded has 0 rows (energy terms 0
    values).
    """
    ...

class Problem:
    """The core's equations for an integrator in Python (the Rust `solver::problem::Problem`):
    the model `spec` at t = 0 with the initial state of `options` (as `simulate` reads them),
    in its initial stick-slip mode. State y: angles and speeds of the independent coordinates,
    then the sources' states. Event functions are >= 0 while the mode holds; when one crosses
    zero, `apply_event` changes the mode and the integration restarts from the state it returns
    (the number of event functions may change)."""

    y0: np.ndarray
    node_names: list[str]
    breakpoints: list[float]
    n_watches: int

    def __init__(self, spec: dict[str, Any], options: dict[str, Any]) -> None: ...
    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt of the current mode."""
        ...
    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """The analytic Jacobian of the current mode, (dim, dim)."""
        ...
    def watch_values(self, t: float, y: np.ndarray) -> np.ndarray:
        """The current mode's event functions."""
        ...
    def apply_event(self, i: int, t: float, y: np.ndarray) -> np.ndarray:
        """Event function i crossed zero at (t, y): the new mode; returns the state after it."""
        ...
    def node_speeds(self, y: np.ndarray) -> np.ndarray:
        """The speeds of the nodes (in node_names order) in state y."""
        ...

def check(spec: dict[str, Any]) -> None:
    """Check the parameters of a (partial) spec as the core's builder calls do, without
    compiling it (node names are not resolved): raises ModelError naming the first bad one."""
    ...

def simulate_batch(specs: list[dict[str, Any]], options: list[dict[str, Any]],
                   metrics: list[dict[str, Any]], threads: int | None = None,
                   keep_trajectories: bool = False) -> list[dict[str, Any]]:
    """Run many cases on a pool of `threads` workers (all cores when None), the GIL released
    once for the batch; options need a sample_rate. metrics[i] = {"windows": [window],
    "signals": [{"quantity": "speed" | "accel" | "damper_angle" | "damper_torque",
    "element": str}]}, window = {"name": str, "start": edge, "end": edge, "after": edge | None}
    ("after": an edge the window must not start before), edge = {"kind": "time", "t": float}
    | {"kind": "end", "before": float} | {"kind": "crossing", "node": str, "level": float,
    "after": edge | None}.

    Returns, in case order, {"error": None, "windows": [str], "t0", "t1", "count": (windows,),
    "summary": (windows, signals, 5) as mean, min, max, pp, rms, "stats": {...},
    "trajectory": dict as `simulate` returns | None} or, for a failed case,
    {"error": str, "error_kind": "ModelError" | "SolverError", "exception": the exception,
    its element, parameter, value (and t) set as when raised}.
    """
    ...

def evaluate_windows(trajectory: dict[str, Any], metrics: dict[str, Any]) -> dict[str, Any]:
    """The windows and signals of `metrics` (as one entry of `simulate_batch`'s metrics) on a
    finished run, `trajectory` the dict `simulate` returns: its samples fed in order through
    the evaluation `simulate_batch` streams, "end" edges counted from its last instant.
    Returns {"windows": [str], "t0", "t1", "count": (windows,), "summary": (windows,
    signals, 5) as mean, min, max, pp, rms}, as `simulate_batch` does for a case; an edge never
    reached, a window starting before its "after" edge or holding no sample is a ModelError."""
    ...

def modal(spec: dict[str, Any], state: dict[str, Any]) -> dict[str, Any]:
    """Modal analysis linearized about `state` = {"stuck": {coupling: bool} | None,
    "wind_up": {damper: angle} | None} (defaults: every coupling stuck, zero wind-up).
    Returns node_names, frequencies_hz (ascending, rigid modes 0), damping_ratios
    (modal projection), shapes (nodes x modes, largest entry +1)."""
    ...

def torsion_test(damper: dict[str, Any], amplitude: float, offset: float, cycles: int,
                 max_step: float) -> dict[str, Any]:
    """The quasi-static torsion test of one damper (a "dampers" entry of spec; its name,
    input and output are not used), output held, input turned 0 -> offset -> offset + amplitude, then
    `cycles` times to offset - amplitude and back [rad], samples at most max_step apart and at
    every breakpoint. Returns angle (n,) input angle [rad], torque (n,) at the held output
    [N m], wind_up (n,) spring wind-up [rad] (angle - wind_up is the limiter's slip), leg (n,)
    uint index of the path's leg (0 the start, each reversal a new leg), breakaways
    [(sample, +1 | -1)] where the limiter broke away."""
    ...

# --- source helpers ---

def engine_defaults() -> dict[str, Any]:
    """The preset four-stroke engine's parameters (a 2.3 L diesel) as the keys of an
    "engine" source, "governor" a dict (target_speed, kp, ki, max_load, tracking_rate,
    initial_state) or None."""
    ...

def engine_info(source: dict[str, Any]) -> dict[str, float]:
    """Figures of an "engine" source dict: indicated_torque_per_load [N m] and
    mean_reciprocating_inertia [kg m^2]."""
    ...

def road_force(source: dict[str, Any], speed: float) -> tuple[float, float]:
    """The resisting force [N] of a "road" source dict at a vehicle speed [m/s], and its
    derivative [N s/m]: the law the core runs, for steady operating points."""
    ...
