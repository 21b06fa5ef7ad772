"""Work-precision of hevtorsion against SUNDIALS CVODE, diffsol and scipy's Radau, BDF and LSODA
on two cases: the two-inertia friction-damper case and the E-CVT engine start.

The damper case (benches/models `two_inertias`, the case of benches/simulate.rs): engine
0.25 kg m², carrier 0.06 kg m², a three-stage damper (170, 800, 5·10⁴ N m/rad, stage ends at 0.12
and 0.38 rad each side) with H = 3.2 N m everywhere and H = 5.8 N m more on the coast side in
|θ| < 0.05 and |θ| > 0.2 rad, a 0.2 N m s/rad viscous load on the carrier, and the engine torque
20 + 120 sin(2ωt) + 40 sin(4ωt + 0.3) N m at ω = 1000 r/min; exact stick-slip; 1 s; both speeds
on a 10 kHz grid; atol = 1e-3·rtol. Peers: CVODE written by hand in C for this one model
(benches/peers/damper_cvode.c), CVODE and diffsol's BDF on the core's own equations
(benches/peers/cvode, benches/peers/diffsol), scipy with a hand-written right-hand side,
Jacobian and events per mode.

The engine start (benches/fixtures/engine_start_2p5s.json, the E-CVT start exported from the
Python presets: four-stroke engine with its governor, two speed-controlled motors, limiter
plate, road load): 2.5 s, every node's speed on a 10 kHz grid; atol = 1e-2·rtol (the scenario's
ratio). Peers: CVODE and diffsol on the core's equations, and scipy driven by the same
compiled equations through `_core.Problem` (the core's rhs, analytic Jacobian and event
functions, terminal events and a restart after the core's mode change at each).

hevtorsion runs once per method of METHODS (the `method=` option of simulate), recording the node
speeds only (`outputs=("speed",)`), the output every peer writes: rows "hevtorsion <method>
(speeds)". One more row set, "hevtorsion esdirk32 (full trajectory)", is the default call that
records every group but the energy ledger (angles, accelerations, damper, friction and element
torques), what a user who reads the whole result pays. Every tool runs
at rtol 1e-3 … 1e-10 (CVODE and diffsol also at 1e-11, to reach an error of 1e-8). The error of
a run is the largest speed difference over the grid and the nodes against a reference (CVODE on
the core's equations at rtol 1e-12), relative to the largest speed. Times are medians of
repeated complete solves in this one run (CVODE and diffsol: timed inside the program, from the
compiled model to the last sample; hevtorsion: the Python call, its recorded columns
included; scipy: the Python call). Ratios at equal accuracy interpolate each tool's log(time) linearly in log(error)
between its measured points (sorted by error), and are given only inside a tool's measured range.

    python benches/work_precision.py            # prints the tables
    python benches/work_precision.py --write    # and writes tables, figures and
                                                # benches/work_precision.json (read by targets.py)

benches/instruction_ratios.py counts the instructions of the same solves (callgrind), which the
load on a shared machine does not move.

The peers are compiled here against the system's libsundials (installed with apt-get when its
headers are missing).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import hevtorsion as ht
from hevtorsion import _core
from timing import at_error, error, median_time

HERE = Path(__file__).resolve().parent
DOCS = HERE.parent / "docs"
RTOLS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
#: CVODE and diffsol only: their errors at rtol 1e-10 are still above 1e-8, the tightest compared
CVODE_EXTRA = [1e-11]
TARGETS = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
#: hevtorsion's methods compared (the `method=` option of simulate)
METHODS = ["esdirk32", "esdirk43", "rodas5p"]
#: what hevtorsion's rows record: the node speeds, the output the peers write
SPEEDS = ("speed",)
#: the row set of the default call, every output group recorded
FULL = f"hevtorsion {METHODS[0]} (full trajectory)"


def speeds_label(method):
    return f"hevtorsion {method} (speeds)"


T_END, N_OUT = 1.0, 10001
GRID = np.linspace(0.0, T_END, N_OUT)
FIXTURE = HERE / "fixtures" / "engine_start_2p5s.json"
#: a scipy method's tighter tolerances are skipped once one of its solves takes longer [s]
SCIPY_BUDGET = 60.0

# ---------------------------------------------------------------- the case in hevtorsion

JE, JC, B_LOAD = 0.25, 0.06, 0.2
W = 1000.0 * math.pi / 30.0


def model() -> ht.Model:
    spring = ht.Spring(drive_rates=(170.0, 800.0, 5e4), drive_angles=(0.12, 0.38),
                       coast_rates=(170.0, 800.0, 5e4), coast_angles=(0.12, 0.38))
    damper = ht.Damper(spring=spring, hysteresis=(
        ht.FrictionElement(3.2),
        ht.FrictionElement(5.8, drive_windows=(), coast_windows=((0.0, 0.05), (0.2, math.inf)))))
    m = ht.Model().inertia("engine", JE).inertia("carrier", JC)
    m.damper("engine", "carrier", damper, name="damper")
    m.shaft("carrier", "ground", stiffness=0.0, damping=B_LOAD, name="load")
    m.torque("engine", ht.Harmonic(mean=20.0, amplitudes=[120.0, 40.0], omegas=[2 * W, 4 * W], phases=[0.0, 0.3]))
    return m


def run_hevtorsion(m, rtol, method, outputs=SPEEDS):
    """The damper case's speeds and counts; outputs=None records the default groups (all but the ledger)."""
    r = m.simulate(t_end=T_END, sample_rate=(N_OUT - 1) / T_END, rtol=rtol, atol=1e-3 * rtol, method=method,
                   outputs=outputs)
    return np.column_stack([r.speed("engine"), r.speed("carrier")]), core_counts(r.stats)


def core_counts(s):
    """The core's run statistics under the names the scipy runs count."""
    return {"steps": s["steps"], "events": s["events"], "rhs": s["rhs_evaluations"],
            "jacobians": s["jacobian_evaluations"], "factorizations": s["factorizations"]}


def scipy_segment(fun, jac, span, y, events, method, rtol, atol, st, grid, out, project):
    """One solve_ivp run from span[0] to its first terminal event or span[1]: its counts are
    added to `st` and the grid points it covers written to `out`, `project` mapping the dense
    states to the outputs."""
    sol = solve_ivp(fun, span, y, method=method, rtol=rtol, atol=atol, jac=jac, events=events, dense_output=True)
    if sol.status < 0:
        raise RuntimeError(f"{method} failed at t = {span[0]}: {sol.message}")
    st["steps"] += len(sol.t) - 1; st["rhs"] += int(sol.nfev); st["jacobians"] += int(sol.njev); st["factorizations"] += int(sol.nlu)
    k = (grid >= span[0]) & (grid <= sol.t[-1])
    if k.any():
        out[k] = project(sol.sol(grid[k]))
    return sol


# ---------------------------------------------------------------- the case in scipy, by hand

EDGES = (-0.2, -0.05, 0.0)   # friction window edges of the wind-up [rad]


def engine_torque(t):
    return 20.0 + 120.0 * math.sin(2.0 * W * t) + 40.0 * math.sin(4.0 * W * t + 0.3)


def spring(th):
    """Torque and rate of the symmetric three-stage spring."""
    a = abs(th)
    if a <= 0.12:
        tq, k = 170.0 * a, 170.0
    elif a <= 0.38:
        tq, k = 20.4 + 800.0 * (a - 0.12), 800.0
    else:
        tq, k = 228.4 + 5e4 * (a - 0.38), 5e4
    return (tq if th >= 0 else -tq), k


def capacity(region):
    return 1.6 + (2.9 if region in (0, 2) else 0.0)


def stuck_tau(t, y):
    a = (engine_torque(t) - B_LOAD * y[3]) / (JE + JC)
    return JC * a + B_LOAD * y[3] - spring(y[0] - y[1])[0]


def rhs_for(slip, region):
    """Right-hand side and Jacobian of one mode, scalar arithmetic (for four states faster than
    array operations; the Jacobian is analytic, so scipy never needs a vectorised call)."""
    if slip:
        c = slip * capacity(region)

        def rhs(t, y):
            td = spring(y[0] - y[1])[0] + c
            return np.array([y[2], y[3], (engine_torque(t) - td) / JE, (td - B_LOAD * y[3]) / JC])

        def jac(t, y):
            k = spring(y[0] - y[1])[1]
            return np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                             [-k / JE, k / JE, 0.0, 0.0], [k / JC, -k / JC, 0.0, -B_LOAD / JC]])
    else:
        jj = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                       [0.0, 0.0, 0.0, -B_LOAD / (JE + JC)], [0.0, 0.0, 0.0, -B_LOAD / (JE + JC)]])

        def rhs(t, y):
            a = (engine_torque(t) - B_LOAD * y[3]) / (JE + JC)
            return np.array([y[2], y[3], a, a])

        def jac(t, y):
            return jj
    return rhs, jac


def events_for(slip, region):
    """Terminal event functions, each ≥ 0 while the mode holds, with what each one means."""
    out = []
    if slip:
        out.append((lambda t, y: slip * (y[2] - y[3]), "stick"))
        if region > 0:
            out.append((lambda t, y, e=EDGES[region - 1]: y[0] - y[1] - e, "down"))
        if region < len(EDGES):
            out.append((lambda t, y, e=EDGES[region]: e - (y[0] - y[1]), "up"))
    else:
        c = capacity(region)
        out.append((lambda t, y: c - stuck_tau(t, y), "forward"))
        out.append((lambda t, y: c + stuck_tau(t, y), "backward"))
    for fn, _ in out:
        fn.terminal, fn.direction = True, -1
    return [fn for fn, _ in out], [what for _, what in out]


def resolve(t, y, region):
    """Stick when the holding torque is within capacity (speeds projected momentum-conserving
    onto the common speed), else slide in the direction of that torque."""
    w = (JE * y[2] + JC * y[3]) / (JE + JC)
    trial = np.array([y[0], y[1], w, w])
    tau = stuck_tau(t, trial)
    if abs(tau) <= capacity(region):
        return trial, 0
    return y, 1 if tau > 0 else -1


def run_scipy(method, rtol):
    y, region = np.zeros(4), len(EDGES)
    y, slip = resolve(0.0, y, region)
    t, out, st = 0.0, np.empty((N_OUT, 2)), {"steps": 0, "events": 0, "rhs": 0, "jacobians": 0, "factorizations": 0}
    while t < T_END:
        rhs, jac = rhs_for(slip, region)
        funcs, what = events_for(slip, region)
        sol = scipy_segment(rhs, jac, (t, T_END), y, funcs, method, rtol, 1e-3 * rtol, st, GRID, out,
                            lambda states: states[2:4].T)
        t, y = sol.t[-1], sol.y[:, -1].copy()
        if sol.status == 1:
            st["events"] += 1
            kind = what[next(i for i, te in enumerate(sol.t_events) if len(te))]
            if kind == "stick":
                y, slip = resolve(t, y, region)
            elif kind in ("forward", "backward"):
                slip = 1 if kind == "forward" else -1
            else:
                region += 1 if kind == "up" else -1
    return out, st


# ---------------------------------------------------------------- the engine start, from its fixture

def engine_start():
    """The fixture's spec and options as the core reads them (initial: node -> (angle, speed),
    in the file's order)."""
    fx = json.loads(FIXTURE.read_text())
    options = dict(fx["options"])
    options["initial"] = {n: tuple(state) for n, state in options["initial"].items()}
    return fx["spec"], options


def engine_grid(options):
    return np.arange(round(options["t_end"] * options["sample_rate"]) + 1) / options["sample_rate"]


def run_hevtorsion_engine(case, rtol, method, outputs=SPEEDS):
    """The engine start's speeds and counts; outputs=None records the default groups (all but the ledger)."""
    spec, options = case
    options = {**options, "rtol": rtol, "atol": 1e-2 * rtol, "method": method}
    if outputs is not None:
        options["outputs"] = list(outputs)
    r = _core.simulate(spec, options)
    return r["speed"], core_counts(r["stats"])


def run_scipy_engine(case, method, rtol):
    """scipy on the core's compiled equations: rhs and analytic Jacobian of the current mode,
    one terminal event per watch of the mode, the core's mode change and a restart at each,
    a restart at every source breakpoint (the right-hand side evaluated on its left)."""
    spec, options = case
    grid = engine_grid(options)
    t_end = options["t_end"]
    p = _core.Problem(spec, options)
    # node speeds are linear in the state: one (nodes × dim) map for the dense output
    eye = np.eye(len(p.y0))
    speeds_of = np.column_stack([p.node_speeds(e) for e in eye])
    stops = sorted({b for b in p.breakpoints if 0.0 < b < t_end} | {t_end})
    t, y = 0.0, p.y0
    out = np.empty((len(grid), len(p.node_names)))
    st = {"steps": 0, "events": 0, "rhs": 0, "jacobians": 0, "factorizations": 0}
    while t < t_end:
        stop = next(b for b in stops if b > t)
        left = np.nextafter(stop, -np.inf) if stop < t_end else np.inf

        def fun(tt, yy):
            return p.rhs(min(tt, left), yy)

        def jac(tt, yy):
            return p.jacobian(min(tt, left), yy)

        def watch(i):
            fn = lambda tt, yy: p.watch_values(tt, yy)[i]
            fn.terminal, fn.direction = True, -1
            return fn

        sol = scipy_segment(fun, jac, (t, stop), y, [watch(i) for i in range(p.n_watches)] or None, method, rtol,
                            1e-2 * rtol, st, grid, out, lambda states: (speeds_of @ states).T)
        t, y = sol.t[-1], sol.y[:, -1].copy()
        if sol.status == 1:
            st["events"] += 1
            y = p.apply_event(next(i for i, te in enumerate(sol.t_events) if len(te)), t, y)
    return out, st


# ---------------------------------------------------------------- the CVODE peers

def sundials():
    if not Path("/usr/include/cvode/cvode.h").exists():
        subprocess.run(["apt-get", "update"], check=True, stdout=subprocess.DEVNULL)
        subprocess.run(["apt-get", "install", "-y", "libsundials-dev"], check=True, stdout=subprocess.DEVNULL)


def build_cvode_c() -> Path:
    exe = Path(tempfile.gettempdir()) / "hevtorsion_damper_cvode"
    cc = shutil.which("cc") or "gcc"
    subprocess.run([cc, "-O3", "-march=native", "-o", str(exe), str(HERE / "peers" / "damper_cvode.c"),
                    "-lsundials_cvode", "-lsundials_nvecserial", "-lsundials_sunlinsoldense",
                    "-lsundials_sunmatrixdense", "-lm"], check=True)
    return exe


def build_peer(name) -> Path:
    """benches/peers/<name>: a Rust program on the core's equations, its own crate (cvode links
    libsundials, diffsol depends on the diffsol crate; the main crate needs neither)."""
    crate = HERE / "peers" / name
    subprocess.run(["cargo", "build", "--release", "--quiet", "--manifest-path", str(crate / "Cargo.toml")], check=True)
    return crate / "target" / "release" / f"hevtorsion-{name}"


def run_cvode_c(exe, rtol, repeats):
    with tempfile.NamedTemporaryFile(suffix=".bin") as f:
        line = subprocess.run([str(exe), repr(rtol), repr(1e-3 * rtol), str(repeats), f.name],
                              check=True, capture_output=True, text=True).stdout
        out = np.fromfile(f.name, dtype=np.float64).reshape(N_OUT, 2)
    st = json.loads(line)
    return st.pop("wall"), out, st


def run_core_peer(exe, case, rtol, atol, repeats):
    with tempfile.NamedTemporaryFile(suffix=".bin") as f:
        line = subprocess.run([str(exe), case, repr(rtol), repr(atol), str(repeats), f.name],
                              check=True, capture_output=True, text=True).stdout
        st = json.loads(line)
        out = np.fromfile(f.name, dtype=np.float64).reshape(-1, len(st.pop("nodes")))
    return st.pop("wall"), out, st


# ---------------------------------------------------------------- instruction counts

# ---------------------------------------------------------------- measuring

CVODE_CORE = "CVODE (core's equations)"
DIFFSOL = "diffsol BDF (core's equations)"


def scipy_rows(label, run, methods, rtols, ref, scipy_repeats):
    """scipy rows; a method's tighter tolerances are skipped once a solve exceeds SCIPY_BUDGET."""
    rows, skipped = [], []
    for meth in methods:
        for rtol in rtols:
            first, (speeds, st) = median_time(lambda: run(meth, rtol), 1)
            wall = first if first > 2.0 else median_time(lambda: run(meth, rtol), scipy_repeats)[0]
            rows.append((f"{label} {meth}", rtol, wall, error(speeds, ref), st))
            print(f"  {label} {meth} {rtol:.0e}: {wall * 1e3:.1f} ms {rows[-1][3]:.1e}", flush=True)
            if first > SCIPY_BUDGET:
                skipped += [(f"{label} {meth}", r) for r in rtols if r < rtol]
                break
    return rows, skipped


def hevtorsion_rows(run, ref, repeats):
    """The core's rows (tool, rtol, wall, error, stats): every method at every tolerance
    recording speeds only, and the default method recording everything, each run once to warm
    up, then its median wall time; `run(rtol, method, outputs)` gives (speeds, stats)."""
    rows = []
    variants = [(speeds_label(method), method, SPEEDS) for method in METHODS] + [(FULL, METHODS[0], None)]
    for rtol in RTOLS:
        for label, method, outputs in variants:
            run(rtol, method, outputs)  # warm
            wall, (speeds, st) = median_time(lambda: run(rtol, method, outputs), repeats)
            rows.append((label, rtol, wall, error(speeds, ref), st))
    return rows


def peer_rows(label, exe, case, atol_per_rtol, ref, repeats):
    """A compiled peer's rows on `case` at every tolerance, atol = atol_per_rtol · rtol."""
    rows = []
    for rtol in RTOLS + CVODE_EXTRA:
        wall, speeds, st = run_core_peer(exe, case, rtol, atol_per_rtol * rtol, repeats)
        rows.append((label, rtol, wall, error(speeds, ref), st))
    return rows


def measure_damper(repeats, scipy_repeats, methods, c_exe, core_exe, diffsol_exe):
    _, ref, ref_st = run_core_peer(core_exe, "damper", 1e-12, 1e-15, 1)
    _, ref_c, _ = run_cvode_c(c_exe, 1e-12, 1)
    m = model()
    tight = error(run_hevtorsion(m, 1e-11, METHODS[0])[0], ref)
    rows = hevtorsion_rows(lambda rtol, method, outputs: run_hevtorsion(m, rtol, method, outputs), ref, repeats)
    for rtol in RTOLS + CVODE_EXTRA:
        wall, speeds, st = run_cvode_c(c_exe, rtol, repeats)
        rows.append(("CVODE (C)", rtol, wall, error(speeds, ref), st))
    rows += peer_rows(CVODE_CORE, core_exe, "damper", 1e-3, ref, repeats)
    rows += peer_rows(DIFFSOL, diffsol_exe, "damper", 1e-3, ref, repeats)
    print(" ".join(f"{r[0]} {r[1]:.0e}: {r[2] * 1e3:.2f} ms {r[3]:.1e};" for r in rows), flush=True)
    srows, skipped = scipy_rows("scipy", lambda meth, rtol: run_scipy(meth, rtol), methods, RTOLS, ref, scipy_repeats)
    return {"rows": rows + srows, "skipped": skipped, "reference": (
        f"Reference: {CVODE_CORE} at rtol 1e-12, atol 1e-15 ({ref_st['steps']} steps, {ref_st['events']} events); "
        f"the C program at rtol 1e-12 differs from it by {error(ref_c, ref):.1e}, hevtorsion at rtol 1e-11 by {tight:.1e}.")}


def measure_engine(repeats, scipy_repeats, methods, core_exe, diffsol_exe):
    case = engine_start()
    path = str(FIXTURE)
    _, ref, ref_st = run_core_peer(core_exe, path, 1e-12, 1e-14, 1)
    tight = error(run_hevtorsion_engine(case, 1e-10, METHODS[-1])[0], ref)
    rows = hevtorsion_rows(lambda rtol, method, outputs: run_hevtorsion_engine(case, rtol, method, outputs), ref, repeats)
    rows += peer_rows(CVODE_CORE, core_exe, path, 1e-2, ref, repeats)
    rows += peer_rows(DIFFSOL, diffsol_exe, path, 1e-2, ref, repeats)
    print(" ".join(f"{r[0]} {r[1]:.0e}: {r[2] * 1e3:.2f} ms {r[3]:.1e};" for r in rows), flush=True)
    srows, skipped = scipy_rows("scipy (core's equations)", lambda meth, rtol: run_scipy_engine(case, meth, rtol),
                                methods, RTOLS, ref, scipy_repeats)
    return {"rows": rows + srows, "skipped": skipped, "reference": (
        f"Reference: {CVODE_CORE} at rtol 1e-12, atol 1e-14 ({ref_st['steps']} steps, {ref_st['events']} events); "
        f"hevtorsion {METHODS[-1]} at rtol 1e-10 differs from it by {tight:.1e}.")}


def ratios(res):
    """{(hevtorsion variant, compiled peer, target error): peer time / hevtorsion time}."""
    curves = {}
    for tool, _, wall, err, _ in res["rows"]:
        curves.setdefault(tool, []).append((err, wall))
    out = {}
    for mine in (t for t in curves if t.startswith("hevtorsion")):
        for peer in (t for t in curves if t.startswith(("CVODE", "diffsol"))):
            for target in TARGETS:
                a, b = at_error(curves[mine], target), at_error(curves[peer], target)
                out[(mine, peer, target)] = None if a is None or b is None else b / a
    return out


def report(res, repeats, scipy_repeats) -> str:
    rows, tools = res["rows"], list(dict.fromkeys(r[0] for r in res["rows"]))
    lines = [res["reference"] + f" Medians of {repeats} solves (scipy: {scipy_repeats}, or 1 where a solve "
             "takes over 2 s). \"(speeds)\": hevtorsion records the node speeds only, as every peer writes them; "
             "\"(full trajectory)\": the default call, every output group but the energy ledger recorded.", "",
             "| tool | rtol | wall time | max speed error | steps | events | RHS evals | Jacobians | factorizations |",
             "|---|---|---|---|---|---|---|---|---|"]
    for tool in tools:
        for t, rtol, wall, err, st in rows:
            if t == tool:
                lines.append(f"| {tool} | {rtol:.0e} | {wall * 1e3:.2f} ms | {err:.1e} | {st['steps']} | {st['events']} | "
                             f"{st['rhs']} | {st['jacobians']} | {st['factorizations']} |")
    if res["skipped"]:
        lines += ["", "Not run (a looser tolerance of the same method already took over "
                  f"{SCIPY_BUDGET:.0f} s): " + ", ".join(f"{t} at {r:.0e}" for t, r in res["skipped"]) + "."]
    curves = {tool: [(r[3], r[2]) for r in rows if r[0] == tool] for tool in tools}
    lines += ["", "Time at equal accuracy (each tool's curve interpolated at that error):", "",
              "| error | " + " | ".join(tools) + " |", "|---|" + "---|" * len(tools)]
    for target in TARGETS:
        cells = [at_error(curves[tool], target) for tool in tools]
        lines.append(f"| {target:.0e} | " + " | ".join("—" if w is None else f"{w * 1e3:.2f} ms" for w in cells) + " |")
    rat = ratios(res)
    pairs = list(dict.fromkeys((a, b) for a, b, _ in rat))
    lines += ["", "The compiled peers' time over hevtorsion's at equal accuracy (above 1: hevtorsion faster; the target against CVODE is 2):", "",
              "| error | " + " | ".join(f"{b} / {a}" for a, b in pairs) + " |", "|---|" + "---|" * len(pairs)]
    for target in TARGETS:
        lines.append(f"| {target:.0e} | " + " | ".join(
            "—" if rat[(a, b, target)] is None else f"{rat[(a, b, target)]:.2f}×" for a, b in pairs) + " |")
    return "\n".join(lines)


def figure(res, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.8, 4.6))
    for tool in dict.fromkeys(r[0] for r in res["rows"]):
        pts = [(r[3], r[2]) for r in res["rows"] if r[0] == tool]
        style = "^:" if tool == FULL else "o-" if tool.startswith(("hevtorsion", "CVODE", "diffsol")) else "s--"
        ax.loglog([e for e, _ in pts], [w * 1e3 for _, w in pts], style, label=tool, markersize=4)
    ax.set_xlabel("max speed error (relative to the largest speed)")
    ax.set_ylabel("wall time [ms], median")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.invert_xaxis()
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


CASES = {"damper": ("two-inertia friction damper, 1 s, 10 kHz output", "work_precision_damper.png"),
         "engine_start": ("E-CVT engine start, 2.5 s, 10 kHz output", "work_precision_engine_start.png")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write tables and figures into docs/")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--scipy-repeats", type=int, default=3)
    ap.add_argument("--methods", default="Radau,BDF,LSODA")
    ap.add_argument("--cases", default="damper,engine_start")
    args = ap.parse_args(argv)
    methods = [m for m in args.methods.split(",") if m]
    sundials()
    c_exe, core_exe, diffsol_exe = build_cvode_c(), build_peer("cvode"), build_peer("diffsol")
    results, texts = {}, {}
    for case in args.cases.split(","):
        print(f"{case}:", flush=True)
        if case == "damper":
            results[case] = measure_damper(args.repeats, args.scipy_repeats, methods, c_exe, core_exe, diffsol_exe)
        else:
            results[case] = measure_engine(args.repeats, args.scipy_repeats, methods, core_exe, diffsol_exe)
        texts[case] = report(results[case], args.repeats, args.scipy_repeats)
        print(texts[case], flush=True)
    if args.write:
        body = (DOCS / "performance.md").read_text()
        for case, text in texts.items():
            title, png = CASES[case]
            figure(results[case], DOCS / png, title)
            block = (f"<!-- work_precision_{case}:begin -->\nCommand: `python benches/work_precision.py --write`"
                     f" (load average {os.getloadavg()[0]:.1f} at the end of the run).\n\n"
                     f"![work-precision, {title}]({png})\n\n" + text + f"\n<!-- work_precision_{case}:end -->")
            body = re.sub(rf"<!-- work_precision_{case}:begin -->.*<!-- work_precision_{case}:end -->",
                          lambda _: block, body, flags=re.S)
        (DOCS / "performance.md").write_text(body)
        saved = {case: {"rows": [[t, r, w, e, st] for t, r, w, e, st in res["rows"]], "reference": res["reference"],
                        "ratios": [[a, b, tg, v] for (a, b, tg), v in ratios(res).items()]}
                 for case, res in results.items()}
        (HERE / "work_precision.json").write_text(json.dumps(saved, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
