"""The paper's E-CVT preset and its two operating conditions."""


import numpy as np
import pytest
import scipy.linalg as sla

import hevtorsion as ht
from hevtorsion import dampers, scenarios
from hevtorsion.lever import Lever
from hevtorsion.powertrain import ECVTParams, ecvt

P = ECVTParams()


@pytest.fixture(scope="module")
def start():
    sc = scenarios.engine_start(dampers.conventional(7.0))
    return sc, sc.run()


@pytest.fixture(scope="module")
def combined():
    sc = scenarios.combined_drive(dampers.conventional(7.0))
    return sc, sc.run()


def test_reduced_model_satisfies_the_lever_equations(start):
    _, r = start
    wc, wr = r.speed("carrier"), r.speed("ring")
    scale = np.max(np.abs(r.speed("s1")))
    np.testing.assert_allclose(r.speed("s1"), (1 - P.i01) * wc + P.i01 * wr, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(r.speed("s2"), (1 - P.i02) * wc + P.i02 * wr, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(r.accel("s1"), (1 - P.i01) * r.accel("carrier") + P.i01 * r.accel("ring"),
                               rtol=0, atol=1e-12 * np.max(np.abs(r.accel("s1"))))
    np.testing.assert_allclose(r.speed("ring"), P.final_drive * r.speed("diff"), rtol=1e-13)
    sp = Lever(P.i01, P.i02).speeds(carrier=wc, ring=wr)
    np.testing.assert_allclose(sp.s2, r.speed("s2"), rtol=0, atol=1e-12 * scale)


def test_power_balance_closes_in_the_energy_ledger():
    sc = scenarios.combined_drive(dampers.conventional(4.0), t_end=0.4, window=0.2)
    r = sc.run(rtol=1e-9, atol=1e-11, outputs=ht.OUTPUTS)
    e = r.energy
    throughput = np.max(np.abs(e.source)) + np.max(e.kinetic)
    assert np.max(np.abs(e.residual)) < 1e-6 * throughput


def test_preset_frequencies_equal_a_lagrange_eigen_solution_of_the_full_system():
    m = ecvt(dampers.conventional(7.0))
    res = m.modal(stuck={"damper.hysteresis": False, "damper.limiter": True}, wind_up={"damper": ht.deg(3)})
    # the full system, unreduced: nodes with the plate, springs, and the three rigid constraints
    nodes = ["engine", "plate", "carrier", "s1", "s2", "ring", "diff", "wheel", "body"]
    J = np.diag([P.engine_inertia, dampers.LIMITER.plate_inertia, P.carrier_inertia, P.s1_inertia,
                 P.s2_inertia, P.ring_inertia + P.diff_inertia / P.final_drive**2, 0.0, P.wheel_inertia,
                 P.body_inertia])
    idx = {n: i for i, n in enumerate(nodes)}
    K = np.zeros((9, 9))
    for a, b, k in [("plate", "carrier", dampers.RATES[0]), ("diff", "wheel", P.halfshaft_stiffness),
                    ("wheel", "body", P.tyre_stiffness)]:
        g = np.zeros(9)
        g[idx[a]], g[idx[b]] = 1.0, -1.0
        K += k * np.outer(g, g)
    A = np.zeros((4, 9))
    A[0, [idx["s1"], idx["carrier"], idx["ring"]]] = [1, -(1 - P.i01), -P.i01]
    A[1, [idx["s2"], idx["carrier"], idx["ring"]]] = [1, -(1 - P.i02), -P.i02]
    A[2, [idx["ring"], idx["diff"]]] = [1, -P.final_drive]
    A[3, [idx["engine"], idx["plate"]]] = [1, -1]            # the stuck limiter
    Z = sla.null_space(A)
    w2 = sla.eigh(Z.T @ K @ Z, Z.T @ J @ Z, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    f[f < 1e-6] = 0.0
    np.testing.assert_allclose(res.frequencies_hz, f, rtol=1e-9, atol=1e-9)
    # the damper mode sits between the shuffle and the half-shaft mode (docs/parameters.md §10)
    assert 10.0 < res.frequencies_hz[3] < 30.0


def test_engine_start_drags_from_rest_fires_and_idles(start):
    sc, r = start
    w = r.speed("engine")
    assert np.all(np.abs(w[r.t < 0.5]) < 1e-6)                      # at rest on electric drive
    win = sc.windows(r)
    ii = win["ignition_to_idle"]
    assert 0.5 < ii.t0 < ii.t1 <= win["idle"].t0 < win["idle"].t1 == r.t[-1]   # fired, reached idle, settled
    idle = sc.info["idle_speed"]
    last = r.t > r.t[-1] - 0.3
    assert abs(np.mean(w[last]) - idle) < 0.03 * idle               # settles at idle
    assert np.ptp(w[last]) < 0.15 * idle
    # dragged by the motors: the damper is wound to the coast side on average while dragging
    drag = win["drag"].mask(r.t)
    assert np.mean(r.damper_angle()[drag]) < -ht.deg(2)
    # the vehicle keeps rolling at about its speed on electric drive
    v = r.speed("body") * P.wheel_radius
    assert abs(v[-1] - sc.info["vehicle_speed"]) < 0.2 * sc.info["vehicle_speed"]


def test_combined_drive_reaches_a_steady_drive_side_state(combined):
    sc, r = combined
    k = sc.windows(r)["steady"].mask(r.t)
    wc = r.speed("carrier")[k]
    assert abs(np.mean(wc) - sc.info["engine_speed"]) < 0.01 * sc.info["engine_speed"]
    v = r.speed("body")[k] * P.wheel_radius
    assert abs(v[-1] - v[0]) < 0.005 * sc.info["vehicle_speed"]
    theta = r.damper_angle()[k]
    assert np.all(theta > 0)                                          # drive side throughout
    # the mean damper torque carries the engine's brake torque
    assert abs(np.mean(r.damper_torque()[k]) - sc.info["engine_torque"]) < 0.05 * sc.info["engine_torque"]


def test_both_complete_at_rtol_1e6(start, combined):
    for sc, r in (start, combined):
        assert r.t[-1] == pytest.approx(sc.t_end)
        assert np.all(np.isfinite(r.accel("carrier")))


@pytest.mark.parametrize("make, kwargs, word", [
    (scenarios.engine_start, {"vehicle_speed": -1.0}, "vehicle_speed"),
    (scenarios.engine_start, {"drag_speed": ht.rpm(600)}, "ignition_speed"),
    (scenarios.engine_start, {"vehicle_speed": 60.0}, "vehicle_speed.*s1"),
    (scenarios.engine_start, {"params": ECVTParams(grade=0.35)}, "motor_max_torque"),
    (scenarios.combined_drive, {"engine_speed": -5.0}, "engine_speed"),
    (scenarios.combined_drive, {"engine_torque": 400.0}, "engine_torque"),
    (scenarios.combined_drive, {"vehicle_speed": 45.0}, "vehicle_speed.*s1"),
    # with the Ravigneaux lever 250 N·m of engine torque is within the 250 N·m motors (EM2 gives 116 N·m); 100 N·m motors are not
    (scenarios.combined_drive, {"engine_torque": 250.0, "params": ECVTParams(motor_max_torque=100.0)}, "motor_max_torque"),
])
def test_bad_scenario_parameters_are_model_errors(make, kwargs, word):
    with pytest.raises(ht.ModelError, match=word):
        make(dampers.conventional(7.0), **kwargs)
