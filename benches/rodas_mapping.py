"""Can rodas5p, asked for a tighter tolerance than the user's, be at least as accurate as esdirk32
at every user rtol, and cheaper? The measurement behind the choice of the default method.

The mapping tried is a constant factor, rtol_int = rtol/κ and atol_int = atol/κ (the ratio
atol/rtol kept, as RADAU5 keeps it when it maps its tolerances). Why a constant and not another
power of rtol: with local extrapolation both pairs choose h so that the estimate, the difference
to the embedded solution of order q̂ = p − 1, equals the tolerance, C·h^p = tol; the solution
kept has a local error ∝ h^(p+1) = tol^((p+1)/p), and over the tol^(−1/p) steps of a fixed span
the global error is ∝ tol for both p = 3 (esdirk32) and p = 5 (rodas5p). The two errors then
differ by a factor that does not depend on rtol, and so does the mapping (RADAU5's
0.1·rtol^(2/3) answers a different estimate, of order 3 for a fifth-order method). κ from 10 to
100 in quarter decades: the ratio of the two methods' errors at equal rtol on the work-precision
cases (5–35×, docs/numerics.md) lies in that range.

Six cases, each error the largest speed difference over the 10 kHz grid and every node,
relative to the largest speed, against CVODE on the core's equations at rtol 1e-12 (the
reference of benches/work_precision.py; atol/rtol as the case scales it):

- the two-inertia damper case and the engine start of benches/work_precision.py (its functions);
- two independent checks: the combined drive (benches/fixtures/combined_drive_2s.json) and
  the seven-inertia chain of `hevtorsion::test_models::chain7` (the same model built here in
  Python, 1 s, 10 kHz, atol = 1e-3·rtol), written to a temporary fixture for CVODE;
- the engine start with the order-harmonic engine of benches/compare_peers.py in place of the
  four-stroke one (atol = 1e-2·rtol): the same driveline with an engine torque smooth in crank
  angle, and the combined drive with the four-stroke engine unfired (its load 0: the cylinder
  pressure at the exhaust opening equals the exhaust pressure, so the torque's slope does not
  jump there); both tell whether rodas5p's outliers are the four-stroke cycle's.

Then the instructions of one solve (callgrind through benches/profile_damper.rs, speeds
recorded) at equal user rtol on the damper case and the engine start, rtol 1e-3 … 1e-8, each
method's cost at equal error interpolated from the same points, and at the default rtol 1e-6
the engine start with its full trajectory (instructions and the Python call's wall median).
A finer scan of κ from 40 to 90 shows how the verdict moves between neighbouring κ.

    python benches/rodas_mapping.py [--no-instructions]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import hevtorsion as ht
import compare_peers
import work_precision as wp
from hevtorsion import _core, _spec
from timing import at_error, callgrind, error, median_time, profile_binary

RTOLS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
#: the instruction counts' range (the practical errors 1e-4 … 1e-8 and one decade looser)
COUNTED = RTOLS[:6]
#: quarter decades from 10 to 100: how the verdict moves with κ inside the range the ratio suggests
KAPPAS = [10.0 ** (1 + i / 4) for i in range(5)]
#: a finer look around the one κ of KAPPAS that passes: whether the verdict holds nearby
SCAN = [40.0, 45.0, 50.0, 10.0 ** 1.75, 63.0, 70.0, 80.0, 90.0]
COMBINED = wp.HERE / "fixtures" / "combined_drive_2s.json"
#: every table line printed, for --write
LINES: list[str] = []


def emit(text=""):
    print(text)
    LINES.extend(text.split("\n"))


def chain7() -> ht.Model:
    """`hevtorsion::test_models::chain7`: the damper case's head, five shafts and a road load."""
    names = ["engine", "carrier", "ring", "gear", "diff", "wheel", "body"]
    m = ht.Model()
    for n, j in zip(names, [wp.JE, wp.JC, 0.04, 0.05, 0.15, 2.8, 40.0]):
        m.inertia(n, j)
    # the second coast window ends at 10 rad instead of ∞ (JSON has no infinity; the stop at
    # 0.38 rad keeps the wind-up below 0.5 rad)
    spring = ht.Spring(drive_rates=(170.0, 800.0, 5e4), drive_angles=(0.12, 0.38),
                       coast_rates=(170.0, 800.0, 5e4), coast_angles=(0.12, 0.38))
    m.damper("engine", "carrier", ht.Damper(spring=spring, hysteresis=(
        ht.FrictionElement(3.2),
        ht.FrictionElement(5.8, drive_windows=(), coast_windows=((0.0, 0.05), (0.2, 10.0))))), name="damper")
    m.torque("engine", ht.Harmonic(mean=20.0, amplitudes=[120.0, 40.0], omegas=[2 * wp.W, 4 * wp.W], phases=[0.0, 0.3]))
    for i, k in enumerate([2e4, 3e4, 2.5e4, 1.5e4, 8e3]):
        m.shaft(names[i + 1], names[i + 2], stiffness=k, damping=2.0, name=f"shaft{i + 1}")
    m.shaft("body", "ground", stiffness=0.0, damping=5.0, name="road")
    return m


def fixture_case(path):
    fx = json.loads(path.read_text())
    options = dict(fx["options"])
    options["initial"] = {n: tuple(s) for n, s in options["initial"].items()}
    return fx["spec"], options


def run_spec(case, rtol, method, ratio):
    spec, options = case
    r = _core.simulate(spec, {**options, "rtol": rtol, "atol": ratio * rtol, "method": method, "outputs": ["speed"]})
    return r["speed"], r["stats"]


def reference(core_exe, case, atol_per_rtol):
    """CVODE on the core's equations at rtol 1e-12 (the work-precision reference), and its own
    error: its distance to the same solver at rtol 1e-13."""
    _, ref, _ = wp.run_core_peer(core_exe, case, 1e-12, atol_per_rtol * 1e-12, 1)
    _, tighter, _ = wp.run_core_peer(core_exe, case, 1e-13, atol_per_rtol * 1e-13, 1)
    return ref, error(ref, tighter)


def cases(core_exe, tmp):
    """name -> (run(rtol, method) -> (speeds, stats), reference speeds, the reference's own error)."""
    m = wp.model()
    eng = wp.engine_start()
    cd = fixture_case(COMBINED)
    path = tmp / "chain7.json"
    # the peers read a fixture file; its python_run part is only checked by the scenarios bench
    path.write_text(json.dumps({"spec": chain7().spec(), "options": _spec.options(1.0, sample_rate=1e4),
                                "python_run": {"stats": {"steps": 0, "rejected_steps": 0, "events": 0}, "final": {}}}))
    ch = fixture_case(path)
    # the engine start with the order-harmonic engine, whose torque is smooth in crank angle
    hm, initial, t_end, rtol, atol = compare_peers.case_start()
    hpath = tmp / "harmonic_start.json"
    hpath.write_text(json.dumps({"spec": hm.spec(), "options": _spec.options(t_end, sample_rate=1e4, rtol=rtol, atol=atol,
                                                                              initial=initial),
                                 "python_run": {"stats": {"steps": 0, "rejected_steps": 0, "events": 0}, "final": {}}}))
    hs = fixture_case(hpath)
    # the combined drive with the engine unfired (load 0): no pressure drop at the exhaust openings
    unfired = json.loads(COMBINED.read_text())
    next(src for src in unfired["spec"]["sources"] if src["kind"] == "engine")["load"] = 0.0
    upath = tmp / "combined_unfired.json"
    upath.write_text(json.dumps(unfired))
    us = fixture_case(upath)
    return {"damper": (lambda rtol, meth: wp.run_hevtorsion(m, rtol, meth), *reference(core_exe, "damper", 1e-3)),
            "engine start": (lambda rtol, meth: wp.run_hevtorsion_engine(eng, rtol, meth),
                             *reference(core_exe, str(wp.FIXTURE), 1e-2)),
            "combined drive": (lambda rtol, meth: run_spec(cd, rtol, meth, 1e-2), *reference(core_exe, str(COMBINED), 1e-2)),
            "chain7": (lambda rtol, meth: run_spec(ch, rtol, meth, 1e-3), *reference(core_exe, str(path), 1e-3)),
            "engine start, harmonic engine": (lambda rtol, meth: run_spec(hs, rtol, meth, 1e-2),
                                              *reference(core_exe, str(hpath), 1e-2)),
            "combined drive, engine unfired": (lambda rtol, meth: run_spec(us, rtol, meth, 1e-2),
                                               *reference(core_exe, str(upath), 1e-2))}


def accuracy(name, run, ref, ref_error):
    """Errors of esdirk32 at rtol and of rodas5p at rtol/κ; prints the table, returns the rows
    (rtol, esdirk32 error, steps, [(rodas5p error, steps) per κ])."""
    rows = []
    for rtol in RTOLS:
        sp, st = run(rtol, "esdirk32")
        e32 = error(sp, ref)
        mapped = []
        for kappa in KAPPAS:
            sp, st_r = run(rtol / kappa, "rodas5p")
            mapped.append((error(sp, ref), st_r["steps"]))
        rows.append((rtol, e32, st["steps"], mapped))
    emit(f"\n**{name}**: error at user rtol (esdirk32 at rtol; rodas5p at rtol/κ), steps in brackets; "
          f"✗ where rodas5p's error is above esdirk32's, with the factor (the reference's own error: {ref_error:.1e})")
    emit("\n| rtol | esdirk32 | " + " | ".join(f"rodas5p κ = {k:.3g}" for k in KAPPAS) + " |")
    emit("|---" * (2 + len(KAPPAS)) + "|")
    for rtol, e32, n32, mapped in rows:
        cells = [f"{e:.2e} ({n})" + ("" if e <= e32 else f" ✗ {e / e32:.2f}×") for e, n in mapped]
        emit(f"| {rtol:.0e} | {e32:.2e} ({n32}) | " + " | ".join(cells) + " |")
    return rows


def scan(all_cases, rows):
    """For each κ of SCAN, every (case, rtol) where rodas5p at rtol/κ is less accurate than esdirk32."""
    emit("\nWhere rodas5p at rtol/κ is less accurate than esdirk32 at rtol, κ near 56 (every case, "
         "rtol 1e-3 … 1e-10; the factor over esdirk32's error):\n\n| κ | less accurate at |\n|---|---|")
    for kappa in SCAN:
        worse = []
        for name, (run, ref, _) in all_cases.items():
            for rtol, e32, _, _ in rows[name]:
                e = error(run(rtol / kappa, "rodas5p")[0], ref)
                if e > e32:
                    worse.append(f"{name} {rtol:.0e} ({e / e32:.2f}×)")
        emit(f"| {kappa:.3g} | " + (", ".join(worse) or "nowhere") + " |")


def instructions(binary, rows_by_case):
    """Instructions of one solve (speeds recorded) at equal user rtol, and at equal error."""
    for case, rows in rows_by_case.items():
        def cmd(method, rtol):
            return ([str(binary), repr(rtol), method, "speeds"] if case == "damper"
                    else [str(binary), "engine_start_speeds", method, repr(rtol)])
        jobs = [("esdirk32", None, r) for r in COUNTED] + [("rodas5p", k, r) for k in KAPPAS for r in COUNTED]
        with ThreadPoolExecutor(2) as pool:
            got = list(pool.map(lambda j: callgrind(cmd(j[0], j[2] if j[1] is None else j[2] / j[1])), jobs))
        count = {(m, k, r): n for (m, k, r), n in zip(jobs, got)}
        err = {r: (e32, [e for e, _ in mapped]) for r, e32, _, mapped in rows}
        emit(f"\n**{case}**, instructions of one solve at user rtol (speeds recorded), and rodas5p's over esdirk32's:")
        emit("\n| rtol | esdirk32 | " + " | ".join(f"rodas5p κ = {k:.3g}" for k in KAPPAS) + " |")
        emit("|---" * (2 + len(KAPPAS)) + "|")
        for r in COUNTED:
            base = count[("esdirk32", None, r)]
            cells = [f"{count[('rodas5p', k, r)] / 1e6:.1f} M ({count[('rodas5p', k, r)] / base:.2f})" for k in KAPPAS]
            emit(f"| {r:.0e} | {base / 1e6:.1f} M | " + " | ".join(cells) + " |")
        c32 = [(err[r][0], count[("esdirk32", None, r)]) for r in COUNTED]
        # every κ's points lie on the one rodas5p curve: interpolate through all of them
        cr = [(err[r][1][i], count[("rodas5p", k, r)]) for i, k in enumerate(KAPPAS) for r in COUNTED]
        emit(f"\n**{case}**, instructions at equal error:\n\n| error | esdirk32 | rodas5p | rodas5p / esdirk32 |\n|---|---|---|---|")
        for target in wp.TARGETS:
            a, b = at_error(c32, target), at_error(cr, target)
            emit(f"| {target:.0e} | " + ("—" if a is None else f"{a / 1e6:.1f} M") + " | "
                  + ("—" if b is None else f"{b / 1e6:.1f} M") + " | "
                  + ("—" if a is None or b is None else f"{b / a:.2f}") + " |")


def default_rtol_full(binary):
    """The engine start at rtol 1e-6 with its whole trajectory: esdirk32 against rodas5p mapped."""
    eng = wp.engine_start()
    emit("\n**engine start, rtol 1e-6, full trajectory** (instructions: profile_damper engine_start; "
          "wall: the Python call, median of 7)\n\n| method | tolerance given | instructions | wall |\n|---|---|---|---|")
    for method, rtol in [("esdirk32", 1e-6)] + [("rodas5p", 1e-6 / k) for k in KAPPAS]:
        ins = callgrind([str(binary), "engine_start", method, repr(rtol)]) if binary else None
        wp.run_hevtorsion_engine(eng, rtol, method, None)
        wall, _ = median_time(lambda: wp.run_hevtorsion_engine(eng, rtol, method, None), 7)
        emit(f"| {method} | {rtol:.3g} | " + ("–" if ins is None else f"{ins / 1e6:.1f} M") + f" | {wall * 1e3:.1f} ms |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-instructions", action="store_true")
    ap.add_argument("--write", action="store_true", help="write the tables into docs/numerics.md")
    args = ap.parse_args(argv)
    wp.sundials()
    core_exe = wp.build_peer("cvode")
    binary = None if args.no_instructions or shutil.which("valgrind") is None else profile_binary()
    with tempfile.TemporaryDirectory() as tmp:
        all_cases = cases(core_exe, Path(tmp))
    rows = {name: accuracy(name, *case) for name, case in all_cases.items()}
    scan(all_cases, rows)
    if binary:
        instructions(binary, {"damper": rows["damper"], "engine start": rows["engine start"]})
    default_rtol_full(binary)
    if args.write:
        path = wp.DOCS / "numerics.md"
        block = ("<!-- rodas_mapping:begin -->\nCommand: `python benches/rodas_mapping.py --write`.\n"
                 + "\n".join(LINES) + "\n<!-- rodas_mapping:end -->")
        path.write_text(re.sub(r"<!-- rodas_mapping:begin -->.*<!-- rodas_mapping:end -->", lambda _: block,
                               path.read_text(), flags=re.S))
    return 0


if __name__ == "__main__":
    sys.exit(main())
