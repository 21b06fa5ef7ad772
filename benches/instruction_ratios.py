"""Instructions at equal accuracy: hevtorsion against CVODE on both work-precision cases, counted
by callgrind, which the load of a shared machine does not move (wall times there scatter by
±30 % and more between runs).

Each tool's solve is counted once per rtol as one whole program: hevtorsion's core through
benches/profile_damper.rs (the node speeds recorded, as the peers write them; model compile
included), the hand-written C program (damper case), and CVODE on the core's equations
(benches/peers/cvode; fixture read and model compile included). The errors are those of
benches/work_precision.json, the same solves bit for bit; run `python benches/work_precision.py`
first. The ratios interpolate log(instructions) in log(error) as work_precision.py does for time.

    python benches/instruction_ratios.py [--write]
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

import work_precision as wp
from timing import at_error, callgrind, profile_binary

RTOLS = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
PEER_RTOLS = RTOLS + [1e-11]
C_PROGRAM = "CVODE (C)"


def commands(case, binary, c_exe, core_exe):
    """(tool, rtol, command) of every solve to count."""
    out = []
    for method in wp.METHODS:
        for rtol in RTOLS:
            args = [repr(rtol), method, "speeds"] if case == "damper" else ["engine_start_speeds", method, repr(rtol)]
            out.append((wp.speeds_label(method), rtol, [str(binary), *args]))
    atol = 1e-3 if case == "damper" else 1e-2
    peer_case = "damper" if case == "damper" else str(wp.FIXTURE)
    for rtol in PEER_RTOLS:
        if case == "damper":
            out.append((C_PROGRAM, rtol, [str(c_exe), repr(rtol), repr(1e-3 * rtol), "1", "{out}"]))
        out.append((wp.CVODE_CORE, rtol, [str(core_exe), peer_case, repr(rtol), repr(atol * rtol), "1", "{out}"]))
    return out


def count(cmd):
    with tempfile.NamedTemporaryFile(suffix=".bin") as f:
        return callgrind([f.name if c == "{out}" else c for c in cmd])


def table(case, counts, errors):
    mine = [t for t in dict.fromkeys(t for t, _ in counts) if t.startswith("hevtorsion")]
    peers = [t for t in dict.fromkeys(t for t, _ in counts) if not t.startswith("hevtorsion")]
    curve = {t: [(errors[(t, r)], n) for (tt, r), n in counts.items() if tt == t] for t in mine + peers}
    lines = [f"**{case}**: instructions at equal error (whole program, one solve), and the peers' count over hevtorsion's:", "",
             "| error | " + " | ".join(mine + peers) + " | " + " | ".join(f"{p} / {m.removeprefix('hevtorsion ')}" for m in mine for p in peers) + " |",
             "|---" * (1 + len(mine) + len(peers) + len(mine) * len(peers)) + "|"]
    for target in wp.TARGETS:
        at = {t: at_error(curve[t], target) for t in mine + peers}
        cells = ["—" if at[t] is None else f"{at[t] / 1e6:.1f} M" for t in mine + peers]
        ratios = ["—" if at[m] is None or at[p] is None else f"{at[p] / at[m]:.2f}×" for m in mine for p in peers]
        lines.append(f"| {target:.0e} | " + " | ".join(cells + ratios) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the tables into docs/performance.md")
    args = ap.parse_args(argv)
    saved = json.loads((wp.HERE / "work_precision.json").read_text())
    wp.sundials()
    binary, c_exe, core_exe = profile_binary(), wp.build_cvode_c(), wp.build_peer("cvode")
    texts = []
    for case in ("damper", "engine_start"):
        errors = {(t, r): e for t, r, _, e, _ in saved[case]["rows"]}
        todo = [(t, r, c) for t, r, c in commands(case, binary, c_exe, core_exe) if (t, r) in errors]
        with ThreadPoolExecutor(2) as pool:
            got = list(pool.map(lambda job: count(job[2]), todo))
        counts = {(t, r): n for (t, r, _), n in zip(todo, got)}
        for (t, r), n in counts.items():
            print(f"  {case} {t} {r:.0e}: {n / 1e6:.1f} M, error {errors[(t, r)]:.1e}", flush=True)
        texts.append(table(case, counts, errors))
        print(texts[-1], flush=True)
    if args.write:
        path = wp.DOCS / "performance.md"
        block = ("<!-- instruction_ratios:begin -->\nCommand: `python benches/instruction_ratios.py --write` "
                 "(after `python benches/work_precision.py --write`, whose errors it reads).\n\n"
                 + "\n\n".join(texts) + "\n<!-- instruction_ratios:end -->")
        body = re.sub(r"<!-- instruction_ratios:begin -->.*<!-- instruction_ratios:end -->", lambda _: block,
                      path.read_text(), flags=re.S)
        path.write_text(body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
