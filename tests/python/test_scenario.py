"""Scenarios as data: resolution order, --set parsing, typo and type protection, broadcasting,
and the configuration the bound C++ objects receive."""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

import skyreach
from skyreach import _core
from skyreach.scenario import (
    DEFAULT_SCENARIO,
    SCHEMA,
    SECTIONS,
    TOP_LEVEL_KEYS,
    ScenarioError,
    keys,
    load_scenario,
    parse_override,
    read_builtin,
)
from skyreach.scenario.resolve import defaults_of
from skyreach.scenario.schema import SDOF_KEYS, SDOF_PLANT

THREE_DOF = textwrap.dedent(
    """
    description = "test: coupled 3-DOF plant"
    [plant]
    M = [[2.0, 0.1, 0.0], [0.1, 1.5, 0.1], [0.0, 0.1, 1.0]]
    C = 1.0
    K = [[4000.0, -500.0, 0.0], [-500.0, 3000.0, -400.0], [0.0, -400.0, 2500.0]]
    friction = [0.01, 0.02, 0.03]
    B = [[1.0, 0.0, 0.0, 0.5], [0.0, 1.0, 0.0, 0.5], [0.0, 0.0, 1.0, 0.5]]
    [controller]
    stiffness_structure = "symmetric"
    damping_structure = "symmetric"
    mass_structure = "symmetric"
    """
)


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- defaults and built-ins


def test_builtin_default_is_paper_10hz_and_sets_every_key() -> None:
    sc = load_scenario()
    assert sc.name == "paper-10hz"
    assert "paper-10hz" in skyreach.builtin_scenarios()
    assert load_scenario("paper-10hz") == sc
    for spec in SCHEMA:
        present = spec.name in sc[spec.section]
        assert present or spec.optional, f"{spec.dotted} has no default"
    assert sc["plant"]["natural_frequency_hz"] == 12.0
    assert sc["excitation"]["frequency_hz"] == 10.0
    assert sc["controller"]["P"] == [1e14, 1e10, 3e8, 1e3]
    assert (sc.n_dof, sc.n_actuators, sc.n_params) == (1, 1, 4)


def _fields(obj: object, writable_only: bool = False) -> dict[str, object]:
    """The data attributes of a bound object (read-only properties too, unless writable_only)."""
    out = {}
    for name in dir(obj):
        if name.startswith("_"):
            continue
        value = getattr(obj, name)
        if callable(value):
            continue
        prop = getattr(type(obj), name, None)
        if writable_only and isinstance(prop, property) and prop.fset is None:
            continue
        out[name] = value
    return out


def _assert_same(a: object, b: object, where: str) -> None:
    fa, fb = _fields(a), _fields(b)
    assert fa.keys() == fb.keys(), where
    for name in fa:
        va, vb = fa[name], fb[name]
        if isinstance(va, (int, float, str, bool, np.ndarray, list, tuple)) or va is None:
            assert np.array_equal(np.asarray(va), np.asarray(vb)), f"{where}.{name}: {va!r} != {vb!r}"
        else:
            _assert_same(va, vb, f"{where}.{name}")


def test_paper_10hz_builds_exactly_the_cpp_paper_config() -> None:
    # The defaults are read from C++'s SimulationConfig.paper_10hz() through each key's mapping to
    # the bound configuration (Key.read; the SDOF keys by SDOF_PLANT.from_bound); converting them
    # back through the same mapping (to_config) must give that configuration exactly.
    ours, cpp = load_scenario().to_config(), _core.SimulationConfig.paper_10hz()
    # The scenario writes the excitation direction out (1.0 per DOF); C++ leaves it empty, meaning
    # "all ones".
    np.testing.assert_array_equal(ours.excitation.direction, [1.0])
    assert cpp.excitation.direction.size == 0
    ours.excitation.direction = np.ones(0)
    _assert_same(ours, cpp, "config")


def test_the_defaults_are_read_from_the_cpp_factory() -> None:
    # One source: the built-in paper-10hz.toml sets no key, only its name and description ...
    assert set(read_builtin(DEFAULT_SCENARIO)) <= set(TOP_LEVEL_KEYS)
    # ... and every default is the value its key reads from C++, which reads back from the
    # configuration it builds (inverse and forward agree key by key).
    cpp, defaults = _core.SimulationConfig.paper_10hz(), load_scenario()
    built = defaults.to_config()
    for key in SCHEMA:
        if key.field is not None and not key.optional:
            assert defaults.get_key(key.dotted) == key.read(cpp) == key.read(built), key.dotted
    sdof = {k: defaults["plant"][k] for k in SDOF_KEYS}
    assert (
        sdof == SDOF_PLANT.from_bound(cpp.plant) == {"mass": 1.0, "natural_frequency_hz": 12.0, "damping_ratio": 0.03}
    )
    # A changed factory gives changed defaults: nothing is copied by hand.
    cfg = _core.SimulationConfig.paper_10hz()
    cfg.plant = _core.PlantConfig.sdof(2.5, 7.3, 0.011, 0.02)
    cfg.sensors.gap_gain = 3e4
    cfg.controller.kd = np.array([[2000.0]])
    cfg.controller.P = np.diag([1e13, 1e9, 3e7, 1e2])
    cfg.controller.initial_estimates = np.array([1.0, 2.0, 3.0, 4.0])
    cfg.record = ["t", "params"]
    changed = defaults_of(cfg, "test")
    assert {k: changed["plant"][k] for k in (*SDOF_KEYS, "friction")} == {
        "mass": 2.5,
        "natural_frequency_hz": 7.3,
        "damping_ratio": 0.011,
        "friction": 0.02,
    }
    assert (
        changed["sensors"]["gap_gain"],
        changed["controller"]["kd"],
        changed["controller"]["P"],
        changed["controller"]["initial_estimates"],
        changed["simulation"]["record"],
    ) == (3e4, 2000.0, [1e13, 1e9, 3e7, 1e2], [1.0, 2.0, 3.0, 4.0], ["t", "params"])
    # The optional keys stay absent: what their absence derives is the factory's (the test above).
    assert not [k.dotted for k in SCHEMA if k.optional and k.name not in SDOF_KEYS and k.name in changed[k.section]]


@pytest.mark.parametrize(
    ("mass", "frequency", "damping"), [(1.0, 12.0, 0.03), (2.5, 7.3, 0.011), (0.37, 123.4, 0.2), (1e-3, 0.01, 1.5)]
)
def test_sdof_keys_read_back_as_written(mass: float, frequency: float, damping: float) -> None:
    # The SDOF keys read from a plant PlantConfig.sdof made are the shortest decimals that make it
    # again, bit for bit: here, the ones it was made from.
    plant = _core.PlantConfig.sdof(mass, frequency, damping, 0.0)
    assert SDOF_PLANT.from_bound(plant) == {"mass": mass, "natural_frequency_hz": frequency, "damping_ratio": damping}
    two = _core.PlantConfig()
    two.M, two.C, two.K = np.eye(2), np.eye(2), np.eye(2)
    assert SDOF_PLANT.from_bound(two) is None  # not a plant the SDOF keys make


def test_schema_covers_every_bound_field() -> None:
    # The keys' mapping to the bound configuration (Key.field) names every writable attribute once.
    cfg = _core.SimulationConfig()
    parts = {
        "": cfg,
        "plant": cfg.plant,
        "sensors": cfg.sensors,
        "excitation": cfg.excitation,
        "controller": cfg.controller,
    }
    mapped = [(k.field.part, k.field.attr) for k in SCHEMA if k.field is not None]
    assert len(mapped) == len(set(mapped))
    for part, obj in parts.items():
        bound = set(_fields(obj, writable_only=True)) - (set(parts) | {"faults"} if part == "" else set())
        assert bound == {attr for p, attr in mapped if p == part}, part
    # SimulationConfig's own fields: the [simulation] keys, law, precision and tracking_bandwidth_hz of
    # [controller], the sections and the [[faults]] table, whose entries have the keys of keys("faults").
    assert {k.dotted for k in SCHEMA if k.field is not None and k.field.part == ""} == {
        k.dotted for k in keys("simulation")
    } | {"controller.law", "controller.precision", "controller.tracking_bandwidth_hz"}
    # Python-only keys: the SDOF keys (converted to M, C, K) and the recorded file (its arrays).
    assert {k.dotted for k in SCHEMA if k.field is None} == {
        "plant.mass",
        "plant.natural_frequency_hz",
        "plant.damping_ratio",
        "excitation.recorded_file",
        "excitation.recorded_sha256",
    }
    assert {k.field.attr for k in keys("faults") if k.field is not None} == set(
        _fields(_core.FaultConfig(), writable_only=True)
    )


# --------------------------------------------------------------------------- --set parsing


@pytest.mark.parametrize(
    ("text", "key", "value"),
    [
        ("plant.mass=2.0", "plant.mass", 2.0),
        ("plant.mass = 2", "plant.mass", 2),
        ("simulation.seed=7", "simulation.seed", 7),
        ("controller.P=[1e13,1e9,3e7,1e2]", "controller.P", [1e13, 1e9, 3e7, 1e2]),
        ("plant.M=[[1, 0.1], [0.1, 2]]", "plant.M", [[1, 0.1], [0.1, 2]]),
        ('excitation.kind="random"', "excitation.kind", "random"),
        ("excitation.kind=random", "excitation.kind", "random"),
        ("controller.fault_output=hold_last", "controller.fault_output", "hold_last"),
        ("controller.geophone_correction=false", "controller.geophone_correction", False),
        ("controller.output_max=inf", "controller.output_max", math.inf),
        ("controller.output_min=-inf", "controller.output_min", -math.inf),
    ],
)
def test_parse_override(text: str, key: str, value: object) -> None:
    assert parse_override(text) == (key, value)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("plant.mass", "section.key=value"),
        ("plant.mass=", "missing value"),
        ("mass=2", "expected section.key"),
        ("plant.mass=[1,", "cannot parse"),
        ("plant.mass=2 kg", "cannot parse"),
    ],
)
def test_parse_override_errors(text: str, match: str) -> None:
    with pytest.raises(ScenarioError, match=match):
        parse_override(text)


# --------------------------------------------------------------------------- resolution order


def test_resolution_order_defaults_file_overrides(tmp_path: Path) -> None:
    path = write(tmp_path, "[plant]\nmass = 2.0\nfriction = 0.05\n[excitation]\nfrequency_hz = 6.0\n")
    sc = load_scenario(path, ["plant.mass=3.0"])
    assert sc.name == "s"
    assert sc["plant"]["mass"] == 3.0  # --set wins over the file
    assert sc["plant"]["friction"] == 0.05  # the file wins over the defaults
    assert sc["excitation"]["frequency_hz"] == 6.0
    assert sc["plant"]["natural_frequency_hz"] == 12.0  # untouched: the default
    assert sc["plant"]["mass"] == load_scenario(path, {"plant.mass": 3.0})["plant"]["mass"]
    # ints are accepted for numbers and recorded as floats
    assert load_scenario(None, ["plant.mass=2"])["plant"]["mass"] == 2.0
    assert isinstance(load_scenario(None, ["plant.mass=2"])["plant"]["mass"], float)


def test_builtin_name_or_path(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="unknown scenario 'paper-11hz'.*paper-10hz"):
        load_scenario("paper-11hz")
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        load_scenario(tmp_path / "missing.toml")
    with pytest.raises(ScenarioError, match="invalid TOML"):
        load_scenario(write(tmp_path, "[plant\nmass = 1\n"))


def test_with_overrides_returns_a_new_scenario() -> None:
    sc = load_scenario()
    other = sc.with_overrides({"controller.kd": 1000.0})
    assert other["controller"]["kd"] == 1000.0
    assert sc["controller"]["kd"] == 3000.0
    sc["controller"]["kd"] = 1.0  # a copy: the scenario is not changed through []
    assert sc["controller"]["kd"] == 3000.0


# --------------------------------------------------------------------------- typo and type protection


def test_unknown_key_names_it_and_lists_the_valid_ones(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as err:
        load_scenario(None, ["plant.mas=2.0"])
    msg = str(err.value)
    assert msg.startswith("plant.mas: unknown key")
    assert "did you mean 'plant.mass'" in msg
    for valid in ("mass", "natural_frequency_hz", "friction_model", "M", "B"):
        assert valid in msg
    assert err.value.key == "plant.mas"

    path = write(tmp_path, "[controller]\nkd = 3000.0\ntarget_frequncy_hz = 1.0\n")
    with pytest.raises(ScenarioError, match=r"controller\.target_frequncy_hz: unknown key.*target_frequency_hz") as e2:
        load_scenario(path)
    assert str(path) in str(e2.value)

    with pytest.raises(ScenarioError, match="plnt: unknown section.*simulation, plant, sensors"):
        load_scenario(write(tmp_path, "[plnt]\nmass = 1.0\n"))
    with pytest.raises(ScenarioError, match="plnt.mass: unknown section"):
        load_scenario(None, ["plnt.mass=1"])
    with pytest.raises(ScenarioError, match="duration: unknown section"):
        load_scenario(write(tmp_path, "duration = 3.0\n"))


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ("plant.mass=true", "plant.mass: expected a number, got True"),
        ('plant.mass="heavy"', "plant.mass: expected a number, got 'heavy'"),
        ("plant.mass=[1.0]", "plant.mass: expected a number"),
        ("simulation.substeps=2.5", "simulation.substeps: expected an integer"),
        ("simulation.seed=-1", r"simulation.seed: expected an integer in \[0, 2\^64\)"),
        ("sensors.quantise=1", "sensors.quantise: expected true or false"),
        ("excitation.kind=sinus", "excitation.kind: expected one of 'sine', 'random', 'none', 'recorded'"),
        ("controller.mass_structure=dense", "controller.mass_structure: expected one of 'diagonal'"),
        ("controller.target_frequency_hz=[[1.0]]", "controller.target_frequency_hz: expected a number or a list"),
        ("controller.kd=[[1.0], [1.0, 2.0]]", "controller.kd: rows must have equal"),
        ("controller.kd=[]", "controller.kd: expected a number"),
    ],
)
def test_wrong_types_name_the_key(override: str, match: str) -> None:
    with pytest.raises(ScenarioError, match=match):
        load_scenario(None, [override])


@pytest.mark.parametrize(
    ("override", "match"),
    [
        (
            "controller.target_frequency_hz=[1.2, 1.2]",
            "controller.target_frequency_hz: expected a number or a list of 1 .one per DOF., got a list of 2",
        ),
        ("controller.kd=[[1.0, 0.0]]", r"controller.kd: expected 1 x 1"),
        ("controller.P=[1.0, 2.0]", "controller.P: expected a number, 4 diagonal entries"),
        ("controller.initial_estimates=[0.0, 0.0]", "controller.initial_estimates: .*p = 4"),
        ("controller.output_min=[-1.0, -1.0]", "controller.output_min: .*r = 1"),
    ],
)
def test_wrong_sizes_name_the_key(override: str, match: str) -> None:
    with pytest.raises(ScenarioError, match=match):
        load_scenario(None, [override])


def test_plant_is_either_sdof_keys_or_matrices(tmp_path: Path) -> None:
    mixed = write(tmp_path, "[plant]\nmass = 1.0\nM = [[1.0]]\nC = [[0.0]]\nK = [[1.0]]\n")
    with pytest.raises(ScenarioError, match="plant.M: conflicts with plant.mass"):
        load_scenario(mixed)
    matrix = write(tmp_path, THREE_DOF, "three.toml")
    with pytest.raises(ScenarioError, match="plant.mass: .*three.toml describes the plant by the matrices"):
        load_scenario(matrix, ["plant.mass=2.0"])
    with pytest.raises(ScenarioError, match="plant.C: missing"):
        load_scenario(write(tmp_path, "[plant]\nM = [1.0]\nK = [1.0]\n", "noc.toml"))
    with pytest.raises(ScenarioError, match="plant.M: must be a list"):
        load_scenario(None, ["plant.M=1.0", "plant.C=0.0", "plant.K=1.0"])
    # matrices given over the built-in SDOF defaults replace them
    sc = load_scenario(None, ["plant.M=[2.0]", "plant.C=[[1.0]]", "plant.K=[100.0]"])
    assert "mass" not in sc["plant"] and sc["plant"]["M"] == [2.0]


# --------------------------------------------------------------------------- broadcasting into the bound config


def test_sdof_config_values() -> None:
    sc = load_scenario(
        None,
        [
            "plant.mass=2.0",
            "plant.natural_frequency_hz=8.0",
            "plant.damping_ratio=0.1",
            "plant.friction=0.05",
            "controller.P=[1e13,1e9,3e7,1e2]",
        ],
    )
    cfg = sc.to_config()
    w = 2 * math.pi * 8.0
    np.testing.assert_allclose(cfg.plant.M, [[2.0]], rtol=1e-15)
    np.testing.assert_allclose(cfg.plant.K, [[2.0 * w * w]], rtol=1e-12)
    np.testing.assert_allclose(cfg.plant.C, [[2 * 0.1 * w * 2.0]], rtol=1e-12)
    np.testing.assert_array_equal(cfg.plant.friction, [0.05])
    np.testing.assert_array_equal(cfg.controller.P, np.diag([1e13, 1e9, 3e7, 1e2]))
    np.testing.assert_array_equal(cfg.controller.kd, [[3000.0]])


def test_friction_off_drops_the_friction_gain() -> None:
    cfg = load_scenario(None, ["controller.friction_term=false"]).to_config()
    np.testing.assert_array_equal(cfg.controller.P, np.diag([1e14, 1e10, 3e8]))
    np.testing.assert_array_equal(cfg.controller.initial_estimates, np.zeros(3))


def test_three_dof_broadcasting(tmp_path: Path) -> None:
    sc = load_scenario(write(tmp_path, THREE_DOF), ["controller.kd=[3000.0, 2000.0, 1000.0]"])
    assert (sc.n_dof, sc.n_actuators, sc.n_params) == (3, 4, 21)
    assert sc.description == "test: coupled 3-DOF plant"
    cfg = sc.to_config()
    np.testing.assert_array_equal(cfg.plant.C, np.eye(3))  # C = 1.0 means 1.0 I
    np.testing.assert_array_equal(cfg.plant.friction, [0.01, 0.02, 0.03])
    assert cfg.plant.B.shape == (3, 4)
    np.testing.assert_array_equal(cfg.controller.B, cfg.plant.B)  # the controller assumes the plant's B
    np.testing.assert_array_equal(cfg.controller.target_frequency_hz, [1.2] * 3)
    np.testing.assert_array_equal(cfg.controller.kd, np.diag([3000.0, 2000.0, 1000.0]))
    np.testing.assert_array_equal(cfg.controller.output_min, [-10.0] * 4)
    np.testing.assert_array_equal(cfg.excitation.direction, [1.0] * 3)
    # one gain per block: K, C, M symmetric (6 entries each), F (3)
    expected = [1e14] * 6 + [1e10] * 6 + [3e8] * 6 + [1e3] * 3
    np.testing.assert_array_equal(np.diag(cfg.controller.P), expected)
    np.testing.assert_array_equal(cfg.controller.P, np.diag(expected))
    assert cfg.controller.parameter_count() == 21
    # a full p x p gain and an explicit diagonal are taken as given
    full = np.eye(21) * 5.0
    full[0, 1] = full[1, 0] = 1.0
    cfg2 = sc.with_overrides({"controller.P": full}).to_config()
    np.testing.assert_array_equal(cfg2.controller.P, full)
    diag = np.arange(1.0, 22.0)
    np.testing.assert_array_equal(sc.with_overrides({"controller.P": diag}).to_config().controller.P, np.diag(diag))


def test_errors_from_cpp_name_the_field() -> None:
    cfg = load_scenario(None, ["controller.kd=-1.0"]).to_config()
    with pytest.raises(ValueError, match=r"^controller\.kd: "):
        _core.simulate(cfg)
    with pytest.raises(ValueError, match=r"^plant\.M: .*positive definite"):
        skyreach.simulate(None, ["plant.M=[-1.0]", "plant.C=0.0", "plant.K=1.0", "simulation.duration=0.01"])
    with pytest.raises(ValueError, match=r"^sensors\.adc_bits: "):
        skyreach.simulate(None, ["sensors.adc_bits=1", "simulation.duration=0.01"])
    # the simulator's top-level fields are reported under [simulation], as the scenario spells them
    with pytest.raises(ValueError, match=r"^simulation\.substeps: .*RK4"):  # the rk4 integrator's steps
        skyreach.simulate(None, ["simulation.integrator=rk4", "simulation.substeps=1", "simulation.duration=0.01"])
    with pytest.raises(ValueError, match=r"^simulation\.record: 'reference_velocity' exists only with"):
        skyreach.simulate(None, ["simulation.record=['reference_velocity']", "simulation.duration=0.01"])
    with pytest.raises(ValueError, match=r"^simulation\.duration: "):
        skyreach.simulate(None, ["simulation.duration=-1.0"])


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("plant.mass=-1.0", "plant.mass"),
        ("plant.mass=0", "plant.mass"),
        ("plant.damping_ratio=nan", "plant.damping_ratio"),
        ("plant.natural_frequency_hz=-2", "plant.natural_frequency_hz"),
    ],
)
def test_sdof_keys_are_range_checked(override: str, key: str) -> None:
    with pytest.raises(ScenarioError, match=f"^{key}: must be a finite number"):
        load_scenario(None, [override])


# --------------------------------------------------------------------------- recording


def test_json_and_toml_round_trip(tmp_path: Path) -> None:
    sc = load_scenario(
        write(tmp_path, THREE_DOF, "three.toml"), ["excitation.kind=random", "controller.output_max=inf"]
    )
    text = sc.to_json()
    data = json.loads(text)
    assert data["name"] == "three" and data["excitation"]["kind"] == "random"
    assert set(SECTIONS) <= set(data)
    back = skyreach.Scenario.from_json(text)
    assert back == sc and back.name == "three" and back.description == sc.description
    assert load_scenario(write(tmp_path, text, "three.json")) == sc
    assert load_scenario(write(tmp_path, sc.to_toml(), "again.toml")) == sc
    assert back["controller"]["output_max"] == math.inf


def test_toml_writer_round_trips_strings_and_non_finite_values(tmp_path: Path) -> None:
    # tomli_w writes the file; each array is joined onto its key's line. Strings that look like the
    # breaks it joins, or hold quotes, newlines and control characters, must come back unchanged.
    text = 'a [\n b,\n] c "q" \\ \t \x7f é \u2028 ,\n'
    sc = load_scenario(
        {"name": text, "description": text, "excitation": {"recorded_file": text}},
        [
            "controller.output_max=[inf]",
            "controller.output_min=-inf",
            "plant.friction=nan",
            'faults=[{kind="bias", channel="gap", start=1.0, duration=0.5, value=-inf}]',
        ],
    )
    written = sc.to_toml()
    assert "[[faults]]" in written and "output_max = [inf]" in written and "friction = nan" in written
    back = load_scenario(write(tmp_path, written, "back.toml"))
    assert back.name == text and back.description == text
    assert back.get_key("excitation.recorded_file") == str((Path.cwd() / text).resolve())
    assert math.isnan(back.get_key("plant.friction")) and back.faults[0]["value"] == -math.inf
    assert back.get_key("controller.output_max") == [math.inf]
    # every value is on its key's line
    assert all(" = " in line or line.startswith(("[", "#")) or not line for line in written.split("\n"))


def test_json_round_trips_non_finite_numbers_of_every_numeric_kind() -> None:
    # JSON writes inf and nan as strings; they come back as numbers for every kind whose values are
    # numbers (the flexible-mode lists too), and stay strings for a path.
    sc = load_scenario(
        "coupled-3dof",
        {
            "plant.mode_frequency_hz": [math.inf],
            "plant.mode_damping": [0.01],
            "plant.mode_mass": [-math.inf],
            "plant.mode_dof": [0],
            "controller.output_max": math.inf,
            "excitation.recorded_file": "inf",
        },
    )
    back = skyreach.Scenario.from_json(sc.to_json())
    assert back == sc and back["plant"]["mode_frequency_hz"] == [math.inf]
    assert back.get_key("excitation.recorded_file") == str(Path("inf").resolve())


def test_recorded_excitation_from_a_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    fs, n = 10000.0, 12000
    t = np.arange(n) / fs
    x0 = 3e-6 * np.sin(2 * np.pi * 7.0 * t)
    (tmp_path / "data").mkdir()
    np.savez(tmp_path / "data" / "base.npz", base_displacement=x0[:, None])
    path = write(
        tmp_path,
        '[excitation]\nkind = "recorded"\nrecorded_file = "data/base.npz"\nambient_rms = 0.0\n'
        "[simulation]\nengage_at = 0.5\n",
        "rec.toml",
    )
    monkeypatch.chdir(tmp_path / "data")  # the path is relative to the scenario file, not the working dir
    sc = load_scenario(path)
    assert sc["excitation"]["recorded_file"] == str((tmp_path / "data" / "base.npz").resolve())
    run = skyreach.simulate(sc)
    assert run.samples == n  # the record sets the length
    np.testing.assert_array_equal(run["base_displacement"][:, 0], x0)
    np.testing.assert_allclose(
        run["base_velocity"][:, 0], 3e-6 * 2 * np.pi * 7.0 * np.cos(2 * np.pi * 7.0 * t), rtol=0, atol=1e-10
    )
    # the same record passed as an array gives the same run
    direct = skyreach.simulate(
        None,
        {"excitation.kind": "recorded", "excitation.ambient_rms": 0.0, "simulation.engage_at": 0.5},
        base_displacement=x0,
    )
    assert np.array_equal(direct["platform_velocity"], run["platform_velocity"])
    with pytest.raises(ScenarioError, match="excitation.recorded_file: .*needs a file"):
        skyreach.simulate(None, {"excitation.kind": "recorded"})
    with pytest.raises(FileNotFoundError, match="nothere.npz"):
        skyreach.simulate(None, {"excitation.kind": "recorded", "excitation.recorded_file": "nothere.npz"})


def test_from_config_round_trip(tmp_path: Path) -> None:
    cfg = load_scenario(
        write(tmp_path, THREE_DOF),
        ["controller.P=[1e14, 1e11, 3e8, 1e3]", "excitation.direction=[1.0, 0.5, -0.5]", "plant.friction_model=lugre"],
    ).to_config()
    sc = skyreach.Scenario.from_config(cfg, name="bound")
    assert sc.name == "bound" and "mass" not in sc["plant"]
    _assert_same(sc.to_config(), cfg, "config")
    # a diagonal P is written as its diagonal, a full one as a matrix
    assert sc["controller"]["P"] == np.diag(cfg.controller.P).tolist()
    cfg.controller.P = np.eye(21) + 0.01 * np.ones((21, 21))
    _assert_same(skyreach.Scenario.from_config(cfg).to_config(), cfg, "config")


def test_simulate_accepts_a_bound_config() -> None:
    cfg = _core.SimulationConfig.paper_10hz()
    cfg.duration, cfg.engage_at = 0.5, 0.2
    cfg.plant = _core.PlantConfig.sdof(1.5, 10.0, 0.05, 0.01)
    direct = _core.simulate(cfg)
    run = skyreach.simulate(cfg)
    for name in skyreach.simulation.RUN_ARRAYS:
        assert np.array_equal(np.asarray(direct[name]), run[name]), name
    again = skyreach.simulate(skyreach.Scenario.from_json(run.config_json))
    assert np.array_equal(again["platform_velocity"], run["platform_velocity"])
    with pytest.raises(TypeError, match="expected a Scenario, a SimulationConfig"):
        skyreach.simulate(42)  # type: ignore[arg-type]
