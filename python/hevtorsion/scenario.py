"""`ht.Scenario`: any model, how to run it, and the windows of a run that are evaluated.

A scenario is what `ht.sweep` runs and what `ht.metrics` evaluates: a model, its end time
and initial state, and named evaluation windows (`ht.windows`: `Time`, `End`, `Crossing`
edges). Windows default to one window, "run", over the whole run. The paper's operating
conditions (`ht.scenarios`) are scenarios of the E-CVT model; one's own driveline is wrapped
the same way (docs/own_driveline.md).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import _check, _spec
from .errors import ModelError
from .driveline.model import Model
from .results.result import Result
from .results.windows import Crossing, End, Time, Window, WindowSpec, evaluate

#: the default windows: the whole run
WHOLE_RUN = (WindowSpec("run", Time(0.0), End()),)


def _edge(window: str, which: str, edge):
    """A window edge; a plain number is a fixed time [s]."""
    if isinstance(edge, (Time, End, Crossing)):
        return edge
    return Time(_check.real(f"window {window!r} {which}", edge))


def as_window_specs(windows) -> tuple[WindowSpec, ...]:
    """Windows as a sequence of `WindowSpec`, or a dict name -> (start, end) whose edges are
    `Time`/`End`/`Crossing` or times [s]; None is the whole run."""
    if windows is None:
        return WHOLE_RUN
    if isinstance(windows, Mapping):
        specs = []
        for name, edges in windows.items():
            try:
                start, end = edges
            except (TypeError, ValueError):
                raise ModelError(f"windows[{name!r}] must be a (start, end) pair of edges, got {edges!r}") from None
            specs.append(WindowSpec(name, _edge(name, "start", start), _edge(name, "end", end)))
        specs = tuple(specs)
    elif isinstance(windows, Sequence) and not isinstance(windows, (str, bytes)):
        specs = tuple(windows)
        for w in specs:
            if not isinstance(w, WindowSpec):
                raise ModelError(f"windows must hold ht.windows.WindowSpec entries, got {w!r}")
    else:
        raise ModelError(f"windows must be a list of WindowSpec or a dict name -> (start, end), got {windows!r}")
    if not specs:
        raise ModelError("windows is empty; leave it out for the whole run")
    names = [w.name for w in specs]
    if len(set(names)) != len(names):
        raise ModelError(f"windows: names {names} repeat")
    return specs


def nodes(model: Model) -> list[str]:
    """The nodes of a model's results: its own and the plate each torque limiter adds."""
    spec = model._spec
    return ([n["name"] for n in spec["nodes"]]
            + [f"{d['name']}.plate" for d in spec["dampers"] if d["limiter"] is not None])


def _crossing_nodes(edge):
    while isinstance(edge, Crossing):
        yield edge.node
        edge = edge.after


@dataclass(init=False)
class Scenario:
    """A model, how to run it, and how to find its evaluation windows in a run.

    `Scenario(model, t_end, initial=None, windows=None, *, name="scenario", sample_rate=10e3,
    rtol=1e-6, atol=1e-8, info=None)`. initial maps node -> (angle [rad], speed [rad/s]);
    windows is a list of `ht.windows.WindowSpec` or a dict name -> (start, end) of edges or
    times [s] (see `as_window_specs`), the whole run by default. The form
    `Scenario(name, model, t_end, initial, windows, ...)` is accepted too.
    """

    name: str
    model: Model
    t_end: float
    initial: dict
    window_specs: tuple[WindowSpec, ...]
    sample_rate: float
    rtol: float
    atol: float
    info: dict = field(default_factory=dict)

    def __init__(self, *args, **kwargs):
        if len(args) > 1 and isinstance(args[0], str) and isinstance(args[1], Model):   # (name, model, ...)
            if "name" in kwargs:
                raise ModelError("Scenario: name is given twice")
            kwargs["name"], args = args[0], args[1:]
        self._init(*args, **kwargs)

    def _init(self, model: Model, t_end: float, initial: Mapping | None = None, windows=None, *,
              name: str = "scenario", sample_rate: float = 10_000.0, rtol: float = 1e-6,
              atol: float = 1e-8, info: Mapping | None = None, window_specs=None):
        if window_specs is not None:                  # the field's name, as dataclasses.replace passes it
            if windows is not None:
                raise ModelError("Scenario: give windows or window_specs, not both")
            windows = window_specs
        if not isinstance(model, Model):
            raise ModelError(f"Scenario: model must be an ht.Model, got {model!r}")
        self.name = _check.name("Scenario name", name)
        self.model = model
        self.t_end = _check.positive("Scenario t_end", t_end)
        # the run options' types, checked once here rather than in every case of a sweep
        _spec.options(self.t_end, sample_rate=sample_rate, rtol=rtol, atol=atol, initial=initial)
        known = nodes(model)
        for node in initial or {}:
            if node not in known:
                raise ModelError(f"Scenario {self.name}: initial[{node!r}] is not a node of the model "
                                 f"(nodes: {', '.join(known)})")
        self.initial = dict(initial or {})
        self.window_specs = as_window_specs(windows)
        for w in self.window_specs:
            for edge in (w.start, w.end, w.after):
                for node in _crossing_nodes(edge):
                    if node not in known:
                        raise ModelError(f"Scenario {self.name}: window {w.name!r} crosses a speed of node "
                                         f"{node!r}, which is not in the model (nodes: {', '.join(known)})")
        self.sample_rate = sample_rate
        self.rtol = rtol
        self.atol = atol
        self.info = dict(info or {})

    def run(self, *, outputs: Sequence[str] | None = None, **options) -> Result:
        """The model simulated to t_end from the initial state; `options` override the
        scenario's (sample_rate, rtol, atol, max_step, max_steps) or add `Model.simulate`'s
        (method). outputs names the groups to record (`Model.simulate`), by default all but
        the energy ledger;
        outputs=("speed",) is the cheapest run that still finds speed windows."""
        opts = dict(t_end=self.t_end, sample_rate=self.sample_rate, rtol=self.rtol, atol=self.atol,
                    initial=self.initial)
        opts.update(options)
        return self.model.simulate(**opts, outputs=outputs)

    def windows(self, result: Result) -> dict[str, Window]:
        """Each window resolved on a run by the core (as `ht.sweep` resolves it): name -> the
        instants it spans."""
        return evaluate(self.window_specs, result, f"scenario {self.name}")

    def signals(self, result: Result, names: Sequence[str] | None = None) -> dict[str, dict[str, np.ndarray]]:
        """Per window: "t" and each signal (`ht.metrics.signal` names, "<node>.speed",
        "<node>.accel", "<damper>.angle", "<damper>.torque"; default every node's and
        damper's), SI units."""
        from .results import metrics

        names = metrics.default_signals(self.model) if names is None else list(names)
        metrics.check_signals(names, self.model, f"scenario {self.name}")
        out = {}
        for wname, w in self.windows(result).items():
            k = w.mask(result.t)
            out[wname] = {"t": result.t[k], **{n: metrics.signal(result, n)[k] for n in names}}
        return out
