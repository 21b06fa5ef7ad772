"""TOML files: exact round trips, unit suffixes, every rejection naming its key, and the examples."""

import dataclasses
import inspect
import pathlib
import re

import numpy as np
import pytest

import hevtorsion as ht
from hevtorsion import dampers, files, scenarios
from hevtorsion.disc_spring import ClampDesign, paper_table3
from hevtorsion.powertrain import ECVTParams
from texts import MODEL as TWO_INERTIAS, SCENARIO as COMBINED_DRIVE, hand_damper

EXAMPLES = pathlib.Path(__file__).resolve().parents[3] / "examples"


def round_trip(obj, tmp_path=None):
    if tmp_path is None:
        return files.loads(files.dumps(obj))
    path = tmp_path / "x.toml"
    files.save(obj, path)
    return files.load(path)


# --- round trips ------------------------------------------------------------------------------

DAMPERS = [
    dampers.variable(),
    dampers.conventional(4.0),
    ht.Damper.linear(1500.0, 10.0),
    ht.Damper.linear(800.0),
    ht.Damper(ht.Spring([100.0, 400.0], [0.1], [50.0], []),
              hysteresis=[ht.FrictionElement(2.0, play=0.01),
                          ht.FrictionElement(3.0, drive_windows=[(0.05, 0.2)], coast_windows=[])],
              limiter=ht.Limiter(90.0), viscous=0.5),
]


@pytest.mark.parametrize("damper", DAMPERS)
def test_damper_round_trip_is_exact(damper, tmp_path):
    assert round_trip(damper, tmp_path) == damper


def test_disc_spring_round_trips_are_exact(tmp_path):
    t3 = paper_table3()
    flats = ht.DiscSpring(De=0.04, Di=0.0204, t=0.00225, h0=0.0009, t_reduced=0.0021, E=2.0e11, nu=0.29)
    for obj in (flats, t3.first_pair, (t3.first_pair, t3.second_pair), (flats,)):
        assert round_trip(obj, tmp_path) == obj


def test_scenario_round_trip_is_exact(tmp_path):
    case = files.ScenarioFile(
        "engine_start", dampers.variable(h2=8.0),
        {"t_end": 1.5, "drag_speed": ht.rpm(900), "params": ECVTParams(mass=2500.0),
         "engine": ht.Engine.diesel_2p3(load=0.1)},
        {"rtol": 1e-5, "sample_rate": 2000.0, "max_steps": 10_000})
    assert round_trip(case, tmp_path) == case
    assert round_trip(files.ScenarioFile("combined_drive")) == files.ScenarioFile("combined_drive")


def every_source_model() -> files.ModelFile:
    m = (ht.Model().inertia("engine", 0.2).inertia("carrier", 0.05).inertia("s1", 0.03)
         .inertia("ring", 0.04).junction("idler").inertia("out", 1.0).inertia("body", 300.0))
    m.damper("engine", "carrier", dampers.variable(), name="cd")
    m.planetary(sun="s1", carrier="carrier", ring="ring", ratio=2.5)
    m.gear("ring", "idler", ratio=-1.0)
    m.shaft("idler", "out", stiffness=2e4, damping=20.0, name="halfshaft")
    m.shaft("out", "body", stiffness=1e5)
    m.clutch("out", "ground", capacity=500.0, kinetic=450.0)
    m.torque("engine", ht.Engine.diesel_2p3())
    m.torque("engine", ht.HarmonicEngine(speeds=(50.0, 150.0), mean=(10.0, 20.0), orders=(2.0,),
                                         amplitudes=((5.0, 8.0),), phases=(0.3,)))
    m.torque("s1", ht.Motor(250.0, 75e3, ht.SpeedControl(t=(0.0, 1.0), target=(0.0, 90.0), kp=2.0, ki=10.0,
                                                         enable_t=(0.0, 1.0), enable=(1.0, 0.0)),
                            ripple=((6.0, 1.5, 0.2),)), sensor="carrier")
    m.torque("ring", ht.Motor(200.0, 50e3, ht.TorqueCommand(t=(0.0, 0.5), torque=(0.0, 20.0))))
    m.torque("body", ht.RoadLoad(mass=3000.0, wheel_radius=0.33, rolling_resistance=0.012, drag_area=3.2))
    m.torque("carrier", ht.Constant(1.5))
    m.torque("carrier", ht.Table((0.0, 0.1, 0.2), (0.0, 3.0, -1.0)))
    m.torque("out", ht.Harmonic(0.5, [2.0], [30.0], [0.1]))
    m.torque("out", ht.Servo((0.0, 1.0), (0.0, 0.2), stiffness=10.0, damping=0.5))
    return files.ModelFile(m, dict(t_end=0.05, sample_rate=2000.0, rtol=1e-7, atol=1e-10, max_step=0.01,
                                   max_steps=50_000,
                                   initial={"engine": (0.1, 80.0), "carrier": (0.0, 80.0)}))


def test_model_round_trip_is_exact_and_simulates_the_same(tmp_path):
    case = every_source_model()
    back = round_trip(case, tmp_path)
    assert back == case and back.model.spec() == case.model.spec()
    kinds = {s["kind"] for s in back.model.spec()["sources"]}
    assert kinds == set(files.model.SOURCES)          # every kind Python offers was written
    a, b = case.run(), back.run()
    for name, column in a.columns().items():
        np.testing.assert_array_equal(b.columns()[name], column, err_msg=name)


def test_scenario_model_round_trips_through_a_model_file():
    s = scenarios.combined_drive(dampers.variable(), t_end=0.2, window=0.1)
    case = files.ModelFile(s.model, dict(t_end=0.2, sample_rate=1000.0, initial=s.initial))
    assert round_trip(case) == case


def test_the_output_groups_of_a_file_are_recorded_and_round_trip(tmp_path):
    def with_outputs(groups: str) -> str:
        return TWO_INERTIAS.replace("sample_rate_Hz = 5000\n", f"sample_rate_Hz = 5000\noutputs = {groups}\n")

    case = files.loads(with_outputs('["speed", "dampers"]'))
    assert case.simulate["outputs"] == ["speed", "dampers"] and round_trip(case, tmp_path) == case
    res = case.run()
    assert res.outputs == ("speed", "dampers")
    full = case.run(outputs=ht.OUTPUTS)                  # an argument replaces the file's groups
    assert full.outputs == ht.OUTPUTS
    np.testing.assert_array_equal(res.speed("gearbox"), full.speed("gearbox"))
    sc = files.loads(COMBINED_DRIVE + 'outputs = ["speed"]\n')
    assert sc.run().outputs == ("speed",)
    with pytest.raises(ht.ModelError, match=r"simulate.outputs\[1\] must be a non-empty string"):
        files.loads(with_outputs('["speed", 3]'))
    with pytest.raises(ht.ModelError, match='"sped" is not an output group'):
        files.loads(with_outputs('["sped"]')).run()


# --- units --------------------------------------------------------------------------------------

def test_hand_units_give_the_same_floats_as_the_unit_helpers():
    text = """
[model]
nodes = [{name = "a", inertia_kgm2 = 0.2}, {name = "b", inertia_kgm2 = 0.1}]
""" + hand_damper("a", "b", "10.0") + """[simulate]
t_end_s = 0.1
[initial]
a = {angle_deg = 2.0, speed_rpm = 1500}
"""
    case = files.loads(text)
    d = ht.Damper(ht.Spring([3.0 / ht.deg(1.0), 14.0 / ht.deg(1.0)], [ht.deg(7.0)], [200.0], []),
                  hysteresis=[ht.FrictionElement(5.0, coast_windows=[(ht.deg(1.5), ht.deg(10.0))],
                                                 play=ht.deg(0.5))])
    expected = ht.Model().inertia("a", 0.2).inertia("b", 0.1).damper("a", "b", d)
    assert case == files.ModelFile(expected, dict(t_end=0.1, initial={"a": (ht.deg(2.0), ht.rpm(1500))}))


def test_disc_spring_in_mm_and_GPa():
    s = files.loads("[disc_spring]\nDe_mm = 40\nDi_mm = 20.4\nt_mm = 2.25\nh0_mm = 0.9\nE_GPa = 206\n")
    assert s == ht.DiscSpring(De=40 * 1e-3, Di=20.4 * 1e-3, t=2.25 * 1e-3, h0=0.9 * 1e-3, E=206e9)


# --- the examples -------------------------------------------------------------------------------

def test_example_damper_and_disc_springs_are_the_paper_presets():
    assert files.load(EXAMPLES / "variable_damper.toml") == dampers.variable()
    t3 = paper_table3()
    assert files.load(EXAMPLES / "table3_disc_springs.toml") == (t3.first_pair, t3.second_pair)


@pytest.mark.parametrize("name, kind, damper", [
    ("engine_start_conventional", "engine_start", dampers.conventional(7.0)),
    ("engine_start_variable", "engine_start", dampers.variable()),
    ("combined_drive_conventional", "combined_drive", dampers.conventional(1.0)),
    ("combined_drive_variable", "combined_drive", dampers.variable()),
])
def test_example_scenarios_load_and_run(name, kind, damper):
    case = files.load(EXAMPLES / f"{name}.toml")
    assert (case.kind, case.damper) == (kind, damper)
    # the crank is the motors' to give: 0.35 s is the shortest the default start allows
    short = {"t_end": 0.45, "drag_start": 0.05, "drag_time": 0.35, "idle_window": 0.05} \
        if kind == "engine_start" else {"t_end": 0.25, "window": 0.1}
    case = dataclasses.replace(case, arguments={**case.arguments, **short})
    direct = scenarios.__dict__[kind](damper, **short)
    assert case.build().model.spec() == direct.model.spec()
    res = case.run()
    assert res.t[-1] == short["t_end"] and np.isfinite(res.speed("carrier")).all()


def test_every_scenario_argument_is_a_key():
    """All keyword arguments of the scenario functions, written out at their defaults, load
    and build the same model as calling the function: new arguments become keys by themselves."""
    for kind, func in files.scenario.KINDS.items():
        params = files.scenario.parameters(kind)
        defaults = {n: p.default for n, p in params.items() if p.default is not None}
        case = files.ScenarioFile(kind, dampers.variable(), defaults)
        text = files.dumps(case)
        for name in defaults:
            assert f"\n{name} = " in text or f"[scenario.{name}]" in text
        back = files.loads(text)
        assert back == case
        assert back.build().model.spec() == func(dampers.variable()).model.spec()


# --- rejections name the key ----------------------------------------------------------------

DAMPER = """
[damper]
[damper.spring]
drive_rates_Nm_per_rad = [1000.0]
coast_rates_Nm_per_rad = [1000.0]
[[damper.hysteresis]]
hysteresis_Nm = 2.0
[[damper.hysteresis]]
hysteresis_Nm = 3.0
"""
MODEL = """
[model]
nodes = [{name = "a", inertia_kgm2 = 0.2}]
[simulate]
t_end_s = 0.1
"""
SCENARIO = '[scenario]\nkind = "engine_start"\n'
SPRING = "[disc_spring]\nDe_mm = 40\nDi_mm = 20\nt_mm = 2\nh0_mm = 0.9\n"
CLAMP = SPRING + "[disc_spring.clamp]\ndeflection_mm = 0.5\nmu = 0.3\nr_inner_mm = 10\nr_outer_mm = 19\n"


@pytest.mark.parametrize("text, message", [
    (DAMPER + "frobnicate = 1\n", "damper.hysteresis[1].frobnicate is not a known key"),
    (DAMPER.replace("hysteresis_Nm = 3.0", 'hysteresis_Nm = "three"'), "damper.hysteresis[1].hysteresis_Nm must be a real number"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_Nm = true"), "damper.hysteresis[1].hysteresis_Nm must be a real number"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_Nm = -3.0"), "damper.hysteresis[1].hysteresis_Nm must be >= 0"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_Nm = nan"), "damper.hysteresis[1].hysteresis_Nm must be finite"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_lbft = 3.0"), "damper.hysteresis[1].hysteresis_lbft: 'lbft' is not a unit of hysteresis"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "play_mm = 1.0\nhysteresis_Nm = 3.0"), "damper.hysteresis[1].play_mm: 'mm' is not a unit"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_Nm = 3.0\ncoast_windows_deg = [[1.0]]"),
     "damper.hysteresis[1].coast_windows_deg[0] must be a [lo, hi] pair"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_Nm = 3.0\ncoast_windows_deg = [[5.0, 2.0]]"),
     "damper.hysteresis[1]: FrictionElement.coast_windows[0] needs lo < hi"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_Nm = 3.0\ndrive_windows_rad = 0.1"),
     "damper.hysteresis[1].drive_windows_rad must be an array"),
    (DAMPER.replace("drive_rates_Nm_per_rad", "drive_rates_Nm_per_deg = [1.0]\ndrive_rates_Nm_per_rad"),
     "damper.spring: drive_rates is given twice, as drive_rates_Nm_per_rad and drive_rates_Nm_per_deg"),
    (DAMPER.replace("coast_rates_Nm_per_rad = [1000.0]", ""), "damper.spring.coast_rates_Nm_per_rad is missing"),
    (DAMPER.replace("coast_rates_Nm_per_rad = [1000.0]", "coast_rates_Nm_per_rad = [1000.0, 10.0]"),
     "damper.spring: Spring.coast_rates needs one more entry"),
    (DAMPER + "[damper.limiter]\nkinetic_Nm = 50\n", "damper.limiter.static_Nm is missing"),
    (DAMPER + "[damper.limiter]\nstatic_Nm = 0\n", "damper.limiter.static_Nm must be > 0"),
    ('[damper]\npreset = "variable"\nh1_Nm = 5\nh2_Nm = 4\n', "damper: FrictionElement.hysteresis must be >= 0"),
    ('[damper]\npreset = "magic"\n', "damper.preset = 'magic' is not one of 'conventional', 'variable'"),
    ('[damper]\npreset = "conventional"\nh1_Nm = 5\n', "damper.h1_Nm is not a known key"),
    (SCENARIO + "warp = 9\n", "scenario.warp is not a known key here"),
    (SCENARIO + 't_end = "long"\n', "scenario.t_end must be a real number"),
    ('[scenario]\nkind = "launch"\n', "scenario.kind = 'launch' is not one of"),
    (SCENARIO + "[scenario.params]\nmas = 1\n", "scenario.params.mas is not a known key"),
    (SCENARIO + '[scenario.engine]\npreset = "petrol"\n', "scenario.engine.preset = 'petrol'"),
    (SCENARIO + "[scenario.engine]\ncylinders = 4\n", "scenario.engine.bore is missing"),
    (SCENARIO + '[scenario.engine]\npreset = "diesel_2p3"\ncylinders = 4.5\n',
     "scenario.engine.cylinders must be an integer"),
    (SCENARIO + '[scenario.engine]\npreset = "diesel_2p3"\nfiring_order = [1, "3"]\n',
     "scenario.engine.firing_order[1] must be an integer"),
    (SCENARIO + "[scenario.damper]\npreset = \"variable\"\nbelow_grad = 2\n", "scenario.damper.below_grad"),
    (SCENARIO + "[simulate]\nt_end_s = 2.0\n", "simulate.t_end_s is not a known key"),
    (SCENARIO + "[simulate]\nrtol = -1e-6\n", "simulate.rtol must be > 0"),
    (SCENARIO + "[simulate]\nmax_steps = 0\n", "simulate.max_steps must be an integer >= 1"),
    (MODEL.replace("t_end_s = 0.1", ""), "simulate.t_end_s is missing"),
    (MODEL.replace("t_end_s = 0.1", "t_end_ms = 100"), "simulate.t_end_ms: 'ms' is not a unit of t_end"),
    (MODEL.replace("inertia_kgm2 = 0.2", "inertia_kgm2 = -0.2"), "model.nodes[0].inertia_kgm2 must be > 0"),
    (MODEL.replace('name = "a"', "name = 3"), "model.nodes[0].name must be a string"),
    (MODEL + '[[model.shafts]]\na = "a"\nb = "ground"\nstiffness = 5\n', "model.shafts[0].stiffness_Nm_per_rad is missing"),
    (MODEL + '[[model.sources]]\nnode = "a"\nkind = "rocket"\n', "model.sources[0].kind = 'rocket'"),
    (MODEL + '[[model.sources]]\nnode = "a"\nkind = "constant"\ntorque = [1]\n',
     "model.sources[0].torque must be a real number"),
    (MODEL + '[[model.sources]]\nnode = "a"\nkind = "motor"\nmax_torque = 1\nmax_power = 1\n'
     '[model.sources.control]\nt = [0.0]\ntorque = [1.0]\n', "model.sources[0].control.kind is missing"),
    (MODEL + '[[model.sources]]\nnode = "a"\nkind = "motor"\nmax_torque = 1\nmax_power = 1\nripple = [[1, 2]]\n'
     '[model.sources.control]\nkind = "torque"\nt = [0.0]\ntorque = [1.0]\n', "model.sources[0].ripple[0] must have 3 items"),
    (MODEL + '[[model.sources]]\nnode = "a"\nkind = "table"\nt = [0.0, 0.0]\ntorque = [1.0, 2.0]\n',
     "model.sources[0]: Table.t must be strictly increasing"),
    (MODEL + '[[model.dampers]]\ninput = "a"\noutput = "ground"\npreset = "conventional"\nhysteresis_Nm = "x"\n',
     "model.dampers[0].hysteresis_Nm must be a real number"),
    (MODEL + '[initial]\na = {speed_rpm = "fast"}\n', "initial.a.speed_rpm must be a real number"),
    (MODEL + "[initial]\na = 5.0\n", "initial.a must be a table"),
    (MODEL + "[initial]\na = {speed_rps = 1.0}\n", "initial.a.speed_rps: 'rps' is not a unit of speed"),
    (CLAMP + "surfaces = 2.5\n", "disc_spring.clamp.surfaces must be an integer"),
    (CLAMP + 'surfaces = 2\npressure = "even"\n', "disc_spring.clamp.pressure = 'even' is not one of"),
    (CLAMP, "disc_spring.clamp.surfaces is missing"),
    (SPRING.replace("Di_mm = 20", "Di_mm = 50"), "disc_spring: Di must be < De"),
    (SPRING.replace("t_mm = 2", "t_in = 2"), "disc_spring.t_in: 'in' is not a unit of t"),
    (SPRING + "[disc_spring.clamp]\nmu = 0.3\n", "disc_spring.clamp.deflection_m is missing"),
    (SPRING.replace("t_mm = 2", "t_reduced_mm = 1.9"), "disc_spring.t_m is missing"),
    # a unit in a wrong form is named as such, not reported as the quantity missing
    (DAMPER.replace("drive_rates_Nm_per_rad", "drive_rates_Nm_deg"),
     "damper.spring.drive_rates_Nm_deg: 'Nm_deg' is not a unit of drive_rates (angular stiffness); "
     "use drive_rates_Nm_per_rad or drive_rates_Nm_per_deg"),
    (DAMPER.replace("coast_rates_Nm_per_rad", "coast_rates_Nm_rad"), "'Nm_rad' is not a unit of coast_rates"),
    (DAMPER.replace("coast_rates_Nm_per_rad = [1000.0]", ""),
     "damper.spring.coast_rates_Nm_per_rad is missing (an angular stiffness"),
    # node names are checked against the file's nodes, which the message lists
    (MODEL + '[[model.shafts]]\na = "a"\nb = "gearbox"\nstiffness_Nm_per_rad = 5\n',
     "model.shafts[0].b = 'gearbox' is not a node of the model (nodes: a, ground)"),
    (MODEL + '[[model.clutches]]\na = "b"\nb = "a"\ncapacity_Nm = 5\n',
     "model.clutches[0].a = 'b' is not a node of the model (nodes: a, ground)"),
    (MODEL + '[[model.sources]]\nnode = "A"\nkind = "constant"\ntorque = 1\n',
     "model.sources[0].node = 'A' is not a node of the model (nodes: a, ground)"),
    (MODEL + '[[model.dampers]]\ninput = "a"\noutput = "hub"\npreset = "conventional"\n',
     "model.dampers[0].output = 'hub' is not a node of the model"),
    (DAMPER + SCENARIO, "a file holds exactly one of [damper], [disc_spring], [scenario], [model]"),
    ("title = 'x'\n", "this one has none"),
    (DAMPER + "[simulate]\nrtol = 1e-6\n", "simulate is not a known key here"),
    ("[damper\n", "not valid TOML"),
])
def test_rejections_name_the_key(text, message):
    with pytest.raises(ht.ModelError) as e:
        files.loads(text)
    assert message in str(e.value)


# --- former key spellings, read for one release ---------------------------------------------

OLD_PRESETS = [
    ('[damper]\npreset = "conventional"\nH_Nm = 5.0\n', dampers.conventional(hysteresis=5.0)),
    ('[damper]\npreset = "variable"\nH1_Nm = 2.5\nH2_Nm = 8.0\n', dampers.variable(h1=2.5, h2=8.0)),
]


@pytest.mark.parametrize("old, expected", OLD_PRESETS)
def test_former_preset_keys_load_to_the_same_damper(old, expected):
    back = files.loads(old)
    assert back == expected
    renamed = old.replace("H_Nm", "hysteresis_Nm").replace("H1_Nm", "h1_Nm").replace("H2_Nm", "h2_Nm")
    assert files.loads(renamed) == back


def test_former_friction_key_loads_to_the_same_damper_and_saves_renamed():
    old = DAMPER.replace("hysteresis_Nm", "H_Nm")
    back = files.loads(old)
    spring = ht.Spring(drive_rates=(1000.0,), drive_angles=(), coast_rates=(1000.0,), coast_angles=())
    assert back == ht.Damper(spring=spring, hysteresis=(ht.FrictionElement(2.0), ht.FrictionElement(3.0)))
    assert back == files.loads(DAMPER)
    text = files.dumps(back)
    assert "hysteresis_Nm = 2.0" in text and "H_Nm" not in text


def test_former_key_in_a_model_file_loads_to_the_same_spec():
    new = MODEL + '[[model.dampers]]\ninput = "a"\noutput = "ground"\npreset = "conventional"\nhysteresis_Nm = 4.0\n'
    old, new_ = files.loads(new.replace("hysteresis_Nm", "H_Nm")), files.loads(new)
    assert old.model.spec() == new_.model.spec()
    assert old.model.spec()["dampers"][0]["hysteresis"][0]["hysteresis"] == 4.0


@pytest.mark.parametrize("text, message", [
    (DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_Nm = 3.0\nH_Nm = 3.0"),
     "damper.hysteresis[1]: hysteresis is given twice, as hysteresis_Nm and H_Nm"),
    ('[damper]\npreset = "variable"\nh1_Nm = 2.0\nH1_Nm = 2.0\n', "damper: h1 is given twice, as h1_Nm and H1_Nm"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "H_Nm = -3.0"), "damper.hysteresis[1].H_Nm must be >= 0"),
    (DAMPER.replace("hysteresis_Nm = 3.0", "H_deg = 3.0"), "damper.hysteresis[1].H_deg: 'deg' is not a unit of H"),
])
def test_former_keys_are_checked_as_the_new_ones(text, message):
    with pytest.raises(ht.ModelError, match=re.escape(message)):
        files.loads(text)


def test_oversized_arrays_and_files_are_refused(tmp_path):
    n = files.MAX_ITEMS + 1
    text = MODEL + f'[[model.sources]]\nnode = "a"\nkind = "table"\nt = [{", ".join(["0.0"] * n)}]\ntorque = [0.0]\n'
    with pytest.raises(ht.ModelError, match=rf"model.sources\[0\].t has {n} items, more than the limit of {files.MAX_ITEMS}"):
        files.loads(text)
    big = tmp_path / "big.toml"
    big.write_text("#" * (files.MAX_BYTES + 1))
    with pytest.raises(ht.ModelError, match=f"big.toml: the file has {files.MAX_BYTES + 1} bytes"):
        files.load(big)


def test_load_errors_start_with_the_file_name(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(DAMPER.replace("hysteresis_Nm = 3.0", "hysteresis_Nm = -1.0"))
    with pytest.raises(ht.ModelError, match=r"bad.toml: damper.hysteresis\[1\].hysteresis_Nm must be >= 0"):
        files.load(path)
    path.write_text(MODEL + '[[model.gears]]\na = "a"\nb = "b"\nratio = 2\n')
    with pytest.raises(ht.ModelError, match=r"bad.toml: model.gears\[0\].b = 'b' is not a node of the model \(nodes: a, ground\)"):
        files.load(path)


def test_files_are_data_only(tmp_path, monkeypatch):
    """Names in a file are looked up in fixed tables: text that looks like code is only text."""
    monkeypatch.chdir(tmp_path)
    attempts = [
        "[scenario]\nkind = \"__import__('os').system('touch pwned')\"\n",
        "[damper]\npreset = \"__import__('os').system('touch pwned')\"\n",
        MODEL + "[[model.sources]]\nnode = \"a\"\nkind = \"__class__\"\n",
        SCENARIO + "[scenario.engine]\npreset = \"__init__\"\n",
        SCENARIO + "__class__ = 1\n",
    ]
    for text in attempts:
        with pytest.raises(ht.ModelError):
            files.loads(text)
    assert list(tmp_path.iterdir()) == []


def test_dumps_refuses_what_it_cannot_write():
    with pytest.raises(ht.ModelError, match="cannot write"):
        files.dumps(ht.Model())
    with pytest.raises(ht.ModelError, match="cannot be written"):
        files.dumps(files.ScenarioFile("engine_start", arguments={"params": None}))
    stack = ht.disc_spring.DiscStack(paper_table3().first_pair.spring, parallel=2)
    with pytest.raises(ht.ModelError, match="single springs"):
        files.dumps(ClampDesign(stack, 0.0005, 0.3, 0.03, 0.04, 2))


def test_file_objects_check_their_fields():
    with pytest.raises(ht.ModelError, match="no argument 'warp'"):
        files.ScenarioFile("engine_start", arguments={"warp": 9})
    with pytest.raises(ht.ModelError, match="run option 't_end'"):
        files.ScenarioFile("engine_start", simulate={"t_end": 9})
    with pytest.raises(ht.ModelError, match="need t_end"):
        files.ModelFile(ht.Model(), {})
    with pytest.raises(ht.ModelError, match=r"initial\['a'\] must be an \(angle, speed\) pair"):
        files.ModelFile(ht.Model(), {"t_end": 1.0, "initial": {"a": 3.0}})



def test_a_clutch_capacity_ramped_in_time_saves_and_loads_back(tmp_path):
    m = ht.Model().inertia("a", 0.2).inertia("b", 0.3)
    m.clutch("a", "b", capacity=ht.Table([0.0, 0.5], [0.0, 40.0]), kinetic=ht.Table([0.0, 0.5], [0.0, 30.0]))
    m.torque("a", ht.Constant(10.0))
    path = tmp_path / "ramp.toml"
    ht.files.save(ht.files.ModelFile(m, {"t_end": 0.6}), path)
    back = ht.files.load(path)
    assert back.model.spec()["clutches"] == m.spec()["clutches"]
    text = path.read_text()
    assert "t_s" in text and "torque_Nm" in text


def test_a_clutch_capacity_table_with_a_wrong_unit_is_named(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('[model]\nnodes = [{name = "a", inertia_kgm2 = 0.2}, {name = "b", inertia_kgm2 = 0.3}]\n'
                    '[[model.clutches]]\na = "a"\nb = "b"\ncapacity = {t_s = [0.0, 1.0], torque_Nm_deg = [0.0, 5.0]}\n[simulate]\nt_end_s = 1.0\n')
    with pytest.raises(ht.ModelError, match="torque_Nm_deg"):
        ht.files.load(path)


def test_presets_and_scenario_kinds_come_from_one_registry():
    from hevtorsion import study
    from hevtorsion.files import damper as damper_table

    assert set(damper_table.ARGUMENTS) == set(dampers.PRESETS)
    for name, arguments in damper_table.ARGUMENTS.items():
        assert set(arguments) <= set(inspect.signature(dampers.PRESETS[name]).parameters), name
    assert files.scenario.KINDS is scenarios.KINDS and study.CONDITIONS is scenarios.KINDS
