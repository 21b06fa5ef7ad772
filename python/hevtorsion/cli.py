"""The `hevtorsion` command: simulate a model or scenario file, the disc-spring calculator, the
virtual torsion bench of a damper file, a quick bench loop, and the paper's study that writes
a report.

A subcommand that fails on its input prints one line, "hevtorsion: ...", and exits with 2; a
sweep some of whose cases failed exits with 1 and says how many.
"""

from __future__ import annotations

import argparse
import csv
import math
import pathlib
import sys
import warnings

import numpy as np

from . import files
from .design.bench import torsion_test
from .driveline.damper import Damper
from .design.disc_spring import PRESSURE_MODELS, ClampDesign, DiscSpring, deflection_for_hysteresis, effective_radius
from .errors import ModelError, SolverError
from .results.result import OUTPUTS, Result

# --- simulate -----------------------------------------------------------------------------------


def _write_result(res: Result, out: pathlib.Path) -> list[pathlib.Path]:
    """result.csv and result.npz (every column of `Result.columns`) and events.csv."""
    columns = res.columns()
    with open(out / "result.csv", "w", newline="") as f:
        csv.writer(f).writerow(columns)
        np.savetxt(f, np.column_stack(list(columns.values())), delimiter=",", fmt="%.10g")
    np.savez_compressed(out / "result.npz", **columns)
    with open(out / "events.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "element", "before", "after"])
        w.writerows((repr(e.t), e.element, e.before, e.after) for e in res.events)
    return [out / "result.csv", out / "result.npz", out / "events.csv"]


def _simulate(args) -> int:
    case = files.load(args.file)
    if not isinstance(case, (files.ModelFile, files.ScenarioFile)):
        raise ModelError(f"{args.file} holds a {type(case).__name__}; simulate needs a [model] or "
                         "[scenario] file")
    if args.plot:
        _matplotlib()
    # every group unless the file names the ones to record (then the files hold those columns)
    res = case.run(outputs=None if "outputs" in case.simulate else OUTPUTS)
    out = pathlib.Path(args.out or f"hevtorsion-{pathlib.Path(args.file).stem}")
    out.mkdir(parents=True, exist_ok=True)
    written = _write_result(res, out)
    if args.plot:
        fig = res.plot()
        fig.savefig(out / "result.png", dpi=120)
        written.append(out / "result.png")
    s = res.stats
    ledger = (f"; largest energy residual {np.max(np.abs(res.energy.residual)):.3g} J"
              if "energy" in res.outputs else "")
    print(f"{args.file}: {len(res.t)} samples to t = {res.t[-1]:g} s, {s['steps']} steps, "
          f"{s['events']} events, {s['wall_time']:.3g} s wall{ledger}")
    print("wrote " + ", ".join(map(str, written)))
    return 0


def _matplotlib():
    """Headless matplotlib, or a clear error if it is not installed."""
    try:
        import matplotlib
    except ImportError:
        raise ModelError("--plot needs matplotlib: pip install 'hevtorsion[plot]'") from None
    matplotlib.use("Agg")


# --- discspring ---------------------------------------------------------------------------------

_MM = 1e-3
_GEOMETRY = ("De", "Di", "t", "h0")
_CLAMP = ("mu", "r_inner", "r_outer", "surfaces")


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _springs_from_flags(args) -> list[DiscSpring | ClampDesign]:
    missing = [_flag(g) for g in _GEOMETRY if getattr(args, g) is None]
    if missing:
        raise ModelError(f"discspring needs a FILE or {', '.join(missing)}")
    spring = DiscSpring(De=args.De * _MM, Di=args.Di * _MM, t=args.t * _MM, h0=args.h0 * _MM,
                        E=args.E * 1e9, nu=args.nu,
                        t_reduced=None if args.t_reduced is None else args.t_reduced * _MM)
    if args.deflection is None:
        return [spring]
    _need_clamp(args, "--deflection")
    return [ClampDesign(spring, args.deflection * _MM, args.mu, args.r_inner * _MM,
                        args.r_outer * _MM, args.surfaces, args.pressure)]


def _need_clamp(args, why: str) -> None:
    missing = [_flag(c) for c in _CLAMP if getattr(args, c) is None]
    if missing:
        raise ModelError(f"{why} needs the friction pack too: {', '.join(missing)}")


def _pack(item, args) -> dict:
    """The friction pack a target H is sought for: the file's, else the flags'."""
    if isinstance(item, ClampDesign):
        return dict(mu=item.mu, r_inner=item.r_inner, r_outer=item.r_outer, surfaces=item.surfaces,
                    pressure=item.pressure)
    _need_clamp(args, "--hysteresis")
    return dict(mu=args.mu, r_inner=args.r_inner * _MM, r_outer=args.r_outer * _MM,
                surfaces=args.surfaces, pressure=args.pressure)


def _spring_lines(spring: DiscSpring, deflections: list[float]) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        shape = spring.check()
    lines = [
        f"De = {spring.De / _MM:g} mm, Di = {spring.Di / _MM:g} mm, t = {spring.t / _MM:g} mm, "
        f"h0 = {spring.h0 / _MM:g} mm"
        + ("" if spring.t_reduced is None else f", t' = {spring.t_reduced / _MM:g} mm")
        + f", E = {spring.E / 1e9:g} GPa, nu = {spring.nu:g}",
        f"K1 = {spring.k1:.5f}, K2 = {spring.k2:.5f}, K3 = {spring.k3:.5f}, K4 = {spring.k4:.5f}",
        ("warning: " if caught else "") + shape,
        f"flat at s = {spring.s_flat / _MM:.4g} mm with F = {spring.force_flat:.5g} N; rising branch "
        f"to s = {spring.s_peak / _MM:.4g} mm, F = {float(spring.force(spring.s_peak)):.5g} N",
        f"{'s [mm]':>9} {'F [N]':>10} {'dF/ds [N/mm]':>13} {'σOM':>9} {'σI':>9} {'σII':>9} "
        f"{'σIII':>9} {'σIV':>9}  [MPa]",
    ]
    for s in deflections:
        st = spring.stresses(s)
        sigma = " ".join(f"{getattr(st, p) / 1e6 + 0.0:9.1f}" for p in ("om", "i", "ii", "iii", "iv"))
        lines.append(f"{s / _MM:9.4f} {float(spring.force(s)):10.4g} "
                     f"{float(spring.stiffness(s)) * _MM:13.5g} {sigma}")
    return lines


def _discspring(args) -> int:
    flags = [_flag(g) for g in _GEOMETRY if getattr(args, g) is not None]
    if args.file is not None and flags:
        raise ModelError(f"discspring takes a FILE or the geometry flags, not both ({', '.join(flags)})")
    if args.file is not None:
        loaded = files.load(args.file)
        items = list(loaded) if isinstance(loaded, tuple) else [loaded]
        if not all(isinstance(i, (DiscSpring, ClampDesign)) for i in items):
            raise ModelError(f"{args.file} holds a {type(loaded).__name__}; discspring needs a "
                             "[disc_spring] file")
    else:
        items = _springs_from_flags(args)
    total = 0.0
    for n, item in enumerate(items):
        spring = item.spring if isinstance(item, ClampDesign) else item
        at = [s * _MM for s in args.s] if args.s else list(np.linspace(0.0, spring.s_flat, 5))
        if isinstance(item, ClampDesign) and item.deflection not in at:
            at = sorted(at + [item.deflection])
        if len(items) > 1:
            print(f"disc spring {n + 1} of {len(items)}")
        print("\n".join(_spring_lines(spring, at)))
        if isinstance(item, ClampDesign):
            r = effective_radius(item.r_inner, item.r_outer, item.pressure)
            total += item.hysteresis
            print(f"clamp: installed at s = {item.deflection / _MM:.4g} mm, F = {item.clamp_force:.5g} N; "
                  f"mu = {item.mu:g}, R_eff = {r / _MM:.4g} mm ({item.pressure.replace('_', ' ')}), "
                  f"{item.surfaces} surfaces: H = {item.hysteresis:.4g} N m")
        if args.hysteresis is not None:
            s, f = deflection_for_hysteresis(spring, args.hysteresis, **_pack(item, args))
            print(f"H = {args.hysteresis:g} N m needs a clamp load of {f:.5g} N, at s = {s / _MM:.4g} mm")
    if sum(isinstance(i, ClampDesign) for i in items) > 1:
        print(f"all friction packs together: H = {total:.4g} N m")
    return 0


# --- torsion-test -------------------------------------------------------------------------------


def _reach(d: Damper, torque: float) -> tuple[float, float]:
    """Wind-up magnitudes [rad] at which the drive and the coast spring carry `torque` >= 0
    (inf where a side never does)."""
    return tuple(abs(d.wind_up_at(sign * torque)) for sign in (+1.0, -1.0))


def _sides(d: Damper):
    s = d.spring
    return (("drive", +1.0, s.drive_rates, s.drive_angles), ("coast", -1.0, s.coast_rates, s.coast_angles))


def _loop_amplitude(d: Damper) -> float:
    """Up to the stop (the last breakpoint), and where the spring and friction carry 95 % of
    the limiter's static capacity, so the loop is read before the limiter slips."""
    friction = 0.5 * sum(e.hysteresis for e in d.hysteresis)
    ends = []
    for _, _, _, angles in _sides(d):
        ends += angles[-1:]
    if d.limiter is not None:
        ends += _reach(d, max(0.95 * d.limiter.static - friction, 0.0))
    if not ends or not math.isfinite(min(ends)):
        raise ModelError("the damper has one spring stage and no limiter: give --amplitude")
    return min(ends)


def _stages(d: Damper, amplitude: float):
    """(side, lo, hi, file rate) of the part of each stage the loop sweeps, clear of the
    breakpoints and of the ends of the sweep (where free play and friction bend the middle line)."""
    widths = sum(e.hysteresis for e in d.hysteresis)
    for side, sign, rates, angles in _sides(d):
        edges = (0.0, *angles, math.inf)
        for k, lo, hi in zip(rates, edges[:-1], edges[1:]):
            hi = min(hi, amplitude - (widths / k if k > 0.0 else 0.0))
            margin = 0.1 * (hi - lo)  # keeps the fit off the corners of the stage
            if hi > lo and margin > 0.0:
                a, b = sorted((sign * (lo + margin), sign * (hi - margin)))
                yield side, a, b, k


def _torsion_test(args) -> int:
    d = files.load(args.file)
    if not isinstance(d, Damper):
        raise ModelError(f"{args.file} holds a {type(d).__name__}; torsion-test needs a [damper] file")
    amplitude = math.radians(args.amplitude) if args.amplitude is not None else _loop_amplitude(d)
    options = {} if args.cycles is None else {"cycles": args.cycles}
    bench = torsion_test(d, amplitude=amplitude, **options)
    cycles = bench.leg[-1] // 2        # legs: the start, the rise, then two a cycle
    print(f"{args.file}: turned ±{math.degrees(amplitude):.4g}°, {cycles} cycles on the "
          f"quasi-static bench, {len(bench.angle)} samples")
    stages = list(_stages(d, amplitude))
    at = [math.radians(a) for a in args.at] if args.at else [0.5 * (lo + hi) for _, lo, hi, _ in stages]
    tol = math.radians(args.tolerance)
    print(f"{'angle [deg]':>12} {'H [N m]':>9}" + (f"   (mean over ±{args.tolerance:g}°)" if tol else ""))
    for a in sorted(at):
        print(f"{math.degrees(a):12.3f} {bench.hysteresis_at(a, tol or None):9.4g}")
    print(f"{'stage':>6} {'from [deg]':>11} {'to [deg]':>9} {'measured [N m/deg]':>19} {'file [N m/deg]':>15}")
    for side, lo, hi, k in stages:
        print(f"{side:>6} {math.degrees(lo):11.3f} {math.degrees(hi):9.3f} "
              f"{math.radians(bench.stiffness(lo, hi)):19.4f} {math.radians(k):15.4f}")
    if d.limiter is not None:
        _limiter(d)
    return 0


def _limiter(d: Damper) -> None:
    """A second test, turned on to where the spring carries 5 % more than the limiter's
    static capacity on both sides, reads its breakaway torque (exactly the static one on the
    quasi-static bench) and the torque it slides at."""
    beyond = max(_reach(d, 1.05 * d.limiter.static))
    if not math.isfinite(beyond):
        print(f"limiter: the spring never carries {d.limiter.static:g} N m, so it cannot slip")
        return
    bench = torsion_test(d, amplitude=beyond, cycles=1)
    drive, coast = bench.limiter_breakaway()
    read = ", ".join(f"{name} {t:+.4g} N m" for name, t in (("drive", drive), ("coast", coast))
                     if t is not None)
    sliding = (np.diff(bench.wind_up) == 0.0) & (np.diff(bench.angle) != 0.0)
    slid = (f"; slid at {np.max(np.abs(bench.torque[1:][sliding])):.4g} N m" if sliding.any() else "")
    print(f"limiter, turned ±{math.degrees(beyond):.4g}°: broke away at {read or 'no torque (it held)'}"
          f"{slid} (file: static {d.limiter.static:g}, kinetic {d.limiter.kinetic:g} N m)")


# --- bench and study ----------------------------------------------------------------------------


def _bench(args) -> int:
    amplitude = math.radians(args.amplitude)
    at = math.radians(args.at)
    bench = torsion_test(Damper.linear(args.stiffness, args.hysteresis), amplitude=amplitude,
                         cycles=args.cycles)
    width = bench.hysteresis_at(at)
    print(f"loop width at {args.at:g} deg: {width:.6g} N m "
          f"(H = {args.hysteresis:g} N m, k = {args.stiffness:g} N m/rad, +-{args.amplitude:g} deg)")
    return 0


def _study(args) -> int:
    from .zhang2024.study_report import write_report

    report = write_report(pathlib.Path(args.out), progress=not args.quiet)
    print(f"wrote {report} (and report.html, figures, metrics.csv, metrics.json)")
    return 0


def _sweep(args) -> int:
    from .analysis.sweep import run_grid_file

    res = run_grid_file(args.file, out=args.out, backend=args.backend, threads=args.threads,
                        progress=not args.quiet)
    shown = [c for c in res.columns if c.endswith("carrier.accel.pp")]
    w = csv.writer(sys.stdout)
    w.writerow([*res.parameters, *shown, "error"])
    for i in range(len(res)):
        w.writerow([*(res[c][i] for c in res.parameters), *(f"{res[c][i]:.6g}" for c in shown), res["error"][i]])
    where = f"; all columns in {args.out}" if args.out else ""
    failed = int(res.failed.sum())
    print(f"{len(res)} cases, {res.ran} run now, {failed} failed{where}", file=sys.stderr)
    if failed:
        print(f"hevtorsion: {failed} of {len(res)} cases failed (their error column says why)", file=sys.stderr)
        return 1
    return 0


# --- the command --------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hevtorsion", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)

    s = sub.add_parser("simulate", help="run a [model] or [scenario] TOML file and write its result",
                       description="Run the model or scenario of FILE (docs/files.md) and write "
                       "DIR/result.csv and DIR/result.npz (every time history, SI units, named like "
                       "speed[engine]), DIR/events.csv and, with --plot, DIR/result.png.")
    s.add_argument("file", metavar="FILE.toml")
    s.add_argument("--out", metavar="DIR", help="output folder (default ./hevtorsion-<FILE stem>)")
    s.add_argument("--plot", action="store_true", help="also draw the time histories (needs matplotlib)")
    s.set_defaults(run=_simulate)

    d = sub.add_parser("discspring", help="Almen–László disc-spring calculator (EN 16984)",
                       description="K1…K4, force, stiffness and stresses of a disc spring, the "
                       "paper's h0/t check, and the hysteresis H its clamp load gives a friction "
                       "pack, from FILE ([disc_spring], docs/files.md) or from the flags. Lengths "
                       "in mm.")
    d.add_argument("file", metavar="FILE.toml", nargs="?")
    for g, what in (("De", "outer diameter"), ("Di", "inner diameter"), ("t", "thickness"),
                    ("h0", "free cone height l0 - t")):
        d.add_argument(_flag(g), dest=g, type=float, help=f"{what} [mm]")
    d.add_argument("--t-reduced", type=float, help="reduced thickness t' of a spring with contact flats [mm]")
    d.add_argument("--E", type=float, default=206.0, help="elastic modulus [GPa] (default 206)")
    d.add_argument("--nu", type=float, default=0.3, help="Poisson's ratio (default 0.3)")
    d.add_argument("--s", type=float, action="append", metavar="MM",
                   help="deflection to tabulate [mm], repeatable (default: 0 to flat in quarters)")
    d.add_argument("--deflection", type=float, help="installed deflection on the friction pack [mm]")
    d.add_argument("--mu", type=float, help="friction coefficient of the pack")
    d.add_argument("--r-inner", type=float, help="inner radius of the friction faces [mm]")
    d.add_argument("--r-outer", type=float, help="outer radius of the friction faces [mm]")
    d.add_argument("--surfaces", type=int, help="number of sliding faces")
    d.add_argument("--pressure", choices=PRESSURE_MODELS, default="uniform_wear",
                   help="pressure over the faces, which sets the effective radius (default uniform_wear)")
    d.add_argument("--hysteresis", type=float, metavar="H",
                   help="target H [N m]: print the clamp load and deflection that give it")
    d.set_defaults(run=_discspring)

    t = sub.add_parser("torsion-test", help="virtual torsion bench of a [damper] TOML file",
                       description="Turn the damper of FILE on the virtual bench (output held) and "
                       "read its loop width H at angles, the stiffness of each spring stage from the "
                       "middle of the loop, and, with a limiter, a second test's breakaway torque.")
    t.add_argument("file", metavar="FILE.toml")
    t.add_argument("--amplitude", type=float, metavar="DEG",
                   help="swept amplitude [deg] (default: to the stop, short of the limiter)")
    t.add_argument("--cycles", type=int, help="cycles (default that of ht.torsion_test)")
    t.add_argument("--at", type=float, action="append", metavar="DEG",
                   help="angle to read H at [deg], repeatable (default: the middle of each stage)")
    t.add_argument("--tolerance", type=float, default=0.0, metavar="DEG",
                   help="read H as the mean over angle ± tolerance [deg]")
    t.set_defaults(run=_torsion_test)

    b = sub.add_parser("bench", help="loop width of a linear damper on the virtual torsion bench")
    b.add_argument("--stiffness", type=float, required=True, help="spring rate [N m/rad]")
    b.add_argument("--hysteresis", type=float, required=True, help="hysteresis H [N m], full loop width")
    b.add_argument("--amplitude", type=float, required=True, help="swept amplitude [deg]")
    b.add_argument("--cycles", type=int, default=3)
    b.add_argument("--at", type=float, default=0.0, help="angle where the width is read [deg]")
    b.set_defaults(run=_bench)

    sw = sub.add_parser("sweep", help="a grid of scenario runs from a TOML file, metrics per case")
    sw.add_argument("file", metavar="GRID.toml")
    sw.add_argument("--out", help="Parquet directory the cases are written to as they finish; a rerun "
                                  "with the same --out runs only the cases not yet there")
    sw.add_argument("--backend", choices=("threads", "dask"), default="threads")
    sw.add_argument("--threads", type=int, help="threads (default: all cores)")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    sw.set_defaults(run=_sweep)

    st = sub.add_parser("study", help="the paper's study: sweep, variable damper, bench; writes DIR/report.md")
    st.add_argument("--out", default="hevtorsion-study", help="output folder (default ./hevtorsion-study)")
    st.add_argument("--quiet", action="store_true", help="no progress bar")
    st.set_defaults(run=_study)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.run(args)
    except (ModelError, SolverError) as e:
        print(f"hevtorsion: {type(e).__name__}: {e}", file=sys.stderr)
    except OSError as e:
        print(f"hevtorsion: {e.strerror or e}: {e.filename or ''}".rstrip(": "), file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
