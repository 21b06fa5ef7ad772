"""Measuring shared by the comparison scripts: medians of repeated runs, the relative speed
error against a reference, the cost at a given error interpolated between measured points, the
Python overhead of one `simulate` call, and instruction counts under callgrind."""

from __future__ import annotations

import math
import re
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

import hevtorsion as ht


def median_time(fn, repeats):
    """Median wall time of `repeats` calls of `fn`, and the last call's result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def error(speeds, ref):
    """Largest speed difference over the grid and all nodes, relative to the largest speed."""
    return float(np.max(np.abs(speeds - ref)) / np.max(np.abs(ref)))


def overhead(repeats=2000, model=None):
    """Python overhead of `simulate` on a short run (t_end = 1 ms) of `model` (default one
    inertia under a constant torque): call time minus the core's own wall time."""
    m = model
    if m is None:
        m = ht.Model().inertia("a", 1.0)
        m.torque("a", ht.Constant(1.0))
    for _ in range(100):
        m.simulate(t_end=1e-3)
    calls, cores = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = m.simulate(t_end=1e-3)
        calls.append(time.perf_counter() - t0)
        cores.append(r.stats["wall_time"])
    return statistics.median(calls), statistics.median(cores)


def at_error(points, target):
    """Cost at `target` error from (error, cost) points: log(cost) linear in log(error) between
    the points sorted by error; None outside the measured range."""
    pts = sorted((e, c) for e, c in points if e > 0)
    le = [math.log(e) for e, _ in pts]
    if not pts or not le[0] <= math.log(target) <= le[-1]:
        return None
    return math.exp(float(np.interp(math.log(target), le, [math.log(c) for _, c in pts])))


def callgrind(cmd) -> int:
    """Instructions executed by `cmd` under valgrind's callgrind (repeatable on a shared machine)."""
    err = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", *cmd],
                         check=True, capture_output=True, text=True).stderr
    return int(re.search(r"refs:\s+([\d,]+)", err).group(1).replace(",", ""))


def profile_binary() -> Path:
    """benches/profile_damper.rs built, its executable (one run of the core per call)."""
    root = Path(__file__).resolve().parent.parent
    subprocess.run(["cargo", "bench", "--bench", "profile_damper", "--no-run"], cwd=root, check=True, capture_output=True)
    deps = root / "target" / "release" / "deps"
    return max((p for p in deps.glob("profile_damper-*") if p.suffix != ".d"), key=lambda p: p.stat().st_mtime)
