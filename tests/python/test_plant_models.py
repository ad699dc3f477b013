"""Bring your own plant: a continuous state-space model (plant.ss_A ... ss_D, or
Scenario.with_plant(scipy / python-control StateSpace)) and flexible modes on an M, C, K plant
(plant.mode_*): the same run as the matrices they describe, refused with the key named when they
do not fit, and carried through every form a scenario is written in."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

import skyreach
from skyreach import _core
from skyreach.scenario import ScenarioError, load_scenario

FS = 10000.0
MODE = {
    "plant.mode_frequency_hz": [180.0],
    "plant.mode_damping": [0.005],
    "plant.mode_mass": [0.03],
    "plant.mode_dof": [0],
}


def _state_space_of(cfg: _core.SimulationConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The M, C, K plant of ``cfg`` (friction left out) as the state-space model the simulator
    takes: q = [x; x'], inputs [u; x0; x0'], outputs [gap x - x0; absolute velocity x']."""
    p = cfg.plant
    M, C, K, B = p.M, p.C, p.K, p.B
    n, r = B.shape
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    Bq = np.block([[np.zeros((n, r + 2 * n))], [Mi @ B, Mi @ K, Mi @ C]])
    Cq = np.eye(2 * n)
    D = np.zeros((2 * n, r + 2 * n))
    D[:n, r : r + n] = -np.eye(n)  # gap = x - x0
    return A, Bq, Cq, D


def _base_from_rest(seconds: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A 10 Hz base motion that starts at rest (x0 = v0 = 0 at t = 0): a state-space plant starts
    at q = 0, the M, C, K plant at x = x0(0), x' = x0'(0); from rest the two starts agree."""
    t = np.arange(int(seconds * FS)) / FS
    w, a = 2 * np.pi * 10.0, 5e-6
    x0 = a * (1.0 - np.cos(w * t))
    v0 = a * w * np.sin(w * t)
    return np.repeat(x0[:, None], n, axis=1), np.repeat(v0[:, None], n, axis=1)


RECORDED = {
    "excitation.kind": "recorded",
    "excitation.ambient_rms": 0.0,
    "plant.friction": 0.0,
    "simulation.engage_at": 0.3,
}


@pytest.mark.parametrize("name", ["paper-10hz", "coupled-3dof"])
def test_scipy_state_space_reproduces_the_m_c_k_run(name: str) -> None:
    sc = load_scenario(name, RECORDED)
    A, Bq, Cq, D = _state_space_of(sc.to_config())
    ss = scipy.signal.StateSpace(A, Bq, Cq, D)
    own = sc.with_plant(ss)
    assert own.is_state_space and own.n_dof == sc.n_dof and own.n_actuators == sc.n_actuators
    assert "M" not in own["plant"] and "mass" not in own["plant"] and own["plant"]["friction"] == 0.0
    x0, v0 = _base_from_rest(1.5 if name == "paper-10hz" else 0.8, sc.n_dof)
    ref = skyreach.simulate(sc, base_displacement=x0, base_velocity=v0)
    run = skyreach.simulate(own, base_displacement=x0, base_velocity=v0)
    # The same model in two formulations: equal to rounding (the exponentials are of different but
    # equal matrices), over a run with the controller engaged and adapting.
    for ch in (
        "platform_velocity",
        "platform_displacement",
        "measured_velocity",
        "relative_displacement",
        "control",
        "params",
    ):
        scale = np.abs(ref[ch]).max()
        assert scale > 0, ch
        assert np.abs(run[ch] - ref[ch]).max() <= 1e-9 * scale, ch
    assert np.abs(ref["params"][-1]).max() > 0  # it did adapt
    # An identified model has no K, C, M, F to compare the estimates with.
    assert np.isnan(run["true_params"]).all() and np.isfinite(ref["true_params"]).all()


def test_python_control_state_space_is_the_same_plant() -> None:
    control = pytest.importorskip("control")
    sc = load_scenario("paper-10hz", RECORDED)
    mats = _state_space_of(sc.to_config())
    via_scipy = sc.with_plant(scipy.signal.StateSpace(*mats))
    via_control = sc.with_plant(control.ss(*mats))
    assert via_control == via_scipy
    with pytest.raises(ScenarioError, match=r"^plant\.ss_A: the system is discrete-time"):
        sc.with_plant(control.ss(*mats, dt=1e-4))


def test_state_space_keys_from_toml_and_their_round_trip(tmp_path: Path) -> None:
    A, Bq, Cq, D = _state_space_of(load_scenario().to_config())
    text = (
        f"[plant]\nss_A = {A.tolist()}\nss_B = {Bq.tolist()}\nss_C = {Cq.tolist()}\nss_D = {D.tolist()}\n"
        "[simulation]\nduration = 0.2\n"
    )
    (tmp_path / "ss.toml").write_text(text, encoding="utf-8")
    sc = load_scenario(tmp_path / "ss.toml")
    # The defaults' SDOF plant and its friction are replaced, not mixed in.
    assert sc.is_state_space and "mass" not in sc["plant"] and sc["plant"]["friction"] == 0.0
    assert sc["plant"]["ss_B"] == Bq.tolist()
    cfg = sc.to_config()
    assert cfg.plant.state_space and cfg.plant.M.size == 0
    np.testing.assert_array_equal(cfg.plant.ss_A, A)
    np.testing.assert_array_equal(cfg.plant.ss_D, D)
    back = skyreach.Scenario.from_config(cfg)
    assert back.is_state_space and "M" not in back["plant"]
    for k in ("ss_A", "ss_B", "ss_C", "ss_D"):
        np.testing.assert_array_equal(getattr(back.to_config().plant, k), getattr(cfg.plant, k))
    assert skyreach.Scenario.from_json(sc.to_json()) == sc
    (tmp_path / "again.toml").write_text(sc.to_toml(), encoding="utf-8")
    assert load_scenario(tmp_path / "again.toml") == sc
    # The run records it: repeating it from the run repeats it.
    run = skyreach.simulate(sc)
    assert json.loads(run.config_json)["plant"]["ss_A"] == A.tolist()
    again = skyreach.simulate(skyreach.Scenario.from_json(run.config_json))
    assert np.array_equal(again["platform_velocity"], run["platform_velocity"])
    # ss_D may be left out (no feedthrough): then the gap output must come from the states.
    no_d = load_scenario(tmp_path / "ss.toml", {"plant.ss_D": []})
    assert "ss_D" not in no_d["plant"] and no_d.to_config().plant.ss_D.size == 0


def _ss_scenario() -> skyreach.Scenario:
    mats = _state_space_of(load_scenario().to_config())
    return load_scenario("paper-10hz").with_plant(scipy.signal.StateSpace(*mats))


def test_bad_state_space_models_are_refused_naming_the_key() -> None:
    A, Bq, Cq, D = _state_space_of(load_scenario().to_config())
    sc = load_scenario()
    cases = [
        (
            (A, Bq[:, :2], Cq, D[:, :2]),
            [[1.0]],
            r"^plant\.ss_B: expected 2 x 3: the states by the inputs \[u "
            r"\(r = 1\); x0 \(n = 1\); x0' \(n = 1\)\]",
        ),
        (
            (A, Bq[:, :2], Cq, np.zeros(0)),
            None,
            r"^plant\.ss_B: expected 2 x \(r \+ 2\), r >= 1: .*got 2 x 2, no "
            "input left for u",
        ),
        (
            (A, Bq, Cq[:1], D[:1]),
            None,
            r"^plant\.ss_C: expected 2n x 2: the outputs must be \[gap \(n\); "
            r"absolute velocity \(n\)\]",
        ),
        ((A[:, :1], Bq, Cq, D), None, r"^plant\.ss_A: the state matrix must be square"),
        ((A, Bq, Cq, D[:, :2]), None, r"^plant\.ss_D: expected 2 x 3"),
        ((A, Bq, np.zeros((2, 0)), D), None, r"^plant\.ss_C: the system's C is empty"),
    ]
    for system, B, message in cases:
        with pytest.raises(ScenarioError, match=message):
            sc.with_plant(system, B=B)
    with pytest.raises(
        ScenarioError,
        match=r"^plant\.ss_A: the system is discrete-time \(dt = 0\.0001\); give "
        "the continuous-time model",
    ):
        sc.with_plant(scipy.signal.StateSpace(A, Bq, Cq, D, dt=1e-4))
    with pytest.raises(TypeError, match="expected a continuous scipy.signal.StateSpace"):
        sc.with_plant("plant.toml")
    # r = 2 actuator inputs on 1 DOF: B (1 x 2) must say where they act.
    two = (A, np.hstack([Bq[:, :1], Bq]), Cq, np.hstack([D[:, :1], D]))
    with pytest.raises(
        ScenarioError,
        match=r"^plant\.B: a state-space plant with r = 2 actuator inputs on n = 1 "
        r"DOF needs plant\.B \(1 x 2\)",
    ):
        sc.with_plant(two)
    assert sc.with_plant(two, B=[[1.0, 0.5]]).n_actuators == 2
    with pytest.raises(ScenarioError, match=r"^plant\.ss_B: expected 2 x 4"):
        sc.with_plant((A, Bq, Cq, D), B=[[1.0, 0.5]])


def test_state_space_plant_conflicts_and_values() -> None:
    ss = _ss_scenario()
    with pytest.raises(ScenarioError, match=r"^plant\.friction: a state-space plant has no friction"):
        ss.with_overrides({"plant.friction": 0.004})
    with pytest.raises(
        ScenarioError,
        match=r"^plant\.mass: scenario paper-10hz describes the plant by a "
        r"state-space model",
    ):
        ss.with_overrides({"plant.mass": 2.0})
    with pytest.raises(
        ScenarioError,
        match=r"^plant\.mode_frequency_hz: a state-space plant carries its flexible "
        "modes in its own matrices",
    ):
        ss.with_overrides(MODE)
    with pytest.raises(ScenarioError, match=r"^plant\.ss_A: conflicts with plant\.M"):
        load_scenario(None, {"plant.M": [1.0], "plant.C": 1.0, "plant.K": 1.0, "plant.ss_A": [[1.0]]})
    with pytest.raises(
        ScenarioError,
        match=r"^plant\.ss_B: missing: a state-space plant needs plant\.ss_A, "
        r"plant\.ss_B and plant\.ss_C",
    ):
        load_scenario(None, {"plant.ss_A": [[-1.0]]})
    for bad in ([1.0, 2.0], [[1.0], [1.0, 2.0]], "A", [[[1.0]]]):
        with pytest.raises(ScenarioError, match=r"^plant\.ss_A: "):
            load_scenario(None, {"plant.ss_A": bad})
    # Values are the C++ core's to check, with the same key.
    a = ss["plant"]["ss_A"]
    a[1][0] = float("nan")
    with pytest.raises(ValueError, match=r"^plant\.ss_A: .*finite"):
        skyreach.simulate(ss.with_overrides({"plant.ss_A": a, "simulation.duration": 0.01}))


def test_flexible_mode_scenario_loads_and_runs() -> None:
    sc = load_scenario("flexible-mode", {"simulation.duration": 0.6, "simulation.engage_at": 0.3})
    assert sc["plant"]["mode_frequency_hz"] == [180.0] and sc["plant"]["mode_dof"] == [0]
    assert 0.01 <= sc["plant"]["mode_mass"][0] <= 0.1  # a few percent of the 1 kg platform
    cfg = sc.to_config()
    assert cfg.plant.flexible_modes == 1 and cfg.plant.mode_dof == [0]
    run = skyreach.simulate(sc)
    rigid = skyreach.simulate(load_scenario("paper-10hz", {"simulation.duration": 0.6, "simulation.engage_at": 0.3}))
    assert np.isfinite(run["measured_velocity"]).all() and np.isfinite(run["true_params"]).all()
    # The mode is driven by u alone: before engage (u = 0) the run is the rigid plant's, to the
    # rounding of the larger block's exponential (and so at most one ADC code apart in the readings);
    # after, the geophone sees it.
    before = run["t"] < 0.3
    assert np.max(np.abs(run["platform_velocity"][before] - rigid["platform_velocity"][before])) <= 1e-12 * np.max(
        np.abs(rigid["platform_velocity"][before])
    )
    adc_lsb = 2 * cfg.sensors.adc_range / 2**cfg.sensors.adc_bits
    for ch, gain in (
        ("measured_velocity", cfg.sensors.geophone_gain),
        ("measured_relative_displacement", cfg.sensors.gap_gain),
    ):
        assert np.max(np.abs(run[ch][before] - rigid[ch][before])) <= 1.01 * adc_lsb / gain, ch
    after = ~before
    assert not np.array_equal(run["measured_velocity"][after], rigid["measured_velocity"][after])


def test_mode_keys_round_trip(tmp_path: Path) -> None:
    sc = load_scenario(
        "coupled-3dof",
        {
            "plant.mode_frequency_hz": [180.0, 240.0],
            "plant.mode_damping": [0.005, 0.01],
            "plant.mode_mass": [0.03, 0.05],
            "plant.mode_dof": [0, 2],
        },
    )
    cfg = sc.to_config()
    np.testing.assert_array_equal(cfg.plant.mode_frequency_hz, [180.0, 240.0])
    np.testing.assert_array_equal(cfg.plant.mode_mass, [0.03, 0.05])
    assert cfg.plant.mode_dof == [0, 2]
    back = skyreach.Scenario.from_config(cfg)
    for k in ("mode_frequency_hz", "mode_damping", "mode_mass", "mode_dof"):
        assert back["plant"][k] == sc["plant"][k], k
        assert np.array_equal(np.asarray(getattr(back.to_config().plant, k)), np.asarray(getattr(cfg.plant, k))), k
    assert skyreach.Scenario.from_json(sc.to_json()) == sc
    (tmp_path / "m.toml").write_text(sc.to_toml(), encoding="utf-8")
    assert load_scenario(tmp_path / "m.toml") == sc
    # No modes: the keys are left out (and [] is the same as leaving them out).
    plain = load_scenario("coupled-3dof", {k: [] for k in MODE})
    assert plain == load_scenario("coupled-3dof") and "mode_mass" not in plain["plant"]
    assert "mode_mass" not in skyreach.Scenario.from_config(plain.to_config())["plant"]


def test_bad_mode_keys_are_refused_naming_the_key() -> None:
    cases = [
        (
            {**MODE, "plant.mode_damping": [0.005, 0.01]},
            r"^plant\.mode_damping: the flexible modes need one entry "
            r"per mode .*; got 1, 2, 1, 1",
        ),
        ({"plant.mode_frequency_hz": [180.0]}, r"^plant\.mode_damping: the flexible modes need one entry"),
        ({**MODE, "plant.mode_dof": [1]}, r"^plant\.mode_dof: mode 0 is on DOF 1, but the plant's DOF are 0\.\.0"),
        ({**MODE, "plant.mode_dof": [-1]}, r"^plant\.mode_dof: entry 0 is -1; a DOF index is an integer >= 0"),
        ({**MODE, "plant.mode_dof": [0.0]}, r"^plant\.mode_dof: expected a list of DOF indices"),
        ({**MODE, "plant.mode_dof": [True]}, r"^plant\.mode_dof: expected a list of DOF indices"),
        ({**MODE, "plant.mode_mass": 0.03}, r"^plant\.mode_mass: expected a list of numbers"),
        ({**MODE, "plant.mode_mass": ["x"]}, r"^plant\.mode_mass: expected a list of numbers"),
    ]
    for overrides, message in cases:
        with pytest.raises(ScenarioError, match=message):
            load_scenario(None, overrides)
    # Values are checked in C++, named by the same keys.
    for key, value, message in (
        ("plant.mode_mass", [0.0], "modal mass"),
        ("plant.mode_frequency_hz", [-1.0], "Hz"),
        ("plant.mode_damping", [float("nan")], "finite"),
    ):
        cfg = load_scenario(None, {**MODE, key: value}).to_config()
        with pytest.raises(ValueError, match=rf"^{key}: .*{message}"):
            cfg.validate()
