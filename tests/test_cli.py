"""The command line end to end: simulate, discspring and torsion-test through `main([...])`, and
`python -m hevtorsion` in a subprocess."""

import csv
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import hevtorsion as ht
from hevtorsion import cli, files
from hevtorsion.disc_spring import paper_table3
from texts import MODEL, SCENARIO

EXAMPLES = pathlib.Path(__file__).resolve().parent.parent / "examples"

# two stages on the drive side, one and a stop on the coast side, H that changes on the coast side
DAMPER = """
[damper]
[damper.spring]
drive_rates_Nm_per_deg = [2.0, 10.0, 1000.0]
drive_angles_deg = [5.0, 12.0]
coast_rates_Nm_per_deg = [4.0, 1000.0]
coast_angles_deg = [8.0]
[[damper.hysteresis]]
hysteresis_Nm = 6.0
[[damper.hysteresis]]
hysteresis_Nm = 4.0
drive_windows_deg = []
coast_windows_deg = [[3.0, inf]]
[damper.limiter]
static_Nm = 60.0
kinetic_Nm = 50.0
"""


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hevtorsion: ")
    return err


# --- simulate -----------------------------------------------------------------------------------

@pytest.mark.parametrize("text", [SCENARIO, MODEL])
def test_simulate_writes_the_result_of_an_in_process_run(tmp_path, capsys, text):
    path = write(tmp_path, "case.toml", text)
    out = tmp_path / "out"
    assert cli.main(["simulate", str(path), "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    res = files.load(path).run(outputs=ht.OUTPUTS)   # the CLI records every group
    columns = res.columns()
    npz = np.load(out / "result.npz")
    assert list(npz.files) == list(columns)
    for name, col in columns.items():
        np.testing.assert_array_equal(npz[name], col, err_msg=name)   # runs are deterministic
    with open(out / "result.csv") as f:
        header = next(csv.reader(f))
    table = np.loadtxt(out / "result.csv", delimiter=",", skiprows=1)
    assert header == list(columns) and table.shape == (len(res.t), len(columns))
    # the CSV holds 10 significant digits
    np.testing.assert_allclose(table, np.column_stack(list(columns.values())), rtol=1e-9, atol=1e-300)
    with open(out / "events.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t", "element", "before", "after"]
    assert [(float(r[0]), r[1], r[2], r[3]) for r in rows[1:]] == \
        [(e.t, e.element, e.before, e.after) for e in res.events]


def test_simulate_records_the_groups_a_file_names(tmp_path, capsys):
    text = MODEL.replace("sample_rate_Hz = 5000\n", 'sample_rate_Hz = 5000\noutputs = ["speed"]\n')
    path = write(tmp_path, "speeds.toml", text)
    out = tmp_path / "out"
    assert cli.main(["simulate", str(path), "--out", str(out)]) == 0
    summary = capsys.readouterr().out
    assert "energy residual" not in summary and "wrote" in summary
    npz = np.load(out / "result.npz")
    assert list(npz.files) == ["t", "speed[engine]", "speed[gearbox]", "speed[cd.plate]"]   # the limiter's plate too


def test_simulate_plot_and_default_folder(tmp_path, monkeypatch, capsys):
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    write(tmp_path, "drive.toml", MODEL)
    assert cli.main(["simulate", "drive.toml", "--plot"]) == 0
    png = tmp_path / "hevtorsion-drive" / "result.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_simulate_errors_are_one_line(tmp_path, capsys):
    assert cli.main(["simulate", str(EXAMPLES / "variable_damper.toml")]) == 2
    assert "holds a Damper; simulate needs a [model] or [scenario] file" in one_error_line(capsys)
    assert cli.main(["simulate", str(tmp_path / "nowhere.toml")]) == 2
    assert "No such file" in one_error_line(capsys)
    bad = write(tmp_path, "bad.toml", MODEL.replace("hysteresis_Nm = 10", "hysteresis_Nm = -10"))
    assert cli.main(["simulate", str(bad)]) == 2
    assert "bad.toml: model.dampers[0].hysteresis_Nm must be >= 0" in one_error_line(capsys)
    wrong = write(tmp_path, "wrong.toml", MODEL.replace('output = "gearbox"', 'output = "gearbx"'))
    assert cli.main(["simulate", str(wrong), "--out", str(tmp_path / "o")]) == 2
    assert "gearbx" in one_error_line(capsys)


# --- discspring ---------------------------------------------------------------------------------

def numbers_after(label: str, text: str) -> float:
    return float(re.search(re.escape(label) + r"\s*([-+0-9.eE]+)", text).group(1))


def test_discspring_from_flags_against_the_calculator(capsys):
    mm = 1e-3
    assert cli.main(["discspring", "--De", "72", "--Di", "50", "--t", "0.6", "--h0", "0.95",
                     "--deflection", "0.7", "--mu", "0.3", "--r-inner", "30", "--r-outer", "40.04",
                     "--surfaces", "2", "--hysteresis", "3.0"]) == 0
    out = capsys.readouterr().out
    spring = ht.DiscSpring(De=72 * mm, Di=50 * mm, t=0.6 * mm, h0=0.95 * mm)
    for k in ("K1", "K2", "K3", "K4"):
        assert numbers_after(f"{k} =", out) == pytest.approx(getattr(spring, k.lower()), abs=5e-6)
    assert not out.count("warning")
    row = next(line for line in out.splitlines() if line.split() and line.split()[0] == "0.7000")
    f, k, *sigma = map(float, row.split()[1:])
    assert f == pytest.approx(spring.force(0.7 * mm), rel=1e-3)
    assert k == pytest.approx(spring.stiffness(0.7 * mm) * mm, rel=1e-4)
    st = spring.stresses(0.7 * mm)
    assert sigma == pytest.approx([getattr(st, p) / 1e6 for p in ("om", "i", "ii", "iii", "iv")], abs=0.05)
    design = ht.disc_spring.ClampDesign(spring, 0.7 * mm, 0.3, 30 * mm, 40.04 * mm, 2)
    assert numbers_after("surfaces: H =", out) == pytest.approx(design.hysteresis, rel=1e-3)
    # the inverse: the deflection it prints gives back the target H
    s = numbers_after("at s =", out.split("needs a clamp load")[1])
    back = ht.disc_spring.ClampDesign(spring, s * mm, 0.3, 30 * mm, 40.04 * mm, 2).hysteresis
    assert back == pytest.approx(3.0, rel=1e-3)


def test_discspring_warns_outside_the_h0_t_range(capsys):
    assert cli.main(["discspring", "--De", "72", "--Di", "50", "--t", "0.3", "--h0", "0.95"]) == 0
    assert "warning: h0/t = 3.167 is above 2√2" in capsys.readouterr().out


def test_discspring_file_gives_the_paper_table3(capsys):
    assert cli.main(["discspring", str(EXAMPLES / "table3_disc_springs.toml")]) == 0
    out = capsys.readouterr().out
    t3 = paper_table3()
    assert numbers_after("all friction packs together: H =", out) == pytest.approx(t3.H2, rel=1e-3)
    widths = [float(x) for x in re.findall(r"surfaces: H = ([0-9.]+)", out)]
    assert widths == pytest.approx([t3.H1, t3.H2 - t3.H1], rel=1e-3)


def test_discspring_errors_are_one_line(capsys):
    assert cli.main(["discspring"]) == 2
    assert "needs a FILE or --De, --Di, --t, --h0" in one_error_line(capsys)
    assert cli.main(["discspring", str(EXAMPLES / "table3_disc_springs.toml"), "--De", "3"]) == 2
    assert "not both" in one_error_line(capsys)
    assert cli.main(["discspring", "--De", "50", "--Di", "72", "--t", "0.6", "--h0", "0.95"]) == 2
    assert "Di must be < De" in one_error_line(capsys)
    assert cli.main(["discspring", "--De", "72", "--Di", "50", "--t", "0.6", "--h0", "0.95",
                     "--deflection", "0.5"]) == 2
    assert "needs the friction pack too: --mu, --r-inner, --r-outer, --surfaces" in one_error_line(capsys)


# --- torsion-test -------------------------------------------------------------------------------

def test_torsion_test_reads_the_damper_back(tmp_path, capsys):
    path = write(tmp_path, "d.toml", DAMPER)
    assert cli.main(["torsion-test", str(path), "--cycles", "1", "--at", "6", "--at", "-6",
                     "--at", "-1"]) == 0
    out = capsys.readouterr().out
    widths = dict(map(float, line.split()) for line in out.splitlines()
                  if re.fullmatch(r"\s*-?[0-9.]+\s+[0-9.]+", line))
    # 6 N m everywhere, plus 4 N m on the coast side beyond 3 deg
    assert widths == pytest.approx({6.0: 6.0, -6.0: 10.0, -1.0: 6.0}, rel=2e-3)
    stages = [line.split() for line in out.splitlines() if line.split()[:1] in (["drive"], ["coast"])]
    # drive to the 12 deg breakpoint is out of reach: the default amplitude stops at the coast stop (8 deg)
    assert [(s[0], float(s[3]), float(s[4])) for s in stages] == \
        [("drive", pytest.approx(2.0, rel=1e-3), 2.0), ("drive", pytest.approx(10.0, rel=1e-3), 10.0),
         ("coast", pytest.approx(4.0, rel=1e-3), 4.0)]
    assert "turned ±8°" in out
    drive = numbers_after("broke away at drive", out)
    coast = numbers_after("coast", out.split("broke away at drive")[1])
    # the quasi-static bench reads the static capacity itself, and the sliding torque after it
    assert drive == 60.0 and coast == -60.0
    assert numbers_after("slid at", out) == 50.0


def test_bench_stiffness_and_breakaway_directly():
    d = files.loads(DAMPER)
    bench = ht.torsion_test(d, amplitude=ht.deg(7.0), cycles=1)
    assert bench.stiffness(ht.deg(1.0), ht.deg(4.0)) == pytest.approx(2.0 / ht.deg(1.0), rel=1e-4)
    assert bench.stiffness(-ht.deg(4.0), -ht.deg(1.0)) == pytest.approx(4.0 / ht.deg(1.0), rel=1e-4)
    assert bench.limiter_breakaway() == (None, None)         # 7 deg never reaches 60 N m
    with pytest.raises(ht.ModelError, match="outside the swept range"):
        bench.stiffness(0.0, ht.deg(8.0))


def test_torsion_test_errors_are_one_line(tmp_path, capsys):
    assert cli.main(["torsion-test", str(EXAMPLES / "engine_start_variable.toml")]) == 2
    assert "holds a ScenarioFile; torsion-test needs a [damper] file" in one_error_line(capsys)
    path = write(tmp_path, "lin.toml", files.dumps(ht.Damper.linear(1000.0, 5.0)))
    assert cli.main(["torsion-test", str(path)]) == 2
    assert "give --amplitude" in one_error_line(capsys)


# --- help and python -m -------------------------------------------------------------------------

@pytest.mark.parametrize("command", ["simulate", "discspring", "torsion-test", "bench", "study"])
def test_help_on_each_subcommand(command, capsys):
    with pytest.raises(SystemExit) as e:
        cli.main([command, "--help"])
    assert e.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: hevtorsion {command}")


def test_python_m_hevtorsion(tmp_path):
    env = dict(os.environ)
    package = pathlib.Path(ht.__file__).resolve().parent.parent
    env["PYTHONPATH"] = os.pathsep.join([str(package), env.get("PYTHONPATH", "")])
    run = subprocess.run([sys.executable, "-m", "hevtorsion", "discspring",
                          str(EXAMPLES / "table3_disc_springs.toml")],
                         capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    assert numbers_after("all friction packs together: H =", run.stdout) == \
        pytest.approx(paper_table3().H2, rel=1e-3)
    bad = subprocess.run([sys.executable, "-m", "hevtorsion", "simulate", "nowhere.toml"],
                         capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_example_script_runs(tmp_path):
    env = dict(os.environ)
    package = pathlib.Path(ht.__file__).resolve().parent.parent
    env["PYTHONPATH"] = os.pathsep.join([str(package), env.get("PYTHONPATH", "")])
    run = subprocess.run([sys.executable, str(EXAMPLES / "compare_dampers.py")], capture_output=True,
                         text=True, env=env, cwd=tmp_path, timeout=300)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert [line.split()[0] for line in lines] == ["engine_start_conventional", "engine_start_variable"]
    for line in lines:
        assert numbers_after("acceleration", line) > 0.0


def test_sweep_runs_a_grid_file_and_resumes(tmp_path, capsys):
    grid = tmp_path / "grid.toml"
    grid.write_text('scenario = "combined_drive"\ndamper = "conventional"\n'
                    "[fixed]\nt_end = 0.6\nwindow = 0.3\n[grid]\nhysteresis = [1.0, 13.0]\n")
    out = tmp_path / "results.parquet"
    assert cli.main(["sweep", str(grid), "--out", str(out), "--quiet"]) == 0
    first = capsys.readouterr()
    rows = first.out.strip().splitlines()
    assert rows[0].startswith("hysteresis,") and len(rows) == 3
    assert "2 cases, 2 run now, 0 failed" in first.err
    assert cli.main(["sweep", str(grid), "--out", str(out), "--quiet"]) == 0
    again = capsys.readouterr()
    assert again.out == first.out and "2 cases, 0 run now" in again.err
    # the grid's metric equals a single run of the same case
    sc = ht.scenarios.combined_drive(damper=ht.dampers.conventional(13.0), t_end=0.6, window=0.3)
    pp = ht.metrics.evaluate(sc, sc.run())["steady"]["carrier.accel"].pp
    assert float(rows[2].split(",")[1]) == pytest.approx(pp, rel=1e-5)


def test_sweep_names_a_bad_key(tmp_path, capsys):
    grid = tmp_path / "grid.toml"
    grid.write_text('scenario = "combined_drive"\nspeed = 3\n[grid]\nhysteresis = [1.0]\n')
    assert cli.main(["sweep", str(grid)]) == 2
    assert "'speed'" in capsys.readouterr().err
