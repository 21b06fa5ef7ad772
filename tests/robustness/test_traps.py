"""Numerical traps: chattering and Zeno behaviour provoked on purpose, extreme but valid
ranges, the output-size guard, and determinism across runs, processes and threads.

A trap must end resolved (the coupling stuck) or with ht.SolverError naming the time and
the element, within bounded steps and events; each runs in a subprocess with a deadline,
so a call that hangs fails the test instead of the suite.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import hevtorsion as ht
OUTPUTS = ht.OUTPUTS   # the determinism checks compare every column, the ledger included
from hevtorsion._core import MAX_OUTPUT_VALUES

DEADLINE = 60.0     # [s] for one trap, far above what any takes (< 2 s)
MAX_STEPS = 200_000


def run_isolated(code: str) -> dict:
    """Run `code` (which builds `m` and `options`) in a fresh interpreter under DEADLINE;
    returns what it did: the outcome, the error text or the stats and events."""
    program = textwrap.dedent("""
        import json, math, hevtorsion as ht
        {code}
        try:
            res = m.simulate(**options)
        except ht.SolverError as err:
            print(json.dumps({{"outcome": "SolverError", "message": str(err)}}))
        else:
            states = {{n: res.friction_state(n)[-1].item() for n in res.friction_names}}
            print(json.dumps({{"outcome": "ok", "stats": res.stats, "events": len(res.events),
                               "final_states": states, "t_end": res.t[-1].item()}}))
    """).format(code=textwrap.dedent(code))
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                          timeout=DEADLINE, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def resolved_or_named(outcome: dict, element: str) -> None:
    """Stuck at the end, within the budgets, or a SolverError naming the time and element."""
    if outcome["outcome"] == "SolverError":
        msg = outcome["message"]
        assert "t = " in msg and element in msg, msg
        return
    assert outcome["stats"]["steps"] + outcome["stats"]["rejected_steps"] <= MAX_STEPS
    assert outcome["events"] <= outcome["stats"]["steps"] + 10


TRAPS = {
    # 1e-6 kg m^2 between a brake and a shaft to a driven flywheel: the brake slips and
    # sticks with every swing of the shaft torque, the tiny inertia stopping in microseconds
    "tiny inertia against friction": ("""
        m = (ht.Model().inertia("tiny", 1e-6).inertia("flywheel", 0.5)
             .clutch("tiny", "ground", capacity=20.0, name="brake")
             .shaft("tiny", "flywheel", stiffness=2e4, damping=0.5)
             .torque("flywheel", ht.Harmonic(amplitudes=[200.0], omegas=[300.0])))
        options = dict(t_end=0.2, max_steps=%d)
    """ % MAX_STEPS, "brake"),
    # the torque hovers within 1e-8 N m of the breakaway torque, on a tiny inertia
    "forcing hovering at the breakaway torque": ("""
        m = (ht.Model().inertia("a", 1e-6).clutch("a", "ground", capacity=10.0, name="brake")
             .torque("a", ht.Harmonic(mean=10.0, amplitudes=[1e-8], omegas=[2e5])))
        options = dict(t_end=0.05, max_steps=%d)
    """ % MAX_STEPS, "brake"),
    # a 1e-6 kg m^2 plate between two friction couplings: each one's slip loads the other
    "two friction couplings in series lock each other": ("""
        m = (ht.Model().inertia("engine", 0.2).inertia("plate", 1e-6).inertia("gearbox", 2.0)
             .clutch("engine", "plate", capacity=30.0, kinetic=25.0, name="c1")
             .clutch("plate", "gearbox", capacity=25.0, kinetic=24.0, name="c2")
             .torque("engine", ht.Harmonic(mean=10.0, amplitudes=[80.0], omegas=[150.0])))
        options = dict(t_end=0.2, max_steps=%d)
    """ % MAX_STEPS, "c"),
    # a damper's friction and a clutch in parallel across the same two nodes: stuck together
    # their torque split is undetermined
    "two friction couplings in parallel": ("""
        m = (ht.Model().inertia("a", 0.2).inertia("b", 0.1)
             .clutch("a", "b", capacity=30.0, name="clutch")
             .damper("a", "b", ht.Damper.linear(1000.0, 10.0), name="d")
             .torque("a", ht.Harmonic(amplitudes=[100.0], omegas=[100.0])))
        options = dict(t_end=0.1, max_steps=%d)
    """ % MAX_STEPS, "clutch"),
    # a free-play plate whose edge is the spring's equilibrium, shaken fast across it
    "free play pressed at its edge by a fast alternating torque": ("""
        d = ht.Damper(ht.Spring.symmetric([500.0]), hysteresis=[ht.FrictionElement(4.0, play=1e-3)])
        m = (ht.Model().inertia("a", 1e-4).damper("a", "ground", d, name="d")
             .torque("a", ht.Harmonic(mean=0.25, amplitudes=[1.0], omegas=[2e4])))
        options = dict(t_end=0.05, max_steps=%d)
    """ % MAX_STEPS, "d."),
}


@pytest.mark.parametrize("trap", sorted(TRAPS))
def test_a_trap_ends_resolved_or_names_time_and_element(trap):
    code, element = TRAPS[trap]
    outcome = run_isolated(code)
    resolved_or_named(outcome, element)


def test_the_tiny_inertia_ends_stuck_once_the_flywheel_has_stopped():
    # 200 N m for 0.1 s against the 20 N m brake, then the brake alone: the flywheel (0.5 kg m^2)
    # reaches (200 - 20) / 0.5 * 0.1 = 36 rad/s and stops 36 / (20 / 0.5) = 0.9 s later; then
    # the brake holds what is left of the shaft's wind-up (Coulomb decay) and stays stuck
    outcome = run_isolated("""
        m = (ht.Model().inertia("tiny", 1e-6).inertia("flywheel", 0.5)
             .clutch("tiny", "ground", capacity=20.0, name="brake")
             .shaft("tiny", "flywheel", stiffness=2e4, damping=0.5)
             .torque("flywheel", ht.Table([0.0, 0.1, 0.1 + 1e-9], [200.0, 200.0, 0.0])))
        options = dict(t_end=1.5, max_steps=%d)
    """ % MAX_STEPS)
    resolved_or_named(outcome, "brake")
    assert outcome["outcome"] == "ok" and outcome["final_states"] == {"brake": 0}


def test_parallel_friction_shares_in_proportion_to_capacity():
    # once refused as statically indeterminate; now the two stuck couplings share the holding
    # torque as their capacities, 30 : 10/2 (docs/numerics.md), and break away together
    code, _ = TRAPS["two friction couplings in parallel"]
    outcome = run_isolated(code)
    assert outcome["outcome"] == "ok"
    m = (ht.Model().inertia("a", 0.2).inertia("b", 0.1)
         .clutch("a", "b", capacity=30.0, name="clutch")
         .damper("a", "b", ht.Damper.linear(1000.0, 10.0), name="d")
         .torque("a", ht.Harmonic(amplitudes=[200.0], omegas=[100.0])))
    res = m.simulate(t_end=0.1, sample_rate=10_000.0)  # stuck, b takes 200/3 N m at most > 35
    both = (res.friction_state("clutch") == 0) & (res.friction_state("d.hysteresis") == 0)
    both &= np.abs(res.friction_torque("d.hysteresis")) > 1e-3
    assert both.sum() > 50  # held together from 0 to 5.5 ms and from 28.2 to 30.0 ms
    ratio = res.friction_torque("clutch")[both] / res.friction_torque("d.hysteresis")[both]
    np.testing.assert_allclose(ratio, 30.0 / 5.0, rtol=1e-9)
    breaks = [e for e in res.events if e.before == "stuck"]
    assert {e.element for e in breaks} == {"clutch", "d.hysteresis"}
    for e in breaks:  # each breakaway has its partner at the same instant
        assert any(o.element != e.element and abs(o.t - e.t) < 1e-9 for o in breaks)


def test_a_bang_bang_torque_faster_than_the_guard_span_is_chattering_named():
    # the torque flips between +-2x the brake's capacity every 5e-13 s: more switches in 1e-9 s
    # than the guard allows, so the call ends with the time and the element, not a spin
    steps = 4000
    t = [k * 5e-13 for k in range(steps)]
    torque = [40.0 if k % 2 else -40.0 for k in range(steps)]
    outcome = run_isolated(f"""
        m = (ht.Model().inertia("a", 1e-6).clutch("a", "ground", capacity=20.0, name="brake")
             .torque("a", ht.Table({t!r}, {torque!r})))
        options = dict(t_end={t[-1]!r}, max_steps={MAX_STEPS})
    """)
    resolved_or_named(outcome, "brake")
    assert outcome["outcome"] == "SolverError" and "chattering" in outcome["message"]


# --- extreme but valid ranges -------------------------------------------------------------

LIMITER = 100.0


@pytest.mark.parametrize("J", [1e-6, 1e3])
@pytest.mark.parametrize("k", [1.0, 1e8])
@pytest.mark.parametrize("H", [0.0, 0.95 * 2 * LIMITER])
def test_extreme_ranges_complete_or_fail_clearly(J, k, H):
    # H is the full loop width: the friction torque H/2 = 0.95 of the limiter torque
    d = ht.Damper.linear(k, H, limiter=ht.Limiter(static=LIMITER, kinetic=0.9 * LIMITER))
    m = (ht.Model().inertia("engine", J).inertia("gearbox", 1.0)
         .damper("engine", "gearbox", d, name="d").shaft("gearbox", "ground", 1e3, 5.0)
         .torque("engine", ht.Harmonic(mean=20.0, amplitudes=[150.0], omegas=[100.0])))
    try:
        res = m.simulate(t_end=0.5, max_steps=MAX_STEPS, outputs=ht.OUTPUTS)
    except ht.SolverError as err:
        assert "t = " in str(err)
        return
    assert np.all(np.isfinite(res._raw["speed"]))
    assert np.all(np.abs(res.friction_torque("d.limiter")) <= LIMITER * (1 + 1e-9))
    e = res.energy
    assert np.max(np.abs(e.residual)) <= 1e-3 * (np.max(np.abs(e.source)) + e.viscous[-1] + e.friction[-1])


def test_a_sixty_second_run_completes_on_a_heavy_driveline():
    d = ht.Damper.linear(1e8, 5.0)
    m = (ht.Model().inertia("a", 1e3).inertia("b", 1.0).damper("a", "b", d)
         .shaft("b", "ground", 100.0, 1.0)
         .torque("a", ht.Harmonic(mean=1.0, amplitudes=[3.0], omegas=[50.0])))
    res = m.simulate(t_end=60.0, sample_rate=100.0)
    assert res.t[-1] == 60.0 and len(res.t) == 6001
    assert np.all(np.isfinite(res._raw["angle"]))


def test_an_output_beyond_the_limit_is_refused_up_front_with_the_sizes():
    m = ht.Model().inertia("a", 1.0).shaft("a", "ground", 10.0)
    with pytest.raises(ht.ModelError) as info:
        m.simulate(t_end=3600.0, sample_rate=1e6)
    msg = str(info.value)
    columns = 4 * 1 + 1 + 1      # angle, speed, accel, source torque of one node, the shaft's torque and t (no ledger by default)
    assert "sample_rate" in msg and "t_end = 3600" in msg
    asked, limit = re.search(r"gives ([0-9.e+-]+) output values \(> ([0-9.e+-]+)\)", msg).groups()
    assert float(asked) == pytest.approx((3600.0 * 1e6 + 1) * columns, rel=1e-3)
    assert float(limit) == MAX_OUTPUT_VALUES


# --- determinism --------------------------------------------------------------------------

def driveline() -> ht.Model:
    spring = ht.Spring(drive_rates=[1200.0, 3500.0], drive_angles=[ht.deg(4)],
                       coast_rates=[900.0, 3000.0], coast_angles=[ht.deg(3)])
    d = ht.Damper(spring, viscous=0.2, limiter=ht.Limiter(static=150.0, kinetic=140.0),
                  hysteresis=[ht.FrictionElement(8.0), ht.FrictionElement(20.0, play=ht.deg(1))])
    return (ht.Model().inertia("engine", 0.15).inertia("gearbox", 0.04).inertia("vehicle", 2.0)
            .damper("engine", "gearbox", d).shaft("gearbox", "vehicle", 4000.0, 1.5)
            .clutch("vehicle", "ground", capacity=30.0, kinetic=25.0, name="brake")
            .torque("engine", ht.Harmonic(mean=60.0, amplitudes=[120.0, 40.0], omegas=[180.0, 360.0])))


def arrays(res: ht.Result) -> dict[str, np.ndarray]:
    out = {k: v for k, v in res._raw.items() if isinstance(v, np.ndarray)}
    out.update({f"energy.{k}": v for k, v in res._raw["energy"].items()})
    out["event_t"] = np.array([e.t for e in res.events])
    return out


def identical(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].dtype == b[key].dtype and a[key].tobytes() == b[key].tobytes(), key


def test_results_are_bit_identical_across_processes(tmp_path):
    here = arrays(driveline().simulate(t_end=0.3, sample_rate=5000.0, outputs=OUTPUTS))
    out = tmp_path / "other.npz"
    program = textwrap.dedent(f"""
        import sys, numpy as np
        sys.path.insert(0, {str(__file__.rsplit('/', 1)[0])!r})
        from test_traps import OUTPUTS, arrays, driveline
        np.savez({str(out)!r}, **arrays(driveline().simulate(t_end=0.3, sample_rate=5000.0, outputs=OUTPUTS)))
    """)
    subprocess.run([sys.executable, "-c", program], check=True, timeout=DEADLINE)
    with np.load(out) as other:
        identical(here, dict(other))


def test_concurrent_simulations_from_threads_equal_serial_ones():
    cases = [dict(t_end=0.2, sample_rate=rate, outputs=OUTPUTS) for rate in (2000.0, 3000.0, 5000.0, 7000.0)]
    serial = [arrays(driveline().simulate(**c)) for c in cases]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(lambda c: arrays(driveline().simulate(**c)), cases * 2))
    for i, got in enumerate(threaded):
        identical(serial[i % len(cases)], got)
