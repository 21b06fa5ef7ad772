"""Work-precision of the integration methods side by side in one run, on the two-inertia
friction-damper case of benches/work_precision.py and on the engine start (2.5 s, conventional
damper, H = 7 N m, benches/fixtures/engine_start_2p5s.json): for each method and rtol 1e-3 …
1e-8 the error, the steps, rejected steps, right-hand sides, Jacobians and factorizations, the
wall time of the Python call with its 10 kHz trajectory (median of --repeats) and, where
valgrind is installed, the instructions of one solve of the core (callgrind through
benches/profile_damper.rs, which the load of a shared machine does not move).

The error is the largest difference of the engine and carrier speeds on the output grid,
relative to the largest speed, against esdirk32 at rtol 1e-11 (damper case) or 1e-10 (engine
start); the other methods' distance to that reference at the same rtol is printed with it. At
equal accuracy each method's log(cost) is interpolated linearly in log(error) between its
measured points and divided by esdirk32's (ratios below 1: cheaper than esdirk32).

    python benches/method_choice.py [--repeats 3] [--methods esdirk32,esdirk43,rodas5p] [--no-instructions]
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

import numpy as np

import work_precision as wp
from hevtorsion import dampers, scenarios
from timing import at_error, callgrind, error, median_time, profile_binary

ROOT = Path(__file__).resolve().parent.parent
RTOLS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
TARGETS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
NODES = ("engine", "carrier")


def damper_case():
    m = wp.model()

    def run(rtol, method):
        r = m.simulate(t_end=wp.T_END, sample_rate=(wp.N_OUT - 1) / wp.T_END, rtol=rtol, atol=1e-3 * rtol, method=method)
        return np.column_stack([r.speed(n) for n in NODES]), r.stats
    return run, 1e-11, lambda rtol, method: [repr(rtol), method]


def engine_start():
    sc = scenarios.engine_start(damper=dampers.conventional(hysteresis=7.0), t_end=2.5)

    def run(rtol, method):
        r = sc.model.simulate(t_end=sc.t_end, sample_rate=sc.sample_rate, rtol=rtol, atol=sc.atol * rtol / sc.rtol,
                              initial=sc.initial, method=method)
        return np.column_stack([r.speed(n) for n in NODES]), r.stats
    return run, 1e-10, lambda rtol, method: ["engine_start", method, repr(rtol)]


CASES = {"damper case": damper_case, "engine start": engine_start}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--methods", default="esdirk32,esdirk43,rodas5p")
    ap.add_argument("--no-instructions", action="store_true")
    args = ap.parse_args()
    methods = args.methods.split(",")
    binary = None if args.no_instructions or shutil.which("valgrind") is None else profile_binary()
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    for name, make in CASES.items():
        run, ref_rtol, profile_args = make()
        ref, _ = run(ref_rtol, "esdirk32")
        gaps = ", ".join(f"{m} {error(run(ref_rtol, m)[0], ref):.1e}" for m in methods if m != "esdirk32")
        print(f"\n{name}: reference esdirk32 at rtol {ref_rtol:g}; the others at that rtol differ from it by: {gaps}")
        print("| method | rtol | error | steps | rejected | events | RHS | Jacobians | LUs | wall | instructions |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        wall_pts = {m: [] for m in methods}
        ins_pts = {m: [] for m in methods}
        for method in methods:
            for rtol in RTOLS:
                run(rtol, method)  # warm
                wall, (speeds, st) = median_time(lambda: run(rtol, method), args.repeats)
                err = error(speeds, ref)
                ins = callgrind([str(binary), *profile_args(rtol, method)]) if binary else None
                wall_pts[method].append((err, wall))
                if ins:
                    ins_pts[method].append((err, ins))
                print(f"| {method} | {rtol:.0e} | {err:.1e} | {st['steps']} | {st['rejected_steps']} | {st['events']} | "
                      f"{st['rhs_evaluations']} | {st['jacobian_evaluations']} | {st['factorizations']} | {wall * 1e3:.1f} ms | "
                      + (f"{ins / 1e6:.0f} M |" if ins else "– |"), flush=True)
        print(f"\n{name} at equal accuracy, cost / esdirk32's cost (instructions; wall time in brackets):")
        print("| error | " + " | ".join(methods[1:]) + " |")
        print("|---|" + "---|" * (len(methods) - 1))
        for target in TARGETS:
            cells = []
            for m in methods[1:]:
                w, w0 = at_error(wall_pts[m], target), at_error(wall_pts[methods[0]], target)
                i, i0 = at_error(ins_pts[m], target), at_error(ins_pts[methods[0]], target)
                ins_txt = f"{i / i0:.2f}" if i and i0 else "–"
                cells.append(ins_txt + (f" ({w / w0:.2f})" if w and w0 else " (–)"))
            print(f"| {target:.0e} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
