"""TOML text the file and command-line tests share: a damper written out by hand in mixed units,
a short combined-drive scenario and a two-inertia model."""


def hand_damper(input: str, output: str, window_end: str) -> str:
    """A `[[model.dampers]]` table: a two-stage drive spring in N·m/deg with its knee in
    degrees, one coast rate in N·m/rad, and one friction element (H = 5 N·m) with play and a
    coast window from 1.5° to `window_end` (TOML, in degrees)."""
    return f"""[[model.dampers]]
input = "{input}"
output = "{output}"
[model.dampers.spring]
drive_rates_Nm_per_deg = [3.0, 14.0]
drive_angles_deg = [7.0]
coast_rates_Nm_per_rad = [200.0]
[[model.dampers.hysteresis]]
hysteresis_Nm = 5
coast_windows_deg = [[1.5, {window_end}]]
play_deg = 0.5
"""


#: a short combined drive with the variable damper, output at 2 kHz
SCENARIO = """
[scenario]
kind = "combined_drive"
t_end = 0.2
window = 0.1
[scenario.damper]
preset = "variable"
[simulate]
sample_rate_Hz = 2000
"""

#: engine and gearbox through the conventional damper under a harmonic torque, 0.1 s at 5 kHz
MODEL = """
[model]
nodes = [{name = "engine", inertia_kgm2 = 0.2}, {name = "gearbox", inertia_kgm2 = 0.05}]
[[model.dampers]]
name = "cd"
input = "engine"
output = "gearbox"
preset = "conventional"
hysteresis_Nm = 10
[[model.sources]]
node = "engine"
kind = "harmonic"
mean = 50.0
amplitudes = [80.0]
omegas = [314.159]
[simulate]
t_end_s = 0.1
sample_rate_Hz = 5000
[initial]
engine = {speed_rpm = 1500}
gearbox = {speed_rpm = 1500}
"""
