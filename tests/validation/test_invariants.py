"""Rung 2: the energy ledger closes and the same input gives bit-identical output."""

import numpy as np
import pytest

import hevtorsion as ht


def driveline():
    """Engine, damper (two stages, windowed friction, viscous term, limiter), gearbox, a
    slipping brake to ground and a shaft to the vehicle, driven by a pulsating torque."""
    spring = ht.Spring(drive_rates=[1200.0, 3500.0], drive_angles=[ht.deg(4)],
                       coast_rates=[900.0, 3000.0], coast_angles=[ht.deg(3)])
    damper = ht.Damper(spring, viscous=0.2, limiter=ht.Limiter(static=150.0, kinetic=140.0),
                       hysteresis=[ht.FrictionElement(8.0),
                                   ht.FrictionElement(20.0, drive_windows=[],
                                                      coast_windows=[(0.0, ht.deg(2))])])
    return (ht.Model()
            .inertia("engine", 0.15).inertia("gearbox", 0.04).inertia("vehicle", 2.0)
            .damper("engine", "gearbox", damper)
            .shaft("gearbox", "vehicle", stiffness=4000.0, damping=1.5)
            .clutch("vehicle", "ground", capacity=30.0, kinetic=25.0, name="brake")
            .torque("engine", ht.Harmonic(mean=60.0, amplitudes=[120.0, 40.0],
                                          omegas=[180.0, 360.0], phases=[0.0, 1.0])))


@pytest.fixture(scope="module")
def res():
    return driveline().simulate(t_end=0.6, sample_rate=5000.0, rtol=1e-8, atol=1e-10, outputs=ht.OUTPUTS)


def test_energy_ledger_closes(res):
    e = res.energy
    throughput = (np.max(np.abs(e.source)) + e.kinetic[0] + e.potential[0]
                  + e.viscous[-1] + e.friction[-1])
    assert e.friction[-1] > 0.01 * throughput      # friction really did work here
    assert e.viscous[-1] > 0.0
    assert np.max(np.abs(e.residual)) < 1e-6 * throughput
    assert np.all(np.diff(e.friction) >= -1e-12 * throughput)
    assert np.all(np.diff(e.viscous) >= -1e-12 * throughput)


def test_balance_of_the_ledger_terms(res):
    e = res.energy
    balance = (e.kinetic + e.potential + e.viscous + e.friction - e.source
               - (e.kinetic[0] + e.potential[0]))
    scale = np.max(np.abs(e.source)) + e.viscous[-1] + e.friction[-1]
    np.testing.assert_allclose(balance, e.residual, rtol=0, atol=1e-9 * scale)


def test_stats_and_events_are_reported(res):
    for key in ("steps", "rejected_steps", "rhs_evaluations", "jacobian_evaluations",
                "factorizations", "events"):
        assert key in res.stats, key
    assert res.stats["steps"] > 0
    assert len(res.events) > 0
    assert all(isinstance(e, ht.Event) for e in res.events)
    assert [e.t for e in res.events] == sorted(e.t for e in res.events)
    assert {"brake"} <= {e.element for e in res.events}


def test_bit_identical_output_twice():
    a = driveline().simulate(t_end=0.3, sample_rate=5000.0)
    b = driveline().simulate(t_end=0.3, sample_rate=5000.0)
    raw_a, raw_b = a._raw, b._raw
    for key, value in raw_a.items():
        if isinstance(value, np.ndarray):
            assert np.array_equal(value, raw_b[key]), key
    for key in raw_a["energy"]:
        assert np.array_equal(raw_a["energy"][key], raw_b["energy"][key]), key
    assert a.events == b.events
    assert a.node_names == b.node_names and a.friction_names == b.friction_names
