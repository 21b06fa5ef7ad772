"""Scenario files: one of the paper's operating conditions by kind, with its damper, the scenario
function's other keyword arguments, and run options.

The arguments a kind takes are read from its function's signature and type hints, so an
argument added to `ht.scenarios.engine_start` is at once a key of the `[scenario]` table.
"""

from __future__ import annotations

import inspect
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from ..zhang2024 import scenarios
from ..driveline.damper import Damper
from ..errors import ModelError
from ..results.result import Result
from . import _options, _typed
from . import damper as damper_table
from ._read import Table

#: the scenario kinds a file may name
KINDS = scenarios.KINDS
#: the options of `Scenario.run` a file may set (the end time is the scenario's `t_end`)
RUN_OPTIONS = ("sample_rate", "rtol", "atol", "max_step", "max_steps", "outputs")


def parameters(kind: str) -> dict[str, inspect.Parameter]:
    """The keyword arguments of a kind's function other than the damper."""
    return {name: p for name, p in inspect.signature(KINDS[kind]).parameters.items()
            if name != "damper"}


@dataclass(frozen=True)
class ScenarioFile:
    """A scenario as a file holds it. `arguments` are keyword arguments of the kind's function
    (SI, as in Python); `simulate` are options of `Scenario.run`. A damper of None is the
    function's default."""

    kind: str
    damper: Damper | None = None
    arguments: Mapping = field(default_factory=dict)
    simulate: Mapping = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ModelError(f"scenario kind {self.kind!r} is not one of {', '.join(map(repr, KINDS))}")
        if self.damper is not None and not isinstance(self.damper, Damper):
            raise ModelError(f"scenario damper must be an ht.Damper or None, got {self.damper!r}")
        known = parameters(self.kind)
        for name in self.arguments:
            if name not in known:
                raise ModelError(f"scenario {self.kind} has no argument {name!r}; it takes "
                                 f"{', '.join(known)}")
        for name in self.simulate:
            if name not in RUN_OPTIONS:
                raise ModelError(f"scenario run option {name!r} is not one of {', '.join(RUN_OPTIONS)}")
        # None is what an absent key means, so it is kept only where it is not the default
        object.__setattr__(self, "arguments", {k: v for k, v in self.arguments.items()
                                               if not (v is None and known[k].default is None)})
        object.__setattr__(self, "simulate", dict(self.simulate))

    def build(self) -> scenarios.Scenario:
        return KINDS[self.kind](self.damper, **self.arguments)

    def run(self, outputs: Sequence[str] | None = None) -> Result:
        """The file's scenario run with its options; `outputs`, when given, replaces the
        file's own (as `Scenario.run` takes them)."""
        options = dict(self.simulate)
        if outputs is not None:
            options["outputs"] = outputs
        return self.build().run(**options)


def read(t: Table, simulate: Table | None) -> ScenarioFile:
    kind = t.string("kind", tuple(KINDS))
    damper = t.table("damper", None)
    hints = typing.get_type_hints(KINDS[kind])
    arguments = {}
    for name in parameters(kind):
        raw = t.raw(name, None)
        if raw is not None:
            arguments[name] = _typed.value(t.key(name), raw, hints[name])
    damper = None if damper is None else damper_table.read(damper)
    t.done()
    options = {} if simulate is None else _options.read(simulate, with_end=False)
    return ScenarioFile(kind, damper, arguments, options)


def dump(s: ScenarioFile) -> dict:
    hints = typing.get_type_hints(KINDS[s.kind])
    table = {"kind": s.kind}
    for name, v in s.arguments.items():
        if v is None:
            raise ModelError(f"scenario.{name} = None cannot be written to a file (an absent key "
                             f"means the default, {parameters(s.kind)[name].default!r})")
        table[name] = _typed.dump(v, hints[name])
    if s.damper is not None:
        table["damper"] = damper_table.dump(s.damper)
    out = {"scenario": table}
    if s.simulate:
        out["simulate"] = _options.dump(s.simulate)
    return out
