"""Property tests of the TOML files (docs/files.md): random valid files of every kind
load back equal; every mutation of a valid file (an unknown key, a wrong type, a wrong unit,
an oversized array or file, deep nesting, broken syntax) is an ht.ModelError naming where it
is; strings that look like code stay plain names; random bytes and text give nothing but
ht.ModelError. The number of examples follows the Hypothesis profile (tests/conftest.py).

A mutation is made on the parsed document (plain dicts and lists), which is written back
with tomli_w, so every test goes through TOML text and `files.loads`.
"""

from __future__ import annotations

import builtins
import contextlib
import copy
import collections.abc
import dataclasses
import datetime
import importlib
import math
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import tomllib
import types
import typing
from unittest import mock

import pytest
import tomli_w
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import hevtorsion as ht
from hevtorsion import files
from hevtorsion.disc_spring import PRESSURE_MODELS, ClampDesign
from hevtorsion.files._units import ANGLE, DAMPING, FREQUENCY, INERTIA, LENGTH, MODULUS, RATE, SPEED, TIME, TORQUE
from hevtorsion.machines import Engine, HarmonicEngine, Motor, RoadLoad
from hevtorsion.powertrain import ECVTParams
from texts import hand_damper
from strategies import build, dampers, log_floats, models, node_names

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
QUANTITIES = (ANGLE, RATE, SPEED, TORQUE, INERTIA, DAMPING, TIME, FREQUENCY, LENGTH, MODULUS)
#: unit suffix -> its quantity; the longest suffix wins when reading a key (Nm_per_rad, not rad)
UNIT_OF = {u: q for q in QUANTITIES for u in q.units}
#: a few of the slow examples (a 100 001-item array or a 16 MiB file each) per run of the profile
FEW = max(3, settings.default.max_examples // 10)
#: many cheap examples for the raw fuzz
MANY = 10 * settings.default.max_examples

FINITE = st.floats(allow_nan=False, allow_infinity=False)
POSITIVE = st.floats(min_value=0.0, exclude_min=True, allow_infinity=False)
#: TOML integers are 64-bit
INT64 = st.integers(1, 2**63 - 1)


# --- valid objects of every kind ----------------------------------------------------------------

def _hint_choices(hint) -> list:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return [a for a in typing.get_args(hint) if a is not type(None)]
    return [hint]


def values_of(hint) -> st.SearchStrategy:
    """Any value the type-checked dataclasses (machines, E-CVT parameters) accept for `hint`:
    their ranges are the core's business, so any finite float or 64-bit count is valid here."""
    choices = _hint_choices(hint)
    if len(choices) > 1:
        return st.one_of(*(values_of(c) for c in choices))
    hint = choices[0]
    if hint is float:
        return FINITE
    if hint is int:
        return INT64
    if hint is str:
        return st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", max_size=8)
    if typing.get_origin(hint) is collections.abc.Sequence:  # held as a tuple
        return st.lists(values_of(typing.get_args(hint)[0]), max_size=4).map(tuple)
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return st.lists(values_of(args[0]), max_size=4).map(tuple)
        return st.tuples(*(values_of(a) for a in args))
    assert dataclasses.is_dataclass(hint), hint
    return instances(hint)


@st.composite
def instances(draw, cls):
    """An instance of dataclass `cls`: every required field, and each optional one or not."""
    hints = typing.get_type_hints(cls)
    values = {}
    for f in dataclasses.fields(cls):
        optional = f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
        if not optional or draw(st.booleans()):
            values[f.name] = draw(values_of(hints[f.name]))
    return cls(**values)


@st.composite
def disc_springs(draw) -> ht.DiscSpring:
    De = draw(st.floats(0.02, 0.3))
    t = draw(st.floats(2e-4, 0.01))
    reduced = draw(st.one_of(st.none(), st.floats(0.85, 1.0).map(lambda f: f * t)))
    return ht.DiscSpring(De=De, Di=De / draw(st.floats(1.2, 3.5)), t=t, h0=t * draw(st.floats(0.1, 3.5)),
                         E=draw(st.floats(1e11, 2.2e11)), nu=draw(st.floats(0.2, 0.4)), t_reduced=reduced)


@st.composite
def clamps(draw) -> ClampDesign:
    spring = draw(disc_springs())
    r_outer = draw(st.floats(0.01, 0.1))
    return ClampDesign(spring, deflection=draw(st.floats(0.0, 1.0)) * spring.s_flat, mu=draw(log_floats(-2, 0)),
                       r_inner=r_outer * draw(st.floats(0.0, 0.95)), r_outer=r_outer,
                       surfaces=draw(st.integers(1, 8)), pressure=draw(st.sampled_from(PRESSURE_MODELS)))


springs_or_clamps = st.one_of(disc_springs(), clamps())
disc_spring_files = st.one_of(springs_or_clamps, st.lists(springs_or_clamps, min_size=1, max_size=3).map(tuple))

RUN_OPTIONS = dict(sample_rate=POSITIVE, rtol=POSITIVE, atol=POSITIVE, max_step=POSITIVE, max_steps=INT64,
                   outputs=st.lists(st.sampled_from(ht.OUTPUTS), unique=True))


@st.composite
def options(draw, names) -> dict:
    return {n: draw(RUN_OPTIONS[n]) for n in names if draw(st.booleans())}


@st.composite
def scenario_files(draw) -> files.ScenarioFile:
    kind = draw(st.sampled_from(sorted(files.scenario.KINDS)))
    hints = typing.get_type_hints(files.scenario.KINDS[kind])
    arguments = {name: draw(values_of(hints[name]), label=name)
                 for name in files.scenario.parameters(kind) if draw(st.booleans())}
    return files.ScenarioFile(kind, draw(st.one_of(st.none(), dampers())), arguments,
                              draw(options(files.scenario.RUN_OPTIONS)))


@st.composite
def model_files(draw) -> files.ModelFile:
    recipe = draw(models())
    m = build(recipe)
    nodes = node_names(recipe)
    # the machines, which strategies.models does not draw
    for _ in range(draw(st.integers(0, 2))):
        source = draw(st.one_of(instances(Engine), instances(HarmonicEngine), instances(Motor), instances(RoadLoad)))
        try:      # field values drawn at random: the builder refuses those the core cannot run
            m.torque(draw(st.sampled_from(nodes)), source, sensor=draw(st.one_of(st.none(), st.sampled_from(nodes))))
        except ht.ModelError:
            pass
    simulate = {"t_end": draw(POSITIVE), **draw(options(("sample_rate", "rtol", "atol", "max_step", "max_steps", "outputs")))}
    if draw(st.booleans()):
        simulate["initial"] = {n: (draw(FINITE), draw(FINITE))
                               for n in draw(st.lists(st.sampled_from(nodes), unique=True))}
    return files.ModelFile(m, simulate)


# --- documents: parsed files to mutate --------------------------------------------------------

#: hand-written files with what saved files never have: presets, degrees, r/min, mm, GPa, comments
HAND = [
    (EXAMPLES / name).read_text(encoding="utf-8") for name in sorted(os.listdir(EXAMPLES)) if name.endswith(".toml")
] + [
    '[damper]\npreset = "conventional"\nhysteresis_Nm = 5.0\n',
    '[damper]\npreset = "variable"\nh1_Nm = 2.0\nbelow_deg = 1.0\nabove_rad = 0.2\n',
    """# a model with every kind of hand-written unit
[model]
nodes = [
    { name = "engine", inertia_kgm2 = 0.2 },
    { name = "hub" },
    { name = "out", inertia_kgm2 = 1.5 },
]

[[model.dampers]]
name = "cd"
input = "engine"
output = "hub"
preset = "variable"
above_deg = 9.0

""" + hand_damper("hub", "out", "inf") + """[model.dampers.limiter]
static_Nm = 300.0

[[model.shafts]]
a = "out"
b = "ground"
stiffness_Nm_per_deg = 40.0

[[model.sources]]
node = "engine"
kind = "engine"
preset = "diesel_2p3"
load = 0.2
[model.sources.governor]
target_speed = 80.0
kp = 0.01
ki = 0.02

[[model.sources]]
node = "hub"
sensor = "engine"
kind = "motor"
max_torque = 250.0
max_power = 7.5e4
[model.sources.control]
kind = "speed"
t = [0.0, 1.0]
target = [0.0, 80.0]
kp = 2.0
ki = 10.0

[simulate]
t_end_s = 0.1
sample_rate_Hz = 1000
max_step_s = 1e-3

[initial]
engine = { angle_deg = 2.0, speed_rpm = 1500 }
"""
]


def parsed(obj) -> dict:
    return tomllib.loads(files.dumps(obj))


documents = st.one_of(
    st.sampled_from(HAND).map(tomllib.loads),
    dampers().map(parsed), disc_spring_files.map(parsed), scenario_files().map(parsed), model_files().map(parsed))


def sites(doc, path=()):
    """(path, parent, key) of every value below `doc`, parents before children."""
    for key, value in (doc.items() if isinstance(doc, dict) else enumerate(doc)):
        yield path + (key,), doc, key
        if isinstance(value, (dict, list)):
            yield from sites(value, path + (key,))


def tables(doc):
    """(path, table) of every table in `doc`, the document itself first."""
    yield (), doc
    for path, parent, key in sites(doc):
        if isinstance(parent[key], dict):
            yield path, parent[key]


def key_path(path) -> str:
    """A path as the library's messages write it: `damper.hysteresis[1].hysteresis_Nm`."""
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else k)
    return out


def refused(text: str) -> str:
    """The message of the ModelError that loading `text` raises."""
    with pytest.raises(ht.ModelError) as info:
        files.loads(text)
    return str(info.value)


# --- (a) valid files load back equal ------------------------------------------------------------

@given(obj=st.one_of(dampers(), disc_spring_files, scenario_files(), model_files()))
def test_a_saved_object_of_every_kind_loads_back_equal(obj):
    back = files.loads(files.dumps(obj))
    assert type(back) is type(obj) and back == obj


@given(text=st.sampled_from(HAND))
def test_a_hand_written_file_loads_and_its_saved_form_loads_back_equal(text):
    obj = files.loads(text)
    assert files.loads(files.dumps(obj)) == obj


# --- (b) mutations are ModelErrors naming the key -----------------------------------------------

UNKNOWN_KEYS = st.from_regex(r"x[a-z0-9_]{0,10}", fullmatch=True)
ANY_VALUE = st.sampled_from([1.0, 3, "text", True, [1.0], {"a": 1.0}, {}])


@given(doc=documents, data=st.data())
def test_an_unknown_key_in_any_table_is_refused_naming_it(doc, data):
    path, table = data.draw(st.sampled_from(list(tables(doc))), label="table")
    key = data.draw(UNKNOWN_KEYS.filter(lambda k: k not in table), label="key")
    table[key] = data.draw(ANY_VALUE, label="value")
    assert key_path(path + (key,)) in refused(tomli_w.dumps(doc))


HUGE = 10**400
DATES = [datetime.datetime(1979, 5, 27, 7, 32, tzinfo=datetime.timezone.utc), datetime.date(1979, 5, 27),
         datetime.time(7, 32)]
WRONG = {
    "string": ["text", "1.0"], "bool": [True, False], "array": [[1.0, 2.0], []], "table": [{"a": 1.0}, {}],
    "date": DATES, "huge": [HUGE, -HUGE], "nan": [math.nan], "inf": [math.inf, -math.inf],
}


def wrong_for(value, path) -> list:
    """Replacements of another type than `value` that no key of its type accepts."""
    if isinstance(value, str):
        kinds = ["bool", "array", "table", "date", "huge"]
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        # infinity is a valid upper end of a friction window (docs/files.md)
        kinds = ["string", "bool", "array", "table", "date", "huge", "nan"]
        if not any("windows" in str(k) for k in path):
            kinds.append("inf")
    elif isinstance(value, list):
        kinds = ["string", "bool", "table", "date", "huge", "nan"]
    else:
        kinds = ["string", "bool", "array", "date", "huge", "nan"]
    return [v for k in kinds for v in WRONG[k]]


@given(doc=documents, data=st.data())
def test_a_value_of_a_wrong_type_is_refused_naming_its_key(doc, data):
    path, parent, key = data.draw(st.sampled_from(list(sites(doc))), label="site")
    parent[key] = data.draw(st.sampled_from(wrong_for(parent[key], path)), label="replacement")
    assert key_path(path) in refused(tomli_w.dumps(doc))


def typed(path) -> bool:
    """Whether a key is a Python field or argument, in SI without a suffix (docs/files.md)."""
    return (path[0] == "scenario" and path[1:2] != ("damper",)) or path[:2] == ("model", "sources")


def split_unit(key: str) -> tuple[str, str] | None:
    """(stem, unit) of a unit-suffixed key, by its longest unit suffix."""
    found = [u for u in UNIT_OF if key.endswith("_" + u) and len(key) > len(u) + 1]
    if not found:
        return None
    unit = max(found, key=len)
    return key[: -len(unit) - 1], unit


@given(doc=documents, data=st.data())
def test_a_wrong_or_unknown_unit_is_refused_naming_the_key(doc, data):
    keyed = [(path, parent, key) for path, parent, key in sites(doc)
             if isinstance(key, str) and split_unit(key) and not typed(path)]
    assume(keyed)
    path, parent, key = data.draw(st.sampled_from(keyed), label="key")
    stem, unit = split_unit(key)
    own = UNIT_OF[unit].units
    # a unit of another quantity, or a name that is no unit; an unknown unit with "_" before
    # a real unit's name (Nm_per_s) would read as another quantity, so none is drawn
    other = st.sampled_from(sorted(u for u in UNIT_OF if u not in own))
    unknown = st.from_regex(r"[A-Za-z][A-Za-z0-9]{0,7}", fullmatch=True).filter(lambda u: u not in UNIT_OF)
    wrong = data.draw(st.one_of(other, unknown), label="unit")
    parent[f"{stem}_{wrong}"] = parent.pop(key)
    message = refused(tomli_w.dumps(doc))
    assert key_path(path[:-1] + (f"{stem}_{wrong}",)) in message
    assert f"is not a unit of {stem} " in message


PLACEHOLDER = "PLACEHOLDER_3f9c"


def with_placeholder(doc, path_parent_key, text: str) -> str:
    """The document's TOML with the value at a site written as `text`."""
    _, parent, key = path_parent_key
    parent[key] = PLACEHOLDER
    out = tomli_w.dumps(doc)
    assert out.count(f'"{PLACEHOLDER}"') == 1
    return out.replace(f'"{PLACEHOLDER}"', text)


@settings(max_examples=FEW)
@given(doc=documents, data=st.data(), extra=st.integers(1, 3))
def test_an_array_beyond_the_limit_is_refused_naming_it(doc, data, extra):
    arrays = [s for s in sites(doc) if isinstance(s[1][s[2]], list)]
    assume(arrays)
    site = data.draw(st.sampled_from(arrays), label="array")
    n = files.MAX_ITEMS + extra
    # the size is checked before the items, so any items do
    message = refused(with_placeholder(doc, site, "[" + "0," * n + "]"))
    assert key_path(site[0]) in message
    assert re.search(rf"{re.escape(key_path(site[0]))} (has {n} items|must)", message), message


@settings(max_examples=FEW)
@given(doc=documents, pad=st.sampled_from(["x", "é", "€", "😀"]), over=st.integers(-3, 3))
def test_a_file_beyond_the_size_limit_is_refused_with_its_size(doc, pad, over):
    text = tomli_w.dumps(doc) + "#"
    width = len(pad.encode("utf-8"))
    room = files.MAX_BYTES + over - len(text.encode("utf-8")) - 1
    text += pad * (room // width) + "x" * (room % width) + "\n"
    size = len(text.encode("utf-8"))
    assert size == files.MAX_BYTES + over
    if size <= files.MAX_BYTES:
        assert files.loads(text) == files.loads(tomli_w.dumps(doc))
    else:
        assert refused(text) == f"the file has {size} bytes, more than the limit of {files.MAX_BYTES}"


@given(doc=documents, data=st.data(), depth=st.integers(1, 3000),
       how=st.sampled_from(["arrays", "inline tables", "dotted key"]))
def test_deep_nesting_is_refused(doc, data, depth, how):
    path, table = data.draw(st.sampled_from(list(tables(doc))), label="table")
    key = data.draw(UNKNOWN_KEYS.filter(lambda k: k not in table), label="key")
    table[key] = PLACEHOLDER
    text = tomli_w.dumps(doc)
    if how == "arrays":
        text = text.replace(f'"{PLACEHOLDER}"', "[" * depth + "]" * depth)
    elif how == "inline tables":
        text = text.replace(f'"{PLACEHOLDER}"', "{a = " * depth + "1" + "}" * depth)
    else:
        text = text.replace(f'{key} = "{PLACEHOLDER}"', key + ".a" * depth + " = 1")
    message = refused(text)
    # what parses names the key; nesting beyond the parser's depth is refused as such
    if depth <= 100 or how == "dotted key":
        assert key_path(path + (key,)) in message
    else:
        assert key_path(path + (key,)) in message or "nested too deeply" in message, message


def statement_lines(lines: list[str]) -> list[int]:
    """Indices of lines where a statement may start (not inside a multi-line array)."""
    return [i for i, line in enumerate(lines) if re.match(r"[A-Za-z0-9_\"'\[#]", line)] + [len(lines)]


BROKEN = ["[unterminated", "dangling =", 's = "open', "= 1", "a b = 1", "[[x]"]


@given(doc=documents, data=st.data())
def test_broken_syntax_is_refused_naming_the_line(doc, data):
    lines = tomli_w.dumps(doc).splitlines()
    single = [i for i in statement_lines(lines)[:-1]
              if re.match(r"[A-Za-z0-9_\"]\S* = .*[^\[{]$", lines[i])]
    if single and data.draw(st.booleans(), label="a key given twice"):
        i = data.draw(st.sampled_from(single), label="line")
        lines.insert(i + 1, lines[i])
        line = i + 2
    else:
        i = data.draw(st.sampled_from(statement_lines(lines)), label="line")
        lines.insert(i, data.draw(st.sampled_from(BROKEN), label="break"))
        line = i + 1
    message = refused("\n".join(lines) + "\n")
    assert message.startswith("not valid TOML") and f"at line {line}," in message, message


# --- (c) files are data only ------------------------------------------------------------------

PWNED = pathlib.Path(tempfile.gettempdir()) / f"hevtorsion-pwned-{os.getpid()}"
HOSTILE = [
    f"__import__('os').system('touch {PWNED}')",
    f"os.system('touch {PWNED}')",
    "eval(\"__import__('this')\")",
    "exec('import this')",
    "__import__('this')",
    "this",
    "hevtorsion._core",
    "hevtorsion.files:loads",
    f"subprocess.run(['touch', '{PWNED}'])",
    "().__class__.__base__.__subclasses__()",
    "__class__",
    "__init__",
    "diesel_2p3.__globals__",
    "{0.__class__}",
]
#: modules a file could only bring in by being imported or executed
NEVER_IMPORTED = ("this",)


@contextlib.contextmanager
def watched():
    """Record every import, eval, exec and compile; fail on any process started."""
    calls = []

    def spy(name, original):
        def call(*args, **kwargs):
            calls.append((name, args[0] if args else kwargs.get("name", kwargs.get("source"))))
            return original(*args, **kwargs)
        return call

    def forbidden(*args, **kwargs):
        raise AssertionError(f"loading a file started a process: {args!r}")

    with contextlib.ExitStack() as stack:
        for target in ("__import__", "eval", "exec", "compile"):
            stack.enter_context(mock.patch.object(builtins, target, spy(target, getattr(builtins, target))))
        stack.enter_context(mock.patch.object(importlib, "import_module", spy("import_module", importlib.import_module)))
        for module, name in ((os, "system"), (os, "popen"), (os, "execv"), (subprocess, "Popen")):
            stack.enter_context(mock.patch.object(module, name, forbidden))
        yield calls


def test_the_watch_sees_imports_and_code_run():
    with watched() as calls:
        eval("__import__('this')")
        exec("pass")
    assert ("eval", "__import__('this')") in calls and ("__import__", "this") in calls and ("exec", "pass") in calls
    assert "this" in sys.modules
    del sys.modules["this"]


def strings(value) -> list[str]:
    if isinstance(value, str):
        return [value]
    if isinstance(value, dict):
        return [s for k, v in value.items() for s in (k, *strings(v))]
    if isinstance(value, list):
        return [s for v in value for s in strings(v)]
    return []


@given(doc=documents, data=st.data(), hostile=st.sampled_from(HOSTILE))
def test_text_that_looks_like_code_is_never_run_or_imported(doc, data, hostile):
    string_sites = [s for s in sites(doc) if isinstance(s[1][s[2]], str)]
    if string_sites and data.draw(st.booleans(), label="as a value"):
        _, parent, key = data.draw(st.sampled_from(string_sites), label="string")
        parent[key] = hostile
    else:
        _, table = data.draw(st.sampled_from(list(tables(doc))), label="table")
        assume(hostile not in table)
        table[hostile] = data.draw(ANY_VALUE, label="value")
    text = tomli_w.dumps(doc)
    assert not any(m in sys.modules for m in NEVER_IMPORTED)
    with watched() as calls:
        try:
            obj = files.loads(text)
        except ht.ModelError:
            obj = None
    reached = [(what, arg) for what, arg in calls if isinstance(arg, str) and hostile in arg]
    assert not reached, reached
    assert not any(m in sys.modules for m in NEVER_IMPORTED)
    assert not PWNED.exists()
    if obj is not None:                 # taken as a name: it is written back as the same text
        assert hostile in strings(parsed(obj))


# --- fuzz: raw bytes and text -----------------------------------------------------------------

def loads_or_model_error(text: str) -> None:
    """Loading gives an object that saves and loads back equal, or a ModelError."""
    try:
        obj = files.loads(text)
    except ht.ModelError:
        return
    assert files.loads(files.dumps(obj)) == obj


@pytest.fixture(scope="module")
def fuzz_file(tmp_path_factory) -> pathlib.Path:
    return tmp_path_factory.mktemp("fuzz") / "fuzz.toml"


@settings(max_examples=MANY)
@given(raw=st.binary(max_size=2000))
def test_random_bytes_in_a_file_are_a_model_error(raw, fuzz_file):
    fuzz_file.write_bytes(raw)
    with pytest.raises(ht.ModelError) as info:
        files.load(fuzz_file)
    assert str(info.value).startswith(f"{fuzz_file}: ")


@settings(max_examples=MANY)
@given(text=st.one_of(st.text(max_size=2000),
                      st.binary(max_size=2000).map(lambda b: b.decode("utf-8", "surrogateescape"))))
def test_random_text_is_a_model_error(text):
    loads_or_model_error(text)


TOKENS = st.one_of(
    st.sampled_from(["[", "]", "[[", "]]", "{", "}", "=", ",", ".", '"', "'", '"""', "#", "\n", " ", "-", "+",
                     "inf", "nan", "-inf", "1e999", "0x7f", "0o7", "0b1", "1_0", "true", "1979-05-27",
                     "07:32:00", "1979-05-27T07:32:00Z", "\\u0000", "\\", "_rad", "_deg", "_Nm", "_rpm",
                     "kind", "preset", "name", "ground", "[damper]", "[model]", "[scenario]", "[initial]",
                     "[[disc_spring]]", "9" * 30, "\ufeff", "\r\n"]),
    st.text(max_size=3))


@settings(max_examples=MANY // 2)
@given(text=st.one_of(st.sampled_from(HAND), documents.map(tomli_w.dumps)), data=st.data())
def test_random_edits_of_a_valid_file_load_or_are_a_model_error(text, data):
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        at = data.draw(st.integers(0, len(text)), label="at")
        cut = data.draw(st.integers(0, 8), label="cut")
        text = text[:at] + data.draw(TOKENS, label="insert") + text[at + cut:]
    loads_or_model_error(text)


# --- what these tests found (docs/reliability.md), one case each ----------------------------------

MODEL = '[model]\nnodes = [{name = "a", inertia_kgm2 = 0.2}]\n[simulate]\nt_end_s = 0.1\n'
CLAMP = ("[disc_spring]\nDe_mm = 40\nDi_mm = 20\nt_mm = 2\nh0_mm = 0.9\n"
         "[disc_spring.clamp]\ndeflection_mm = 0.5\nmu = 0.3\nr_inner_mm = 10\nr_outer_mm = 19\n")
PLATE = """[model]
nodes = [{name = "a", inertia_kgm2 = 0.2}, {name = "b", inertia_kgm2 = 0.1}]
[[model.dampers]]
name = "cd"
input = "a"
output = "b"
[model.dampers.spring]
drive_rates_Nm_per_rad = [100.0]
coast_rates_Nm_per_rad = [100.0]
[model.dampers.limiter]
static_Nm = 50.0
[simulate]
t_end_s = 0.1
"""


@pytest.mark.parametrize("text, message", [
    ("a = 1\n\ud800", "not valid TOML: '\\ud800' at character 6 is not a Unicode character"),
    ("a = " + "[" * 5000 + "]" * 5000, "not valid TOML: arrays or inline tables nested too deeply"),
    ("a = " + "{b = " * 5000 + "1" + "}" * 5000, "not valid TOML: arrays or inline tables nested too deeply"),
    ("a = " + "1" * 5000, "not valid TOML: Exceeds the limit (4300 digits)"),
    (CLAMP + f"surfaces = {10**400}\n", "disc_spring.clamp.surfaces must be a 64-bit integer"),
    (MODEL + f"max_steps = {2**64}\n", "simulate.max_steps must be a 64-bit integer, got 18446744073709551616"),
    ('[scenario]\nkind = "engine_start"\n[scenario.engine]\npreset = "diesel_2p3"\n'
     f"firing_order = [1, {10**400}, 4, 2]\n", "scenario.engine.firing_order[1] must be a 64-bit integer"),
    ("[damper]\n[damper.spring]\ndrive_rates_Nm_per_rad = [1.0]\ncoast_rates_Nm_per_rad = [1.0]\n"
     "[[damper.hysteresis]]\nhysteresis_Nm_per_rad = 2.0\n", "damper.hysteresis[0].hysteresis_Nm_per_rad: 'Nm_per_rad' is not a unit of hysteresis "),
    (CLAMP.replace("t_mm = 2", "t_mm = 2\nt_reduced_s = 1.9"), "disc_spring.t_reduced_s: 's' is not a unit of t_reduced "),
    (MODEL + "[initial]\nb = {speed_rpm = 1}\n", "initial.b is not a node of the model (nodes: a)"),
    (PLATE + '[initial]\n"b.plate" = {}\n', "initial.b.plate is not a node of the model (nodes: a, b, cd.plate)"),
    ("disc_spring = []\n", "disc_spring is an empty array; it needs at least one spring"),
])
def test_a_finding_is_a_model_error_naming_the_key(text, message):
    assert message in refused(text)


def test_bytes_that_are_not_utf8_are_a_model_error(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes('[damper]\npreset = "variable"\n# H\u2081 \u00e0 3 N\u00b7m\n'.encode("latin-1", "replace"))
    with pytest.raises(ht.ModelError, match=r"latin1.toml: not UTF-8 text: byte 34 is 0xe0"):
        files.load(path)


def test_an_empty_initial_state_and_a_limiter_plate_load_back():
    empty = files.ModelFile(ht.Model().inertia("a", 1.0), {"t_end": 1.0, "initial": {}})
    assert files.loads(files.dumps(empty)) == empty
    plate = files.loads(PLATE + '[initial]\n"cd.plate" = {speed_rad_per_s = 3.0}\n')
    assert plate.simulate["initial"] == {"cd.plate": (0.0, 3.0)}
    assert files.loads(files.dumps(plate)) == plate
