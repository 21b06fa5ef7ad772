"""The thin Python layer: dataclass defaults, the spec it hands the core, result lookup, CLI."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

import hevtorsion as ht
from hevtorsion import cli
from strategies import springs


def test_units():
    assert ht.deg(180.0) == pytest.approx(math.pi)
    assert ht.rpm(60.0) == pytest.approx(2 * math.pi)
    np.testing.assert_allclose(ht.to_deg(ht.deg(np.array([1.0, -30.0]))), [1.0, -30.0])
    assert ht.to_rpm(ht.rpm(3000.0)) == pytest.approx(3000.0)


def test_staged_spring_torque_is_continuous_and_piecewise_linear():
    s = ht.Spring(drive_rates=[1000.0, 2000.0, 1e6], drive_angles=[0.1, 0.2],
                  coast_rates=[500.0, 1e6], coast_angles=[0.05])
    theta = np.array([-0.1, -0.05, 0.0, 0.05, 0.1, 0.15, 0.25])
    np.testing.assert_allclose(s.torque(theta),
                               [-25.0 - 5e4, -25.0, 0.0, 50.0, 100.0, 200.0, 300.0 + 5e4])
    d = ht.Damper(s)
    np.testing.assert_allclose(d.spring_torque(theta), s.torque(theta))
    assert s.max_rate == 1e6


def test_wind_up_at_inverts_the_staged_spring():
    s = ht.Spring(drive_rates=[1000.0, 2000.0, 1e6], drive_angles=[0.1, 0.2],
                  coast_rates=[500.0, 1e6], coast_angles=[0.05])
    theta = [-0.1, -0.05, -0.01, 0.0, 0.05, 0.1, 0.15, 0.25]
    torque = [-25.0 - 5e4, -25.0, -5.0, 0.0, 50.0, 100.0, 200.0, 300.0 + 5e4]
    d = ht.Damper(s)
    for th, t in zip(theta, torque):
        assert d.wind_up_at(t) == pytest.approx(th, rel=1e-12, abs=1e-15)
    # A void stage is flat: the inverse gives where the flat starts; a side that stops
    # carrying more never reaches a larger torque.
    v = ht.Spring(drive_rates=[0.0, 100.0], drive_angles=[0.1], coast_rates=[100.0, 0.0], coast_angles=[0.1])
    assert v.wind_up_at(0.0) == 0.0 and v.wind_up_at(5.0) == pytest.approx(0.15)
    assert v.wind_up_at(-10.0) == pytest.approx(-0.1) and v.wind_up_at(-10.5) == -math.inf
    with pytest.raises(ht.ModelError, match="torque"):
        s.wind_up_at(float("nan"))


@given(springs(), st.floats(-0.5, 0.5))
def test_wind_up_at_is_the_inverse_of_the_spring_law(spring, theta):
    t = float(spring.torque(theta))
    back = spring.wind_up_at(t)
    # The forward law at the inverse gives the torque back; where the stage at theta has a
    # rate the inverse is unique and gives theta back, in a void stage the start of the flat.
    assert float(spring.torque(back)) == pytest.approx(t, rel=1e-12, abs=1e-9)
    rates, angles = ((spring.drive_rates, spring.drive_angles) if theta >= 0.0
                     else (spring.coast_rates, spring.coast_angles))
    stage = int(np.searchsorted(angles, abs(theta), side="right"))
    if rates[stage] > 0.0:
        assert back == pytest.approx(theta, rel=1e-9, abs=1e-12)
    else:
        assert abs(back) <= abs(theta) and back * theta >= 0.0


def test_linear_damper_and_defaults():
    d = ht.Damper.linear(1500.0, 12.0)
    assert d.spring.drive_rates == (1500.0,) and d.spring.coast_angles == ()
    (e,) = d.hysteresis
    assert e == ht.FrictionElement(12.0)
    assert e.drive_windows is None and e.coast_windows is None and e.play == 0.0
    assert ht.Damper.linear(1500.0).hysteresis == ()
    lim = ht.Limiter(220.0)
    assert lim.kinetic == 220.0 and lim.plate_inertia > 0
    assert ht.Harmonic(1.0, [2.0, 3.0], [4.0, 5.0]).phases == (0.0, 0.0)


def test_dataclasses_are_frozen_and_hashable():
    e = ht.FrictionElement(5.0, coast_windows=[(0.0, 0.1), (0.2, math.inf)])
    assert e.coast_windows == ((0.0, 0.1), (0.2, math.inf))
    with pytest.raises(AttributeError):
        e.hysteresis = 3.0
    assert hash(ht.Damper.linear(1000.0, 5.0)) == hash(ht.Damper.linear(1000.0, 5.0))


def test_spec_follows_the_contract():
    damper = ht.Damper(ht.Spring.symmetric([1000.0]),
                       hysteresis=[ht.FrictionElement(10.0, drive_windows=[],
                                                      coast_windows=[(0.0, 0.1)], play=0.01)],
                       limiter=ht.Limiter(200.0, 180.0), viscous=0.1)
    m = (ht.Model().inertia("e", 0.2).inertia("c", 0.1).inertia("w", 1.0)
         .damper("e", "c", damper).shaft("c", "w", 100.0).shaft("w", "ground", 0.0, 1.0)
         .gear("c", "w", 2.0, name="final").clutch("e", "ground", 30.0)
         .torque("e", ht.Table([0.0, 1.0], [0.0, 10.0])))
    spec = m.spec()
    assert [s["name"] for s in spec["shafts"]] == ["shaft0", "shaft1"]
    assert spec["gears"] == [{"name": "final", "a": "c", "b": "w", "ratio": 2.0}]
    assert spec["clutches"][0] == {"name": "clutch0", "a": "e", "b": "ground",
                                   "capacity": 30.0, "kinetic": 30.0}
    (d,) = spec["dampers"]
    assert d["hysteresis"] == [{"hysteresis": 10.0, "drive_windows": [],
                                "coast_windows": [[0.0, 0.1]], "play": 0.01}]
    assert d["limiter"] == {"static": 200.0, "kinetic": 180.0, "plate_inertia": 2e-3}
    assert spec["sources"] == [{"node": "e", "kind": "table", "t": [0.0, 1.0],
                                "torque": [0.0, 10.0]}]
    spec["nodes"].clear()
    assert len(m.spec()["nodes"]) == 3              # a copy


def test_default_names_skip_the_taken_ones():
    m = ht.Model().inertia("a", 1.0).shaft("a", "ground", 1.0, name="shaft1")
    m.shaft("a", "ground", 1.0).shaft("a", "ground", 1.0)
    assert [s["name"] for s in m.spec()["shafts"]] == ["shaft1", "shaft0", "shaft2"]


@pytest.fixture(scope="module")
def two_dampers():
    d = ht.Damper.linear(1000.0, 5.0)
    m = (ht.Model().inertia("a", 0.1).inertia("b", 0.1).inertia("c", 0.1)
         .damper("a", "b", d).damper("b", "c", d, name="second")
         .torque("a", ht.Harmonic(amplitudes=[20.0], omegas=[100.0])))
    return m.simulate(t_end=0.05, sample_rate=2000.0, outputs=ht.OUTPUTS)


def test_result_lookup_by_name(two_dampers):
    res = two_dampers
    assert res.node_names[:3] == ["a", "b", "c"]
    assert res.damper_names == ["damper0", "second"]
    assert res.angle("a").shape == res.t.shape
    assert np.shares_memory(res.angle("a"), res._raw["angle"])      # a view, no copy
    np.testing.assert_allclose(res.damper_angle("second"), res.angle("b") - res.angle("c"),
                               rtol=1e-12, atol=1e-15)
    with pytest.raises(ht.ModelError, match="nosuch"):
        res.speed("nosuch")
    with pytest.raises(ht.ModelError, match="name the one"):
        res.damper_torque()
    with pytest.raises(ht.ModelError, match="xx"):
        res.friction_state("xx")
    assert set(vars(res.energy)) == {"kinetic", "potential", "viscous", "friction", "source",
                                     "residual"}


def test_to_pandas(two_dampers):
    pd = pytest.importorskip("pandas")
    df = two_dampers.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == len(two_dampers.t)
    assert "speed[a]" in df and "damper_torque[second]" in df and "energy[residual]" in df
    columns = two_dampers.columns()
    assert list(columns) == ["t", *df.columns]
    np.testing.assert_array_equal(df.index, columns["t"])
    np.testing.assert_array_equal(df["speed[a]"], two_dampers.speed("a"))


def test_plot(two_dampers):
    pytest.importorskip("matplotlib")
    import matplotlib
    matplotlib.use("Agg")
    fig = two_dampers.plot(nodes=["a", "c"])
    speed, accel, angle, torque = fig.axes
    assert [line.get_label() for line in speed.lines] == ["a", "c"]
    np.testing.assert_array_equal(accel.lines[1].get_ydata(), two_dampers.accel("c"))
    assert [line.get_label() for line in torque.lines] == two_dampers.damper_names
    np.testing.assert_array_equal(angle.lines[1].get_ydata(), two_dampers.damper_angle("second"))
    np.testing.assert_array_equal(torque.lines[0].get_ydata(), two_dampers.damper_torque("damper0"))


def test_no_pandas_or_matplotlib_at_import():
    import subprocess
    import sys
    code = "import sys, hevtorsion; print('pandas' in sys.modules, 'matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_cli_bench(capsys):
    assert cli.main(["bench", "--stiffness", "3000", "--hysteresis", "20", "--amplitude", "6"]) == 0
    out = capsys.readouterr().out
    width = float(out.split("deg:")[1].split()[0])
    assert width == pytest.approx(20.0, rel=5e-3)


def test_cli_reports_model_errors(capsys):
    assert cli.main(["bench", "--stiffness", "-1", "--hysteresis", "20", "--amplitude", "6"]) == 2
    assert "ModelError" in capsys.readouterr().err
