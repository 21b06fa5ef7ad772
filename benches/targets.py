"""The speed targets of docs/performance.md, measured side by side in one run:

- the engine start (`ht.scenarios.engine_start`, conventional damper, four-stroke engine) per
  simulated second: with its full 10 kHz trajectory (`Scenario.run()`, every output group but
  the energy ledger), with the ledger too (`outputs=ht.OUTPUTS`), with the node speeds only (`Scenario.run(outputs=("speed",))`), and metrics only, as one case of `ht.sweep` on one
  thread and as a tenth of a one-thread sweep of 10 cases of hysteresis 6.5 … 7.5 N m (what a
  case costs inside a sweep, the sweep's own setup shared);
- the Python call overhead of `simulate` (one inertia, and the damper case of
  work_precision.py; t_end = 1 ms: call minus core time);
- a sweep of both conditions (engine start and combined drive, hysteresis varied) of --cases
  cases each on two threads, extrapolated linearly to 10 000 cases (the cases share nothing,
  so the time per case does not depend on their number), with the peak resident memory of
  this process (flat in the number of cases: each case adds one table row).

It first prints the CVODE target (hevtorsion at least 2× faster at equal accuracy, errors
1e-4 … 1e-8, both cases) from the run that `python benches/work_precision.py --write` saved in
benches/work_precision.json, with the engine start's time per simulated second in that run.

    python benches/targets.py [--cases 500] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time
from pathlib import Path

import numpy as np

import hevtorsion as ht
from hevtorsion import dampers, scenarios
from hevtorsion.sweep import GridScenario
from timing import median_time, overhead
from work_precision import model as damper_case


WORK_PRECISION = Path(__file__).resolve().parent / "work_precision.json"


def cvode_target() -> None:
    """The equal-accuracy ratios of the saved work-precision run, per case and hevtorsion method."""
    if not WORK_PRECISION.exists():
        print(f"{WORK_PRECISION.name} missing: run python benches/work_precision.py --write")
        return
    saved = json.loads(WORK_PRECISION.read_text())
    for case, res in saved.items():
        for mine in dict.fromkeys(a for a, _, _, _ in res["ratios"]):
            for peer in dict.fromkeys(b for a, b, _, _ in res["ratios"] if b.startswith("CVODE")):
                got = {tg: v for a, b, tg, v in res["ratios"] if a == mine and b == peer}
                cells = ", ".join(f"{tg:.0e}: " + ("—" if v is None else f"{v:.2f}×") for tg, v in got.items())
                known = [v for v in got.values() if v is not None]
                verdict = "met" if known and len(known) == len(got) and min(known) >= 2.0 else "not met"
                print(f"{case}: {peer} / {mine} at equal error {cells} (target ≥ 2×: {verdict})")
        if case == "engine_start":
            t_end = 2.5
            for tool, rtol, wall, err, _ in res["rows"]:
                if tool.startswith("hevtorsion") and rtol == 1e-6:
                    what = "the node speeds only" if tool.endswith("(speeds)") else "the full trajectory"
                    print(f"engine start in that run, {tool} at rtol 1e-6 (error {err:.1e}): "
                          f"{wall / t_end * 1e3:.1f} ms per simulated second, 10 kHz output of {what}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    cvode_target()
    print(f"load average {os.getloadavg()[0]:.2f} at the start")
    start = scenarios.engine_start(dampers.conventional(hysteresis=7.0))
    start.run()
    traj = median_time(start.run, args.repeats)[0]
    every = median_time(lambda: start.run(outputs=ht.OUTPUTS), args.repeats)[0]
    speeds = median_time(lambda: start.run(outputs=("speed",)), args.repeats)[0]
    make = GridScenario("engine_start", "conventional")
    one = median_time(lambda: ht.sweep(make, {"hysteresis": [7.0]}, threads=1, progress=False), args.repeats)[0]
    near = {"hysteresis": [float(h) for h in np.linspace(6.5, 7.5, 10)]}   # a grid's values are distinct
    ten = median_time(lambda: ht.sweep(make, near, threads=1, progress=False), args.repeats)[0] / 10
    per_second = lambda wall: f"{wall / start.t_end * 1e3:.1f} ms"  # noqa: E731
    print(f"engine start ({start.t_end:g} s), per simulated second (median of {args.repeats}): "
          f"{per_second(traj)} with the full 10 kHz trajectory, {per_second(every)} with the energy ledger too, "
          f"{per_second(speeds)} with the speeds only, "
          f"{per_second(one)} metrics only (one case of a sweep), {per_second(ten)} metrics only "
          f"(a tenth of a one-thread sweep of 10 cases)")
    for case, model in (("one inertia", None), ("the damper case", damper_case())):
        call, core = overhead(model=model)
        print(f"Python overhead of simulate, {case}: call {call * 1e6:.1f} µs, core {core * 1e6:.1f} µs, "
              f"overhead {(call - core) * 1e6:.1f} µs")
    grid = {"hysteresis": [float(h) for h in np.linspace(1.0, 13.0, args.cases)]}
    t0 = time.perf_counter()
    for kind in ("engine_start", "combined_drive"):
        r = ht.sweep(GridScenario(kind, "conventional"), grid, threads=2, chunk_size=64, progress=False)
        assert not r.failed.any()
    wall = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"sweep of both conditions, {args.cases} cases, 2 threads: {wall:.1f} s; 10 000 cases: "
          f"{wall * 10000 / args.cases / 60:.1f} min (linear); peak resident memory {rss:.0f} MB; "
          f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
