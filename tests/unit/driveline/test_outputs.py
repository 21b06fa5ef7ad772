"""simulate(..., outputs=...): only the groups asked for are recorded, each bit for bit the
columns of a run that records everything, and the stepping does not see the difference."""

import math

import numpy as np
import pytest

import hevtorsion as ht
import hevtorsion.dampers as dampers
import hevtorsion.scenarios as scenarios
from hevtorsion.results.result import DEFAULT_OUTPUTS, OUTPUTS

#: the result dict's entries of each group
KEYS = {"angle": ["angle"], "speed": ["speed"], "accel": ["accel"],
        "dampers": ["damper_angle", "damper_torque", "limiter_slip"],
        "friction": ["friction_state", "friction_torque"], "source_torque": ["source_torque"],
        "torques": ["torque"]}
ENERGY = ("kinetic", "potential", "viscous", "friction", "source", "residual")
SUBSETS = [("speed",), ("angle", "speed"), ("accel",), ("dampers",), ("energy",), ("torques",),
           ("friction", "source_torque"), ("speed", "dampers", "energy"), ()]


def damper_case() -> ht.Model:
    """Two inertias through a staged friction damper with a torque limiter, under a pulsating
    engine torque: stick-slip of the hysteresis and of the limiter."""
    w = 1000.0 * math.pi / 30.0
    spring = ht.Spring(drive_rates=(170.0, 800.0, 5e4), drive_angles=(0.12, 0.38),
                       coast_rates=(170.0, 800.0, 5e4), coast_angles=(0.12, 0.38))
    damper = ht.Damper(spring=spring, limiter=ht.Limiter(static=90.0, kinetic=80.0), hysteresis=(
        ht.FrictionElement(3.2),
        ht.FrictionElement(5.8, drive_windows=(), coast_windows=((0.0, 0.05), (0.2, math.inf)))))
    m = ht.Model().inertia("engine", 0.25).inertia("carrier", 0.06)
    m.damper("engine", "carrier", damper, name="damper")
    m.shaft("carrier", "ground", stiffness=0.0, damping=0.2, name="load")
    m.torque("engine", ht.Harmonic(mean=20.0, amplitudes=[120.0, 40.0], omegas=[2 * w, 4 * w], phases=[0.0, 0.3]))
    return m


def run_damper(outputs=None):
    return damper_case().simulate(t_end=0.5, sample_rate=10_000.0, rtol=1e-6, atol=1e-9, outputs=outputs)


def run_engine_start(outputs=None):
    sc = scenarios.engine_start(damper=dampers.conventional(hysteresis=7.0), t_end=2.5)
    return sc.run(outputs=outputs)


CASES = {"damper": run_damper, "engine_start": run_engine_start}


@pytest.fixture(scope="module")
def full():
    return {name: run(OUTPUTS) for name, run in CASES.items()}


def without_wall_time(stats):
    return {k: v for k, v in stats.items() if k != "wall_time"}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("outputs", SUBSETS, ids=lambda o: "+".join(o) or "none")
def test_a_subset_is_the_full_runs_columns_bit_for_bit(full, case, outputs):
    ref, res = full[case], CASES[case](outputs)
    assert ref.events and ref.stats["events"] > 0          # stick-slip happened
    assert res.outputs == outputs
    assert without_wall_time(res.stats) == without_wall_time(ref.stats)
    assert res.events == ref.events
    assert np.array_equal(res.t, ref.t)
    for group, keys in KEYS.items():
        for key in keys:
            if group in outputs:
                assert np.array_equal(res._raw[key], ref._raw[key]), key
                assert res._raw[key].shape == (len(ref.t), ref._raw[key].shape[1])
            else:
                assert res._raw[key].shape[0] == 0, key   # not recorded, not zeros
    for k in ENERGY:
        expected = ref._raw["energy"][k] if "energy" in outputs else np.empty(0)
        assert np.array_equal(res._raw["energy"][k], expected), k


def test_the_default_records_every_group_but_the_ledger(full):
    default = run_damper()
    assert default.outputs == DEFAULT_OUTPUTS == tuple(g for g in OUTPUTS if g != "energy")
    assert full["damper"].outputs == OUTPUTS
    for key in [k for keys in KEYS.values() for k in keys]:
        assert np.array_equal(default._raw[key], full["damper"]._raw[key])
    assert all(len(x) == 0 for x in default._raw["energy"].values())
    with pytest.raises(ht.ModelError, match='energy was not recorded'):
        default.energy


def test_an_unrecorded_group_is_refused_on_access_naming_it(full):
    res = run_damper(("speed",))
    assert np.array_equal(res.speed("engine"), full["damper"].speed("engine"))
    reads = {"angle": lambda: res.angle("engine"), "accel": lambda: res.accel("engine"),
             "dampers": lambda: res.damper_torque("damper"),
             "friction": lambda: res.friction_state("damper.hysteresis"),
             "source_torque": lambda: res.source_torque("engine"),
             "torques": lambda: res.torque("load"), "energy": lambda: res.energy}
    for group, read in reads.items():
        with pytest.raises(ht.ModelError, match=f'{group} was not recorded: simulate\\(..., outputs=...\\) '
                                                f'must include "{group}"'):
            read()
    # a limiter's coupling torque is a friction column, whatever `torque` is asked
    with pytest.raises(ht.ModelError, match="friction was not recorded"):
        res.torque("damper.limiter")


def test_columns_pandas_and_plot_show_what_was_recorded(full):
    res = run_damper(("speed", "energy"))
    columns = res.columns()
    assert res.node_names == ["engine", "carrier", "damper.plate"]
    assert list(columns) == (["t"] + [f"speed[{n}]" for n in res.node_names]
                             + [f"energy[{k}]" for k in ENERGY])
    ref = full["damper"].columns()
    for name, x in columns.items():
        assert np.array_equal(x, ref[name]), name
    assert res.to_pandas().shape == (len(res.t), len(columns) - 1)
    assert "outputs ['speed', 'energy']" in repr(res) and "outputs" not in repr(run_damper())
    pytest.importorskip("matplotlib")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = res.plot()
    assert [ax.get_ylabel() for ax in fig.axes] == ["speed [rad/s]"]
    plt.close(fig)
    with pytest.raises(ht.ModelError, match="nothing to plot"):
        run_damper(("energy",)).plot()


@pytest.mark.parametrize("outputs, match", [
    (("speed", "sped"), '"sped" is not an output group; known: angle, speed, accel, dampers, friction, '
                        'source_torque, torques, energy'),
    (("speed", "accel", "speed"), '"speed" is named twice'),
    ("speed", "options.outputs must be a sequence"),
    (("speed", 3), r"options.outputs\[1\] must be a non-empty string"),
])
def test_a_bad_group_list_is_a_model_error_naming_the_value(outputs, match):
    with pytest.raises(ht.ModelError, match=match) as info:
        run_damper(outputs)
    assert info.value.parameter.startswith("outputs")


def test_a_grid_too_large_for_the_full_trajectory_passes_with_speeds_only():
    """One node: t, angle, speed, accel, source torque and the shaft's torque (the default,
    no ledger) are 6 values a sample; t and the speed 2. 2e7 samples are 1.2e8 values (over the
    limit) or 4e7."""
    m = ht.Model().inertia("a", 1.0).shaft("a", "ground", 10.0)
    asked = dict(t_end=20.0, sample_rate=1e6, max_steps=1)
    with pytest.raises(ht.ModelError, match=r"sample_rate.*1\.200e8 output values"):
        m.simulate(**asked)
    # past the size check, the run stops at its one-step budget
    with pytest.raises(ht.SolverError, match=r"maximum number of steps \(1\)"):
        m.simulate(**asked, outputs=("speed",))


def test_speed_windows_of_a_speeds_only_run_and_a_signal_it_lacks():
    sc = scenarios.engine_start(damper=dampers.conventional(hysteresis=7.0), t_end=2.5)
    full, fast = sc.run(), sc.run(outputs=("speed",))
    assert sc.windows(fast) == sc.windows(full)
    with pytest.raises(ht.ModelError, match='dampers was not recorded.*must include "dampers"'):
        ht.metrics.evaluate(sc, fast, ["damper.torque"])
