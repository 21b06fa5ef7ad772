"""Property-based tests: every valid input simulates with a closed energy ledger and finite
outputs or fails in time with ht.SolverError; every invalid one is an ht.ModelError naming
the parameter. Nothing else escapes. Strategies are in tests/strategies.py; the number of
examples is set by the Hypothesis profile (tests/conftest.py)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

import hevtorsion as ht
from hevtorsion import scenarios
from strategies import build, log_floats, models, node_names, springs

RTOL, ATOL = 1e-8, 1e-10
#: The ledger's residual is integration error, so it scales with rtol; 1e3·rtol leaves a
#: margin of ~50 over the worst seen in 10^4 random models. The floor [J], far below any
#: driveline's energies, covers models that store next to nothing, where the residual is the
#: round-off drift of a stuck coupling (1e-14 J after 60 ms of a node held against 7 N m).
LEDGER = 1e3 * RTOL
LEDGER_FLOOR = 1e-6


def finite_arrays(raw: dict) -> None:
    for key, value in raw.items():
        if isinstance(value, np.ndarray):
            assert np.all(np.isfinite(value)), key
    for key, value in raw["energy"].items():
        assert np.all(np.isfinite(value)), f"energy.{key}"


def ledger_closes(res: ht.Result) -> None:
    e = res.energy
    throughput = (np.max(np.abs(e.source)) + e.kinetic[0] + e.potential[0]
                  + e.viscous[-1] + e.friction[-1])
    assert np.max(np.abs(e.residual)) <= LEDGER * (throughput + LEDGER_FLOOR)
    scale = LEDGER * (throughput + LEDGER_FLOOR)
    assert np.all(np.diff(e.viscous) >= -scale) and np.all(np.diff(e.friction) >= -scale)


def solver_error_names_the_time(err: ht.SolverError) -> None:
    assert re.search(r"t = [-+0-9.e]+ s", str(err)), str(err)


# --- valid models --------------------------------------------------------------------------


@given(recipe=models(), t_end=st.floats(0.005, 0.1),
       sample_rate=st.one_of(st.none(), st.floats(500.0, 5000.0)), data=st.data())
def test_a_valid_model_simulates_with_a_closed_ledger_or_fails_in_time(recipe, t_end, sample_rate, data):
    m = build(recipe)
    initial = {}
    if data.draw(st.booleans(), label="give an initial state"):
        node = data.draw(st.sampled_from(node_names(recipe)), label="node")
        initial[node] = (data.draw(st.floats(-1.0, 1.0)), data.draw(st.floats(-100.0, 100.0)))
    try:
        res = m.simulate(t_end=t_end, sample_rate=sample_rate, rtol=RTOL, atol=ATOL,
                         initial=initial, max_steps=20_000, outputs=ht.OUTPUTS)
    except ht.SolverError as err:
        event(f"SolverError: {str(err).split(' ')[0]} {str(err).split(' ')[1]}")
        solver_error_names_the_time(err)
        return
    event("simulated")
    finite_arrays(res._raw)
    ledger_closes(res)
    assert np.all(np.diff(res.t) >= 0.0)
    if sample_rate is None:
        assert res.t[-1] == pytest.approx(t_end, rel=1e-12)
    else:
        assert t_end - 1.0 / sample_rate <= res.t[-1] <= t_end * (1 + 1e-12)
    assert all(0.0 <= ev.t <= t_end * (1 + 1e-12) for ev in res.events)
    for method, args, kwargs in recipe:
        if method == "gear":                       # rigid: omega_a = ratio * omega_b
            a, b, ratio = args
            scale = 1.0 + np.max(np.abs(res.speed(a)))
            assert np.max(np.abs(res.speed(a) - ratio * res.speed(b))) <= 1e-9 * scale
        if method == "clutch":                     # a clutch never passes more than it holds
            torque = res.friction_torque(kwargs["name"])
            assert np.all(np.abs(torque) <= kwargs["capacity"] * (1 + 1e-9) + 1e-12)


# --- invalid model parameters --------------------------------------------------------------

NOT_A_NUMBER = ["x", None, [1.0]]
NON_FINITE = [math.nan, math.inf, -math.inf, 10**400]
NEGATIVE = [-1.5, -1e-300]

#: per builder method: parameter -> (where it is in the call, the bad values)
BREAKABLE = {
    "inertia": {"inertia": (1, NOT_A_NUMBER + NON_FINITE + NEGATIVE + [0.0])},
    "shaft": {"stiffness": ("stiffness", NOT_A_NUMBER + NON_FINITE + NEGATIVE),
              "damping": ("damping", NOT_A_NUMBER + NON_FINITE + NEGATIVE)},
    "gear": {"ratio": (2, NOT_A_NUMBER + NON_FINITE + [0.0])},
    "planetary": {"ratio": ("ratio", NOT_A_NUMBER + NON_FINITE)},
    "clutch": {"capacity": ("capacity", NOT_A_NUMBER + NON_FINITE + NEGATIVE),
               "kinetic": ("kinetic", ["x", [1.0]] + NON_FINITE + NEGATIVE)},   # None: = capacity
}


def _set(op, where, value):
    method, args, kwargs = op
    if isinstance(where, int):
        args = args[:where] + (value,) + args[where + 1:]
    else:
        kwargs = {**kwargs, where: value}
    return method, args, kwargs


@given(recipe=models(), data=st.data())
def test_a_bad_parameter_is_a_model_error_naming_it(recipe, data):
    targets = [i for i, (method, _, _) in enumerate(recipe) if method in BREAKABLE]
    i = data.draw(st.sampled_from(targets), label="element")
    method, args, kwargs = recipe[i]
    param = data.draw(st.sampled_from(sorted(BREAKABLE[method])), label="parameter")
    where, bad = BREAKABLE[method][param]
    value = data.draw(st.sampled_from(bad), label="value")
    broken = list(recipe)
    broken[i] = _set(recipe[i], where, value)
    who = args[0] if method == "inertia" else kwargs["name"]
    with pytest.raises(ht.ModelError) as info:
        build(broken).simulate(t_end=0.01, max_steps=1000)
    message = str(info.value)
    assert who in message and param in message, message


@given(recipe=models(), data=st.data())
def test_a_bad_connection_is_a_model_error_naming_the_element(recipe, data):
    targets = [i for i, (method, _, _) in enumerate(recipe) if method in ("shaft", "clutch", "gear", "damper")]
    assume(targets)
    i = data.draw(st.sampled_from(targets), label="element")
    method, args, kwargs = recipe[i]
    fault = data.draw(st.sampled_from(["unknown node", "to itself"]), label="fault")
    other = "nowhere" if fault == "unknown node" else args[0]
    broken = list(recipe)
    broken[i] = (method, (args[0], other) + args[2:], kwargs)
    with pytest.raises(ht.ModelError) as info:
        build(broken).simulate(t_end=0.01, max_steps=1000)
    message = str(info.value)
    assert kwargs["name"] in message and ("nowhere" in message if fault == "unknown node" else "itself" in message)


@given(recipe=models(), data=st.data())
def test_a_bad_option_is_a_model_error_naming_it(recipe, data):
    option, value = data.draw(st.sampled_from([
        ("t_end", v) for v in NOT_A_NUMBER + NON_FINITE + NEGATIVE + [0.0]] + [
        ("rtol", v) for v in NON_FINITE + NEGATIVE + [0.0, 1.0]] + [
        ("atol", v) for v in NON_FINITE + NEGATIVE + [0.0]] + [
        ("sample_rate", v) for v in NON_FINITE + NEGATIVE + [0.0]] + [
        ("max_step", v) for v in [math.nan, -1.0, 0.0]] + [
        ("max_steps", v) for v in [0, -3, 2.5, "many"]]), label="option")
    options = {"t_end": 0.01, option: value}
    with pytest.raises(ht.ModelError) as info:
        build(recipe).simulate(**options)
    assert option in str(info.value)


@given(recipe=models(), data=st.data())
def test_a_bad_initial_state_is_a_model_error_naming_the_node(recipe, data):
    node = data.draw(st.sampled_from(node_names(recipe) + ["nowhere"]), label="node")
    state = data.draw(st.sampled_from([(math.nan, 0.0), (0.0, math.inf), (0.0, 1e300), ("a", 0.0),
                                       (0.0,), None]), label="state")
    if node != "nowhere" and state == (0.0, 1e300):
        # finite, but 0.5·J·ω² overflows: refused up front unless the node cannot move
        try:
            build(recipe).simulate(t_end=0.01, initial={node: state}, max_steps=1000)
        except ht.ModelError as err:
            assert "initial" in str(err)
        except ht.SolverError as err:
            solver_error_names_the_time(err)
        return
    with pytest.raises(ht.ModelError) as info:
        build(recipe).simulate(t_end=0.01, initial={node: state}, max_steps=1000)
    assert "initial" in str(info.value) and node in str(info.value)


# --- dampers -------------------------------------------------------------------------------


@given(spring=springs(), theta=st.lists(st.floats(-0.5, 0.5), min_size=2, max_size=20))
def test_a_spring_is_continuous_odd_signed_and_integrates_its_rates(spring, theta):
    theta = np.sort(np.asarray(theta))
    torque = spring.torque(theta)
    assert np.all(np.isfinite(torque))
    assert np.all(np.sign(torque) * np.sign(theta) >= 0.0)
    assert np.all(np.diff(torque) >= -1e-9 * (1 + np.max(np.abs(torque))))   # rates are >= 0
    # independent integral of the stage rates from 0 to each angle
    for th, tq in zip(theta, torque):
        rates, angles = ((spring.drive_rates, spring.drive_angles) if th >= 0
                         else (spring.coast_rates, spring.coast_angles))
        edges = (0.0, *angles, math.inf)
        total = sum(r * max(0.0, min(abs(th), hi) - lo) for r, lo, hi in zip(rates, edges, edges[1:]))
        assert tq == pytest.approx(math.copysign(total, th) if th else 0.0, rel=1e-12, abs=1e-12)


DAMPER_FAULTS = {
    "Spring.drive_rates[0]": lambda: ht.Spring([-1.5], [], [1.0], []),
    "Spring.coast_angles": lambda: ht.Spring([1.0], [], [1.0, 2.0, 3.0], [0.2, 0.1]),
    "Spring.drive_rates needs one more entry": lambda: ht.Spring([1.0, 2.0], [], [1.0], []),
    "Spring.coast_angles[0]": lambda: ht.Spring([1.0], [], [1.0, 2.0], [-0.1]),
    "FrictionElement.hysteresis": lambda: ht.FrictionElement(-1.5),
    "FrictionElement.play": lambda: ht.FrictionElement(1.0, play=math.nan),
    "FrictionElement.drive_windows[0].lo": lambda: ht.FrictionElement(1.0, drive_windows=[(-0.1, 0.2)]),
    "FrictionElement.coast_windows[0] needs lo < hi": lambda: ht.FrictionElement(1.0, coast_windows=[(0.2, 0.1)]),
    "FrictionElement.coast_windows[0] must be a (lo, hi) pair": lambda: ht.FrictionElement(1.0, coast_windows=[(0.1,)]),
    "Limiter.static": lambda: ht.Limiter(static=0.0),
    "Limiter.kinetic": lambda: ht.Limiter(static=10.0, kinetic=-1.0),
    "Limiter.plate_inertia": lambda: ht.Limiter(static=10.0, plate_inertia=10**400),
    "Damper.viscous": lambda: ht.Damper(ht.Spring.symmetric([1.0]), viscous=-1.5),
    "Damper.hysteresis[0]": lambda: ht.Damper(ht.Spring.symmetric([1.0]), hysteresis=[3.0]),
}


@pytest.mark.parametrize("words", sorted(DAMPER_FAULTS))
def test_a_bad_damper_part_is_a_model_error_naming_it(words):
    with pytest.raises(ht.ModelError) as info:
        DAMPER_FAULTS[words]()
    assert words in str(info.value)


@given(spring=springs(), static=log_floats(0.5, 2.7), excess=st.floats(1e-6, 1.0))
def test_a_limiter_sliding_above_its_breakaway_torque_is_refused_by_the_core(spring, static, excess):
    d = ht.Damper(spring, limiter=ht.Limiter(static=static, kinetic=static * (1 + excess)))
    with pytest.raises(ht.ModelError, match="limiter.kinetic"):
        ht.Model().inertia("a", 1.0).damper("a", "ground", d, name="d").simulate(t_end=0.01)


# --- disc springs --------------------------------------------------------------------------


@st.composite
def disc_springs(draw) -> ht.DiscSpring:
    De = draw(st.floats(0.02, 0.3))
    Di = De / draw(st.floats(1.2, 3.5))
    t = draw(st.floats(2e-4, 0.01))
    return ht.DiscSpring(De=De, Di=Di, t=t, h0=t * draw(st.floats(0.1, 3.5)),
                         E=draw(st.floats(1e11, 2.2e11)), nu=draw(st.floats(0.2, 0.4)))


@given(spring=disc_springs(), fraction=st.floats(0.0, 1.0))
def test_a_disc_spring_rises_to_its_peak_and_inverts(spring, fraction):
    s = np.linspace(0.0, spring.s_flat, 201)
    force = spring.force(s)
    assert np.all(np.isfinite(force)) and force[0] == 0.0
    rising = s <= spring.s_peak
    assert np.all(np.diff(force[rising]) >= -1e-12 * np.max(force))
    # the stiffness is the derivative of the force: central differences inside the range
    h = 1e-6 * spring.s_flat
    x = np.clip(fraction * spring.s_flat, h, spring.s_flat - h)
    numeric = (spring.force(x + h) - spring.force(x - h)) / (2 * h)
    assert spring.stiffness(x) == pytest.approx(numeric, rel=1e-5, abs=1e-7 * spring.force_flat / spring.s_flat)
    # deflection_at inverts force on the rising branch
    target = fraction * float(spring.force(spring.s_peak))
    assert float(spring.force(spring.deflection_at(target))) == pytest.approx(target, rel=1e-9, abs=1e-9)


DISC_OK = dict(De=0.1, Di=0.05, t=0.002, h0=0.003)


@given(param=st.sampled_from(["De", "Di", "t", "h0", "E", "nu"]),
       value=st.sampled_from(NOT_A_NUMBER + NON_FINITE + NEGATIVE + [0.0, True]))
def test_a_bad_disc_spring_is_a_model_error_naming_the_parameter(param, value):
    with pytest.raises(ht.ModelError) as info:
        ht.DiscSpring(**{**DISC_OK, param: value})
    assert param in str(info.value)


@given(spring=disc_springs(), s=st.one_of(st.floats(allow_nan=True), st.sampled_from([math.nan, -1e-3, 10**400, "x"])))
def test_a_deflection_outside_free_to_flat_is_a_model_error(spring, s):
    slack = 1e-9 * spring.s_flat        # round-off at the ends is clipped, as documented
    if isinstance(s, float) and -slack <= s <= spring.s_flat + slack:
        assert math.isfinite(float(spring.force(s)))
        return
    with pytest.raises(ht.ModelError, match="s "):
        spring.force(s)


# --- scenarios -----------------------------------------------------------------------------

START = dict(vehicle_speed=st.floats(0.0, 15.0), drag_start=st.floats(0.0, 0.1),
             drag_time=st.floats(0.1, 0.3), drag_speed=st.floats(ht.rpm(500), ht.rpm(1100)),
             release_time=st.floats(0.0, 0.2), kp=st.floats(1.0, 40.0), ki=st.floats(0.0, 300.0),
             rest_angle=st.floats(0.0, 2 * math.pi))
COMBINED = dict(vehicle_speed=st.floats(5.0, 30.0), engine_speed=st.floats(ht.rpm(1000), ht.rpm(2500)),
                engine_torque=st.floats(0.0, 300.0), kp=st.floats(1.0, 40.0), ki=st.floats(0.0, 300.0))


@settings(max_examples=6)
@given(which=st.sampled_from(["engine_start", "combined_drive"]), data=st.data(),
       hysteresis=st.floats(0.0, 30.0))
def test_a_scenario_runs_with_a_closed_ledger_or_refuses_its_parameters(which, data, hysteresis):
    space = START if which == "engine_start" else COMBINED
    params = {k: data.draw(v, label=k) for k, v in space.items()}
    make = getattr(scenarios, which)
    t_end = params.get("drag_start", 0.0) + params.get("drag_time", 0.0) + 0.1
    try:
        sc = (make(ht.dampers.conventional(hysteresis), t_end=t_end, **params) if which == "engine_start"
              else make(ht.dampers.conventional(hysteresis), t_end=0.15, window=0.05, **params))
    except ht.ModelError as err:
        event(f"refused: {str(err)[:40]}")
        assert "scenario" in str(err)
        return
    try:
        res = sc.run(sample_rate=2000.0, rtol=RTOL, atol=ATOL, outputs=ht.OUTPUTS)
    except ht.SolverError as err:
        solver_error_names_the_time(err)
        return
    finite_arrays(res._raw)
    ledger_closes(res)


@pytest.mark.parametrize("which", ["engine_start", "combined_drive"])
@given(data=st.data())
def test_a_bad_scenario_parameter_is_a_model_error_naming_it(which, data):
    space = START if which == "engine_start" else COMBINED
    name = data.draw(st.sampled_from(sorted(k for k in space if k not in ("kp", "ki", "rest_angle"))))
    bad = NOT_A_NUMBER + NON_FINITE + NEGATIVE + [True]
    value = data.draw(st.sampled_from(bad + [0.0] if name in ("drag_start", "drag_time", "release_time") else bad))
    with pytest.raises(ht.ModelError) as info:
        getattr(scenarios, which)(**{name: value})
    assert name in str(info.value)
