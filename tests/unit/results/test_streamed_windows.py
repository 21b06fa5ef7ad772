"""The window metrics a batch streams (evaluating a sample's signals only where a window takes
it, holding a sample while a window's start is pending) against the core's evaluation of the
kept trajectory, where every sample's values are present: the same numbers bit for bit, on
random windows over real runs, and on the study's engine start."""

import numpy as np
import pytest

import hevtorsion as ht
from hevtorsion import metrics
from hevtorsion.results.windows import Crossing, End, Time, WindowSpec
from hevtorsion.sweep import batch
from hevtorsion.zhang2024 import dampers, scenarios

import oracle_windows as oracle

SIGNALS = ["engine.speed", "engine.accel", "carrier.accel", "damper.angle", "damper.torque"]


def _model(hysteresis: float) -> ht.Model:
    m = ht.Model().inertia("engine", 0.2).inertia("carrier", 0.05)
    m.damper("engine", "carrier", ht.Damper.linear(stiffness=500.0, hysteresis=hysteresis), name="damper")
    m.torque("engine", ht.Harmonic(mean=20.0, amplitudes=[30.0], omegas=[60.0]))
    return m


def _edge(rng, depth: int, levels=(0.5, 5.0, 10.0, 20.0, 25.0, 1e3)):
    """A random edge: a time, an end offset, or a crossing of one of `levels` (the engine
    speeds up through 10 and 25 rad/s, never to 1e3), after another edge up to `depth` deep."""
    kind = rng.integers(0, 4 if depth else 2)
    if kind == 0:
        return Time(float(rng.choice([0.0, 0.05, 0.1, 0.2, 0.3])))
    if kind == 1:
        return End(float(rng.choice([0.0, 0.05, 0.1])))
    after = _edge(rng, depth - 1, levels) if rng.integers(0, 2) else None
    return Crossing(str(rng.choice(["engine", "carrier"])), float(rng.choice(levels)), after=after)


def _window(rng, i: int) -> WindowSpec:
    """Mostly windows that hold samples: a start at a low level or an early time, an end at a
    higher level or the end; sometimes any edges, which the run may refuse."""
    if rng.integers(0, 4) == 0:
        return WindowSpec(f"w{i}", _edge(rng, 2), _edge(rng, 2), after=_edge(rng, 1) if rng.integers(0, 3) == 0 else None)
    return WindowSpec(f"w{i}", _edge(rng, 2, (0.5, 5.0, 10.0)), _edge(rng, 2, (20.0, 25.0)))


def _same(streamed: dict, kept: dict):
    assert list(streamed) == list(kept)
    for name, w in streamed.items():
        k = kept[name]
        assert (w.t0, w.t1, w.samples) == (k.t0, k.t1, k.samples), name
        for s in w:
            assert w[s] == k[s], (name, s)


def test_streamed_windows_equal_the_kept_trajectorys_on_random_windows():
    rng = np.random.default_rng(20261215)
    outcomes = {"equal": 0, "refused": 0}
    for trial in range(60):
        windows = tuple(_window(rng, i) for i in range(int(rng.integers(1, 4))))
        sc = ht.Scenario("random", _model(float(rng.choice([0.5, 4.0]))), 0.4, {}, windows, sample_rate=2000.0)
        out = batch([sc], SIGNALS, threads=1, keep_trajectories=True)[0]
        res = sc.run()
        try:
            kept = metrics.evaluate(sc, res, SIGNALS)
        except ht.ModelError as e:
            assert out.exception is not None and str(e).endswith(str(out.exception)), (out.error, e)
            outcomes["refused"] += 1
            continue
        assert not out.error, out.error
        _same(out.windows, kept)
        assert oracle.windows(sc.window_specs, res) == {n: (w.t0, w.t1) for n, w in kept.items()}
        outcomes["equal"] += 1
    assert outcomes["equal"] >= 15 and outcomes["refused"] >= 5, outcomes


@pytest.mark.parametrize("damper", ["conventional", "variable"])
def test_the_study_start_streams_the_metrics_of_its_kept_run(damper):
    sc = scenarios.engine_start(dampers.PRESETS[damper]())
    out = batch([sc])[0]
    res = sc.run()
    assert not out.error
    _same(out.windows, metrics.evaluate(sc, res))
    # the crank window starts at the engine's first motion, after the samples held for it
    assert 0.5 < out.windows["crank"].t0 < out.windows["drag"].t1
