"""hevtorsion: torsional vibration of hybrid-vehicle drivelines and clutch torsional damper design.

The engine is a compiled Rust core (`hevtorsion._core`); this package builds its input and
wraps its output. SI units throughout; `deg`, `rpm`, `to_deg`, `to_rpm` convert at the edges.
"""

from . import files
from .design.bench import BenchResult, torsion_test
from .driveline.damper import Damper, FrictionElement, Limiter, Spring
from .design.disc_spring import DiscSpring
from .errors import ModelError, SolverError
from .driveline.machines import CarrierControl, Engine, HarmonicEngine, IdleGovernor, Motor, RoadLoad, SpeedControl, TorqueCommand
from .analysis.modal import Campbell, Modal, campbell
from .driveline.model import Model
from .zhang2024.optimize import optimize_damper
from .results.result import OUTPUTS, Energy, Event, Result
from .driveline.sources import Constant, Harmonic, Servo, Table
from .scenario import Scenario
from .analysis.sweep import SweepResult
from .units import deg, rpm, to_deg, to_rpm
from .zhang2024 import dampers, lever, powertrain, realism, scenarios
from .results import metrics, windows
from .analysis import sweep  # noqa: E402  (modules of the public API; sweep is callable)

__all__ = [
    "Model", "Damper", "Spring", "FrictionElement", "Limiter", "DiscSpring",
    "Constant", "Table", "Harmonic", "Servo",
    "CarrierControl", "Engine", "IdleGovernor", "HarmonicEngine", "Motor", "SpeedControl", "TorqueCommand", "RoadLoad",
    "Modal", "Campbell", "campbell", "Scenario",
    "Result", "Event", "Energy", "OUTPUTS", "torsion_test", "BenchResult",
    "sweep", "SweepResult", "optimize_damper",
    "ModelError", "SolverError", "deg", "rpm", "to_deg", "to_rpm",
    "dampers", "lever", "metrics", "powertrain", "realism", "scenarios", "windows",
]
__version__ = "0.1.0"

# The modules' paths before the package was split into subpackages: importable for one release.
import importlib as _importlib  # noqa: E402
import sys as _sys  # noqa: E402

_MOVED = {
    "model": "driveline.model",
    "damper": "driveline.damper",
    "sources": "driveline.sources",
    "machines": "driveline.machines",
    "result": "results.result",
    "windows": "results.windows",
    "metrics": "results.metrics",
    "report": "results.report",
    "modal": "analysis.modal",
    "sweep": "analysis.sweep",
    "validation": "analysis.validation",
    "disc_spring": "design.disc_spring",
    "bench": "design.bench",
    "powertrain": "zhang2024.powertrain",
    "lever": "zhang2024.lever",
    "scenarios": "zhang2024.scenarios",
    "dampers": "zhang2024.dampers",
    "paper": "zhang2024.published",
    "study": "zhang2024.study",
    "study_report": "zhang2024.study_report",
    "figures": "zhang2024.figures",
    "optimize": "zhang2024.optimize",
    "realism": "zhang2024.realism",
}
for _old, _new in _MOVED.items():
    _module = _importlib.import_module(f"{__name__}.{_new}")
    _sys.modules[f"{__name__}.{_old}"] = _module
    if _old not in globals():
        globals()[_old] = _module
del _old, _new, _module
