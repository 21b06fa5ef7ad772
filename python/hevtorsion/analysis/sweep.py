"""Parameter sweeps: many scenarios run in the Rust core at once, metrics streamed per case.

`batch(scenarios)` runs a list of `Scenario`s in one call to the core (a rayon pool, the GIL
released once) and returns each case's window metrics. `sweep(make_scenario, grid)` runs the
product of a grid of parameters in chunks, on this machine's threads or on a Dask cluster,
optionally persisting each finished chunk to a Parquet directory so that an interrupted sweep
resumes where it stopped. `run_grid_file` reads a sweep from a TOML file.

Result columns: the case parameters; for each window W of the scenario, `W.t0`, `W.t1` [s]
and `W.n` (samples); for each window and signal `W.<element>.<quantity>.<stat>` with stat one
of mean, min, max, pp (peak to peak) and rms (of the fluctuation about the window mean); the
solver statistics `stats.<name>`; and `error`, empty unless the case failed (its metrics NaN).
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import itertools
import numbers
import os
import pathlib
import sys
import tomllib
import types
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from tqdm import tqdm

from .. import _check, _core, _spec
from ..zhang2024 import dampers, scenarios
from ..results import metrics as _metrics
from ..errors import ModelError, SolverError
from ..results.result import Result
from ..scenario import Scenario
#: summary statistics of each signal in each window, in the core's order
STATS = _metrics.STATS
#: solver statistics of each case
SOLVER_STATS = ("steps", "rejected_steps", "rhs_evaluations", "jacobian_evaluations",
                "factorizations", "newton_iterations", "events", "wall_time")


@dataclass(frozen=True)
class CaseResult:
    """One case of a batch: its window metrics as records ({window: `ht.metrics.WindowMetrics`},
    empty when it failed), solver statistics, and either an empty `error` or the error that
    stopped it; `result` when trajectories were kept; `exception`, the `ModelError` or
    `SolverError` itself (its `element`, `parameter`, `value`, `t` kept), when the case failed."""

    windows: dict[str, _metrics.WindowMetrics]
    stats: dict[str, float]
    error: str
    result: Result | None = None
    exception: ModelError | SolverError | None = None

    @property
    def metrics(self) -> dict[str, float]:
        """The metrics by column name, as the sweep table holds them (`ht.metrics.flatten`)."""
        return _metrics.flatten(self.windows)


def _signals(metrics: Sequence[str]) -> list[dict]:
    """Signal names "<node>.speed", "<node>.accel", "<damper>.angle", "<damper>.torque" as the core's dicts."""
    if isinstance(metrics, (str, bytes)) or not isinstance(metrics, Sequence) or not metrics:
        raise ModelError(f"metrics must be a non-empty list of signal names, got {metrics!r}")
    return _metrics.core_signals(metrics)


def resolve_metrics(metrics: Sequence[str] | None, scenario: Scenario) -> list[str]:
    """The metric names for cases like `scenario`: by default every signal of its model's own
    nodes and dampers (`ht.metrics.default_signals`); given names are checked against its
    model, so that a typo is refused before any case runs."""
    if metrics is None:
        return _metrics.default_signals(scenario.model)
    _signals(metrics)
    names = list(metrics)
    _metrics.check_signals(names, scenario.model, "metrics")
    return names


def _case_dicts(scenario) -> tuple[dict, dict, list[dict]]:
    if not isinstance(scenario, Scenario):
        raise ModelError(f"make_scenario must return an ht.Scenario, got {scenario!r}")
    options = _spec.options(scenario.t_end, sample_rate=scenario.sample_rate, rtol=scenario.rtol,
                            atol=scenario.atol, initial=scenario.initial)
    return scenario.model._spec, options, [w.core() for w in scenario.window_specs]


def batch(cases: Sequence, metrics: Sequence[str] | None = None, threads: int | None = None,
          keep_trajectories: bool = False) -> list[CaseResult]:
    """Run scenarios in one call to the core on `threads` workers (all cores when None).

    An entry of `cases` may also be an `ht.ModelError` (a case that could not be built); it
    comes back as a failed case. Results are in the order of `cases`, and each is the same,
    bit for bit, whatever the thread count and whichever other cases share the batch. Metrics
    default to, and are checked against, the first runnable case's model (`resolve_metrics`).
    """
    first = next((c for c in cases if not isinstance(c, ModelError)), None)
    if first is not None and not isinstance(first, Scenario):
        raise ModelError(f"make_scenario must return an ht.Scenario, got {first!r}")
    names = [] if first is None else resolve_metrics(metrics, first)
    return _batch(cases, names, threads, keep_trajectories)


def _batch(cases: Sequence, names: Sequence[str], threads: int | None, keep_trajectories: bool = False) -> list[CaseResult]:
    """`batch` with the signal names as they are: a signal naming an element that a case's
    model lacks fails that case alone, in the core."""
    out = []
    for c, r in zip(cases, _outcomes(cases, names, threads, keep_trajectories)):
        if isinstance(c, ModelError):
            out.append(CaseResult({}, {}, _error(c, r), exception=c))
        elif r["error"] is not None:
            out.append(CaseResult({}, {}, _error(c, r), exception=r["exception"]))
        else:
            out.append(CaseResult(_metrics.from_core(r, names), {k: float(v) for k, v in r["stats"].items()}, "",
                                  None if r["trajectory"] is None else Result(r["trajectory"])))
    return out


def _outcomes(cases: Sequence, names: Sequence[str], threads: int | None, keep_trajectories: bool = False) -> list:
    """The core's outcome dict of each case (`_core.simulate_batch`), None for a case that is
    an `ht.ModelError`."""
    if threads is not None:
        _check.count("threads", threads, minimum=1)
    runnable = [c for c in cases if not isinstance(c, ModelError)]
    dicts = [_case_dicts(c) for c in runnable]
    signals = _metrics.core_signals(names)
    done = iter(_core.simulate_batch([d[0] for d in dicts], [d[1] for d in dicts],
                                     [{"windows": d[2], "signals": signals} for d in dicts],
                                     threads, keep_trajectories))
    return [None if isinstance(c, ModelError) else next(done) for c in cases]


def _error(case, outcome) -> str:
    """The `error` column of a case: empty, or the kind and message of what stopped it."""
    if isinstance(case, ModelError):
        return f"ModelError: {case}"
    return "" if outcome["error"] is None else f"{outcome['error_kind']}: {outcome['error']}"


def cases(grid: Mapping[str, Sequence]) -> list[dict]:
    """The cases of a grid: the product of its value lists, the first key varying slowest
    (as nested loops over the keys in their order)."""
    _grid_types(grid)
    keys = list(grid)
    return [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]


def _grid_types(grid) -> dict[str, np.dtype]:
    """The column type of each parameter (bool, int64, float64 or str); only such scalars can be keys."""
    if not isinstance(grid, Mapping) or not grid:
        raise ModelError(f"grid must be a non-empty dict of parameter name -> list of values, got {grid!r}")
    types = {}
    for key, values in grid.items():
        if not isinstance(key, str) or not key.isidentifier():
            raise ModelError(f"grid: parameter name {key!r} must be an identifier")
        if key == "error":
            raise ModelError(f"grid: parameter name {key!r} is a result column")
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) == 0:
            raise ModelError(f"grid[{key!r}] must be a non-empty list of values, got {values!r}")
        for v in values:
            if not isinstance(v, (numbers.Real, str)) or (isinstance(v, float) and v != v):
                raise ModelError(f"grid[{key!r}]: value {v!r} must be a number, bool or string (not NaN)")
        if len(set(values)) != len(values):
            raise ModelError(f"grid[{key!r}] = {list(values)!r} repeats a value")
        if all(isinstance(v, bool) for v in values):
            types[key] = np.dtype(bool)
        elif all(isinstance(v, str) for v in values):
            types[key] = np.dtype(str)
        elif any(isinstance(v, (str, bool)) for v in values):
            raise ModelError(f"grid[{key!r}] = {list(values)!r} mixes numbers, bools and strings")
        elif all(isinstance(v, numbers.Integral) for v in values):
            types[key] = np.dtype(np.int64)
        else:
            types[key] = np.dtype(np.float64)
    return types


def _keys(columns: Mapping[str, Sequence], types: Mapping[str, np.dtype]) -> list[tuple]:
    """Case keys: parameter values as the column types hold them, comparable across runs."""
    cols = [np.asarray(columns[k]).astype(t).tolist() for k, t in types.items()]
    return list(zip(*cols))


def build_chunk(make_scenario: Callable, chunk: list[dict]) -> list:
    """`make_scenario(**case)` for each case; an `ht.ModelError` stands for a case that does not build."""
    built = []
    for case in chunk:
        try:
            built.append(make_scenario(**case))
        except ModelError as e:
            built.append(e)
    return built


def checked_metrics(built: list, metrics: Sequence[str] | None) -> Sequence[str] | None:
    """The metrics resolved against the first built case (`resolve_metrics`); unchanged when
    no case of `built` built."""
    first = next((b for b in built if not isinstance(b, ModelError)), None)
    if first is None:
        return metrics
    if not isinstance(first, Scenario):
        raise ModelError(f"make_scenario must return an ht.Scenario, got {first!r}")
    return resolve_metrics(metrics, first)


def _check_on_worker(make_scenario: Callable, chunk: list[dict], metrics):
    """`checked_metrics` of a chunk, built where the cases are built: on a Dask worker."""
    return checked_metrics(build_chunk(make_scenario, chunk), metrics)


def run_chunk(make_scenario: Callable, chunk: list[dict], metrics: Sequence[str] | None,
              threads: int | None, types: Mapping[str, np.dtype], built: list | None = None) -> pa.Table:
    """Build and run one chunk of cases (`built`: its scenarios, when already built); the
    table of its rows. This is what a Dask worker runs."""
    if built is None:
        built = build_chunk(make_scenario, chunk)
    # metrics are settled and checked against the first case before the sweep runs; a later
    # case whose model lacks one of their elements is a failed row, not the end of the sweep
    if metrics is None:
        metrics = checked_metrics(built, None) or []
    names = list(metrics)
    outcomes = _outcomes(built, names, threads)
    columns: dict[str, object] = {}
    for key, t in types.items():
        columns[key] = pa.array(np.asarray([c[key] for c in chunk]).astype(t))
    columns.update(_metric_columns(outcomes, names))
    for s in SOLVER_STATS:
        columns[f"stats.{s}"] = pa.array([np.nan if r is None or r["error"] is not None else float(r["stats"][s])
                                          for r in outcomes], pa.float64())
    columns["error"] = pa.array([_error(c, r) for c, r in zip(built, outcomes)], pa.string())
    return pa.table(columns)


def _metric_columns(outcomes: list, names: Sequence[str]) -> dict[str, pa.Array]:
    """The metric columns of a chunk, as `ht.metrics.flatten` names them, straight from the
    core's arrays: for each window "W.t0", "W.t1", "W.n", then "W.<signal>.<stat>" for each
    signal and each of `STATS`; the columns in the order the cases first name them, NaN where
    a case failed or lacks the window."""
    layouts: dict[tuple, list[str]] = {}           # window names -> the column names of a row
    rows = []
    for r in outcomes:
        if r is None or r["error"] is not None:
            rows.append(None)
            continue
        windows = tuple(str(w) for w in r["windows"])
        if windows not in layouts:
            layouts[windows] = [c for w in windows for c in
                                (f"{w}.t0", f"{w}.t1", f"{w}.n", *(f"{w}.{s}.{st}" for s in names for st in STATS))]
        k = len(windows)
        row = np.empty((k, 3 + 5 * len(names)))
        row[:, 0], row[:, 1], row[:, 2] = r["t0"], r["t1"], r["count"]
        row[:, 3:] = np.reshape(r["summary"], (k, -1))
        rows.append((windows, row.ravel()))
    order = list(dict.fromkeys(c for cols in layouts.values() for c in cols))
    index = {c: i for i, c in enumerate(order)}
    positions = {windows: [index[c] for c in cols] for windows, cols in layouts.items()}
    table = np.full((len(order), len(rows)), np.nan)
    for i, entry in enumerate(rows):
        if entry is not None:
            table[positions[entry[0]], i] = entry[1]
    # one array for the chunk, each column a slice of it
    flat = pa.array(table.ravel())
    return {c: flat.slice(i * len(rows), len(rows)) for i, c in enumerate(order)}


class SweepResult:
    """The table of a sweep: a numpy structured array, one row per case in grid order."""

    def __init__(self, table: np.ndarray, parameters: Sequence[str], ran: int):
        self.table = table
        self.parameters = tuple(parameters)
        #: how many cases this call ran (the others were read back from `out`)
        self.ran = ran

    def __len__(self) -> int:
        return len(self.table)

    def __getitem__(self, column: str) -> np.ndarray:
        return self.table[column]

    @property
    def columns(self) -> tuple[str, ...]:
        return self.table.dtype.names

    @property
    def failed(self) -> np.ndarray:
        """Mask of the cases that failed (their `error` says why)."""
        return self.table["error"] != ""

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame({c: self.table[c] for c in self.columns})

    def __repr__(self) -> str:
        return (f"<ht.SweepResult {len(self)} cases over {list(self.parameters)}, "
                f"{int(self.failed.sum())} failed, {len(self.columns)} columns>")


def _structured(table: pa.Table, types: Mapping[str, np.dtype]) -> np.ndarray:
    stats = [f"stats.{s}" for s in SOLVER_STATS]
    metric = [c for c in table.column_names if c not in types and c not in stats and c != "error"]
    order = [*types, *metric, *stats, "error"]
    arrays = []
    for c in order:
        col = table.column(c)
        if c == "error" or types.get(c) == np.dtype(str):
            arrays.append(np.asarray([x or "" for x in col.to_pylist()], dtype=str))
        elif c in types:
            arrays.append(col.to_numpy().astype(types[c]))
        else:
            arrays.append(col.to_numpy(zero_copy_only=False).astype(np.float64))
    dtype = [(c, a.dtype) for c, a in zip(order, arrays)]
    out = np.empty(len(table), dtype=dtype)
    for c, a in zip(order, arrays):
        out[c] = a
    return out


class _Store:
    """A Parquet directory of part files, one per finished chunk. A part is written to a
    hidden temporary file in the directory and renamed into place (os.replace), so a part
    file is either whole or absent, whenever the sweep stops; readers of the directory
    (pyarrow, pandas) skip hidden files."""

    def __init__(self, path, types: Mapping[str, np.dtype]):
        self.path = pathlib.Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise ModelError(f"out = {str(path)!r} exists and is not a directory of parts")
        self.path.mkdir(parents=True, exist_ok=True)
        self.types = types

    def read(self) -> list[pa.Table]:
        tables = []
        for part in sorted(self.path.glob("part-*.parquet")):
            t = pq.read_table(part)
            for k, dtype in self.types.items():
                if k not in t.column_names or t.schema.field(k).type != pa.from_numpy_dtype(dtype):
                    raise ModelError(f"out = {str(self.path)!r} holds a sweep over other parameters: {part.name} "
                                     f"has no {pa.from_numpy_dtype(dtype)} column {k!r}")
            tables.append(t)
        return tables

    def write(self, table: pa.Table):
        keys = repr(_keys({k: table.column(k).to_pylist() for k in self.types}, self.types))
        name = f"part-{hashlib.sha1(keys.encode()).hexdigest()[:16]}.parquet"
        tmp = self.path / f".{name}.{os.getpid()}.{uuid.uuid4().hex}.tmp"
        pq.write_table(table, tmp)
        # on disk before it gets its name, and the name on disk after: a crash of the machine,
        # not only of the process, then leaves a whole part or none
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, self.path / name)
        directory = os.open(self.path, os.O_RDONLY)
        try:
            os.fsync(directory)
        finally:
            os.close(directory)


def sweep(make_scenario: Callable, grid: Mapping[str, Sequence], metrics: Sequence[str] | None = None,
          backend: str = "threads", threads: int | None = None, chunk_size: int = 32, client=None,
          out=None, progress: bool = True) -> SweepResult:
    """Run `make_scenario(**case)` for every case of `grid` (see `cases` for the order).

    metrics: signal names "<node>.speed", "<node>.accel", "<damper>.angle", "<damper>.torque",
    summarized in every window of each case's scenario; by default every node's speed and
    acceleration and every damper's angle and torque of the model of the first case that
    builds, against which given names are checked before any case runs.
    backend "threads": chunks run one after another here, the cases of a chunk in parallel on
    `threads` core workers (all cores when None). backend "dask": chunks are submitted to the
    dask.distributed `client` (a LocalCluster with one single-threaded worker process per core
    when None); each task receives `make_scenario` (pickled: a module-level function or a
    picklable callable), its cases' parameters and the metric names, runs the chunk in the core
    with `threads` workers (1 when None), and returns the chunk's table. A case whose
    make_scenario raises `ht.ModelError`, or that fails in the core, is a row with its error.
    out: a directory; each finished chunk is written to it as a Parquet part file at once, and a
    sweep rerun with the same `out` runs only the cases not found there.
    """
    types = _grid_types(grid)
    if backend not in ("threads", "dask"):
        raise ModelError(f"backend = {backend!r} must be 'threads' or 'dask'")
    _check.count("chunk_size", chunk_size, minimum=1)
    if metrics is not None:
        _signals(metrics)
    todo = cases(grid)
    keys = _keys({k: [c[k] for c in todo] for k in types}, types)
    store = None if out is None else _Store(out, types)
    tables = [] if store is None else store.read()
    done = {k for t in tables for k in _keys({c: t.column(c).to_pylist() for c in types}, types)}
    todo = [c for c, k in zip(todo, keys) if k not in done]
    chunks = [todo[i:i + chunk_size] for i in range(0, len(todo), chunk_size)]

    def finished(table: pa.Table):
        if store is not None:
            store.write(table)
        tables.append(table)
        bar.update(table.num_rows)

    with tqdm(total=len(todo), unit="case", desc="sweep", disable=not progress) as bar:
        if backend == "threads":
            # the first chunk is built before any case runs, and its first scenario that
            # builds settles and checks the metrics
            built = build_chunk(make_scenario, chunks[0]) if chunks else None
            metrics = checked_metrics(built or [], metrics)
            for i, chunk in enumerate(chunks):
                finished(run_chunk(make_scenario, chunk, metrics, threads, types, built if i == 0 else None))
        elif chunks:
            _run_dask(client, make_scenario, chunks, metrics, 1 if threads is None else threads, types, finished)
    table = pa.concat_tables(tables, promote_options="default") if tables else None
    rows = {} if table is None else {k: i for i, k in enumerate(
        _keys({c: table.column(c).to_pylist() for c in types}, types))}
    order = [rows[k] for k in keys]
    if order != list(range(len(order))):
        table = table.take(order)
    return SweepResult(_structured(table, types), list(types), ran=len(todo))


#: why a LocalCluster cannot start from a script without a main guard
MAIN_GUARD = ("the Dask backend starts its worker processes by running the calling script again "
              "(multiprocessing's spawn), so a script that calls ht.sweep(..., backend=\"dask\") without "
              "a client must call it under `if __name__ == \"__main__\":` (docs/scaling.md)")


def _local_cluster():
    """A LocalCluster of one single-threaded worker process per core, or an error that says
    what the main guard is when the script lacks one."""
    import multiprocessing

    from distributed import LocalCluster

    if getattr(multiprocessing.current_process(), "_inheriting", False):
        # this is a worker process re-running the script's top level: stop it here
        raise RuntimeError(MAIN_GUARD)
    try:
        return LocalCluster(n_workers=os.cpu_count() or 1, threads_per_worker=1, processes=True,
                            dashboard_address=None)
    except Exception as e:
        if getattr(sys.modules.get("__main__"), "__file__", None) is None:
            raise
        raise RuntimeError(f"the Dask LocalCluster did not start ({e}); {MAIN_GUARD}") from None


def _run_dask(client, make_scenario, chunks, metrics, threads, types, finished):
    from distributed import Client, as_completed

    own = client is None
    if own:
        cluster = _local_cluster()
        client = Client(cluster)
    try:
        # checked on a worker before any case runs: make_scenario is for the workers to call
        metrics = client.submit(_check_on_worker, make_scenario, chunks[0], metrics, pure=False).result()
        futures = [client.submit(run_chunk, make_scenario, chunk, metrics, threads, types, pure=False)
                   for chunk in chunks]
        for future in as_completed(futures):
            finished(future.result())
    finally:
        if own:
            client.close()
            cluster.close()


@dataclass(frozen=True)
class GridScenario:
    """A picklable make_scenario: a scenario kind with a damper preset, each keyword argument
    going to the damper preset or to the scenario function, whichever takes it."""

    kind: str
    damper: str = "conventional"
    fixed: tuple = ()

    def __post_init__(self):
        if self.kind not in scenarios.KINDS:
            raise ModelError(f"scenario = {self.kind!r} must be one of {sorted(scenarios.KINDS)}")
        if self.damper not in dampers.PRESETS:
            raise ModelError(f"damper = {self.damper!r} must be one of {sorted(dampers.PRESETS)}")

    def split(self, keys) -> None:
        """Check that every key goes to exactly one of the damper preset and the scenario."""
        for key in keys:
            self._target(key)

    def _target(self, key: str) -> str:
        in_damper = key in _parameters(dampers.PRESETS[self.damper])
        in_scenario = key in _parameters(scenarios.KINDS[self.kind]) and key != "damper"
        if in_damper == in_scenario:
            raise ModelError(f"unknown key {key!r}: not a parameter of dampers.{self.damper} nor of scenarios.{self.kind}"
                             if not in_damper else f"key {key!r} is a parameter of both dampers.{self.damper} "
                             f"and scenarios.{self.kind}")
        return "damper" if in_damper else "scenario"

    def __call__(self, **case):
        args = {**dict(self.fixed), **case}
        damper_args = {k: v for k, v in args.items() if self._target(k) == "damper"}
        scenario_args = {k: v for k, v in args.items() if self._target(k) == "scenario"}
        return scenarios.KINDS[self.kind](dampers.PRESETS[self.damper](**damper_args), **scenario_args)


@functools.lru_cache(maxsize=None)
def _parameters(function: Callable) -> frozenset[str]:
    """The names of a function's parameters, read once per function (`GridScenario` asks at
    every case)."""
    return frozenset(inspect.signature(function).parameters)


_GRID_KEYS = {"scenario", "damper", "fixed", "grid", "metrics", "chunk_size"}


def run_grid_file(path, out=None, backend: str = "threads", threads: int | None = None,
                  progress: bool = True) -> SweepResult:
    """Run the sweep a TOML file describes (examples/sweeps/hysteresis.toml):

    scenario = "engine_start" | "combined_drive"; damper = "conventional" | "variable" (the
    preset, default conventional); [fixed]: keyword arguments of the preset or the scenario
    kept fixed; [grid]: name = [values] swept; metrics = [signal names] and chunk_size
    optional. Unknown keys are refused, naming the key.
    """
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except OSError as e:
        raise ModelError(f"grid file {str(path)!r}: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise ModelError(f"grid file {str(path)!r}: {e}") from None
    for key in doc:
        if key not in _GRID_KEYS:
            raise ModelError(f"grid file {str(path)!r}: unknown key {key!r} (known: {sorted(_GRID_KEYS)})")
    for key in ("scenario", "grid"):
        if key not in doc:
            raise ModelError(f"grid file {str(path)!r}: missing key {key!r}")
    fixed = doc.get("fixed", {})
    if not isinstance(fixed, dict) or not isinstance(doc["grid"], dict):
        raise ModelError(f"grid file {str(path)!r}: 'fixed' and 'grid' must be tables")
    both = sorted(set(fixed) & set(doc["grid"]))
    if both:
        raise ModelError(f"grid file {str(path)!r}: keys {both} are both fixed and swept")
    make = GridScenario(doc["scenario"], doc.get("damper", "conventional"), tuple(sorted(fixed.items())))
    try:
        make.split([*fixed, *doc["grid"]])
    except ModelError as e:
        raise ModelError(f"grid file {str(path)!r}: {e}") from None
    return sweep(make, doc["grid"], metrics=doc.get("metrics"), backend=backend, threads=threads,
                 chunk_size=doc.get("chunk_size", 32), out=out, progress=progress)


class _CallableModule(types.ModuleType):
    """`hevtorsion.sweep` is this module, and calling it calls `sweep`: `import
    hevtorsion.sweep` gives the module while `ht.sweep(make_scenario, grid)` runs a sweep."""

    def __call__(self, *args, **kwargs) -> SweepResult:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
