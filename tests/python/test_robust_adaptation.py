"""Issue 10, item 1: robust adaptation on paper-10hz with a noisy gap sensor.

Only ``sensors.gap_noise_density`` changes (paper-10hz: 1e-10 m/sqrt(Hz)). The plain law (the
paper's pure gradient law) is measured at 10x (1e-9) and 30x (3e-9); the built-in ``robust``
preset must then keep c-hat within 50 % of the true c and the platform's rms velocity within 5 %
of the target's at 10x, stay bounded (a-hat in its box) and beat passive at 30x, and cost almost
nothing when nothing is wrong: noise-free and converged, its platform/target ratio is within 0.5 %
of the plain law's. Durations: 300 s at 10x, 600 s at 30x (the plain law's drift takes ~600 s),
200 s noise-free; the ratio is read over the last 100 s. Run with -s to see the numbers.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import skyreach

CHANNELS = ["platform_velocity", "target_velocity", "params"]
WINDOW = 100.0  # s: the ratio's window, at the end of the run


def _run(scenario: str, noise: float | None, duration: float, **extra: Any) -> dict[str, Any]:
    overrides: dict[str, Any] = {
        "simulation.duration": duration,
        "simulation.record_every": 10,
        "simulation.record": CHANNELS,
    }
    if noise is not None:
        overrides["sensors.gap_noise_density"] = noise
    overrides.update(extra)
    run = skyreach.simulate(scenario, overrides)
    t = np.asarray(run["t"])
    last = t >= duration - WINDOW
    pv = np.asarray(run["platform_velocity"])[last, 0]
    tv = np.asarray(run["target_velocity"])[last, 0]
    params = np.asarray(run["params"])
    names = list(run.param_names)
    true = dict(zip(names, np.asarray(run["true_params"], dtype=float), strict=True))
    out = {
        "ratio": float(np.sqrt(np.mean(pv**2) / np.mean(tv**2))),
        "c": float(params[-1, names.index("c")]),
        "c_true": true["c"],
        "params": params,
        "final": dict(zip(names, params[-1].tolist(), strict=True)),
    }
    print(
        f"\n{scenario:10s} gap noise {noise if noise is not None else 'preset'} m/sqrt(Hz), {duration:g} s"
        f"{' ' + str(extra) if extra else ''}: platform/target rms {out['ratio']:.4f}, c-hat {out['c']:.3g} "
        f"({out['c'] / out['c_true']:.2f}x true {out['c_true']:.3g}), final a-hat "
        + ", ".join(f"{k} {v:.4g}" for k, v in out["final"].items())
    )
    return out


@pytest.fixture(scope="module")
def preset() -> skyreach.Scenario:
    return skyreach.load_scenario("robust")


def test_robust_preset_is_built_in_and_paper_10hz_is_plain(preset: skyreach.Scenario) -> None:
    assert "robust" in skyreach.builtin_scenarios()
    c = preset["controller"]
    assert preset["sensors"]["gap_noise_density"] == 1e-9
    assert c["projection"] == "box" and c["leakage"] == "sigma" and c["dead_zone"] > 0
    assert c["friction_boundary_layer"] > 0 and c["relative_velocity_pole_hz"] < 1500.0
    lo, hi, a0 = (np.array(c[k]) for k in ("projection_min", "projection_max", "initial_estimates"))
    assert np.all(lo <= a0) and np.all(a0 <= hi)
    plain = skyreach.load_scenario("paper-10hz")["controller"]
    assert (plain["projection"], plain["leakage"], plain["dead_zone"], plain["friction_boundary_layer"]) == (
        "none",
        "none",
        0.0,
        0.0,
    )
    bound = preset.to_config().controller
    assert bound.projection == "box" and bound.leakage == "sigma"
    assert list(bound.nominal_estimates) == c["nominal_estimates"]
    assert (
        skyreach.Scenario.from_config(preset.to_config()).to_config().controller.projection_max.tolist()
        == c["projection_max"]
    )


@pytest.mark.parametrize(
    ("scenario", "overrides", "key"),
    [
        ("paper-10hz", {"controller.projection": "box"}, "controller.projection_min"),  # a box needs its bounds
        ("paper-10hz", {"controller.projection": "ellipsoid"}, "controller.projection_radius"),
        ("robust", {"controller.projection_max": [4000.0, 15.0, 2.0, 0.02]}, "controller.projection_max"),  # k0 = 5000
        ("robust", {"controller.projection_min": [700.0, 0.0, 0.5, 0.01]}, "controller.projection_min"),  # f0 = 0.005
        (
            "robust",
            {
                "controller.projection": "ellipsoid",
                "controller.projection_radius": 1.0,
                "controller.nominal_estimates": 0.0,
            },
            "controller.projection_radius",
        ),  # a-hat(0) outside
        ("robust", {"controller.projection_tolerance": 0.0}, "controller.projection_tolerance"),
        ("robust", {"controller.leakage_rate": -1.0}, "controller.leakage_rate"),
        ("robust", {"controller.leakage_rate": 0.0}, "controller.leakage_rate"),
        ("robust", {"controller.nominal_estimates": [1.0, 2.0]}, "controller.nominal_estimates"),
        ("robust", {"controller.dead_zone": -1e-9}, "controller.dead_zone"),
        ("robust", {"controller.friction_boundary_layer": float("nan")}, "controller.friction_boundary_layer"),
        ("robust", {"controller.leakage": "sigma-mod"}, "controller.leakage"),
        ("robust", {"controller.projection": "ball"}, "controller.projection"),
    ],
)
def test_bad_robust_settings_name_their_key(scenario: str, overrides: dict[str, Any], key: str) -> None:
    with pytest.raises(ValueError) as e:
        skyreach.load_scenario(scenario, overrides).to_config().validate()
    assert str(e.value).startswith(key + ":"), str(e.value)


@pytest.fixture(scope="module")
def noisy_10x() -> dict[str, dict[str, Any]]:
    return {"plain": _run("paper-10hz", 1e-9, 300.0), "robust": _run("robust", 1e-9, 300.0)}


@pytest.fixture(scope="module")
def noisy_30x() -> dict[str, dict[str, Any]]:
    return {
        "plain": _run("paper-10hz", 3e-9, 600.0),
        "robust": _run("robust", 3e-9, 600.0),
        "passive": _run("paper-10hz", 3e-9, 200.0, **{"simulation.engage_at": -1.0}),
    }


def test_plain_law_drifts_with_gap_noise(
    noisy_10x: dict[str, dict[str, Any]], noisy_30x: dict[str, dict[str, Any]]
) -> None:
    p10, p30 = noisy_10x["plain"], noisy_30x["plain"]
    # The measurements: at 10x c-hat ~5x the true c and the platform ~26 % above the target;
    # at 30x c-hat runs away and the platform moves tens of times the target.
    assert p10["c"] > 3.0 * p10["c_true"] and p10["ratio"] > 1.15
    assert p30["c"] > 50.0 * p30["c_true"] and p30["ratio"] > 10.0


def test_robust_preset_at_10x_noise(noisy_10x: dict[str, dict[str, Any]], preset: skyreach.Scenario) -> None:
    r = noisy_10x["robust"]
    assert abs(r["c"] - r["c_true"]) <= 0.5 * r["c_true"]
    assert abs(r["ratio"] - 1.0) <= 0.05
    assert r["ratio"] < noisy_10x["plain"]["ratio"]
    _assert_in_box(r["params"], preset)


def test_robust_preset_at_30x_noise_is_bounded_and_beats_passive(
    noisy_30x: dict[str, dict[str, Any]], preset: skyreach.Scenario
) -> None:
    r, passive, plain = noisy_30x["robust"], noisy_30x["passive"], noisy_30x["plain"]
    _assert_in_box(r["params"], preset)
    assert r["ratio"] < passive["ratio"] and r["ratio"] < plain["ratio"]
    assert abs(r["ratio"] - 1.0) <= 0.1  # bounded near the target, not merely below passive (~150x)


def _assert_in_box(params: np.ndarray, preset: skyreach.Scenario) -> None:
    c = preset["controller"]
    assert np.all(np.isfinite(params))
    assert np.all(params >= np.array(c["projection_min"])) and np.all(params <= np.array(c["projection_max"]))


def test_robust_costs_almost_nothing_noise_free() -> None:
    quiet = {"sensors.geophone_noise_density": 0.0}
    plain = _run("paper-10hz", 0.0, 200.0, **quiet)
    robust = _run("robust", 0.0, 200.0, **quiet)
    print(f"\nnoise-free, converged: robust/plain platform-target ratio {robust['ratio'] / plain['ratio']:.5f}")
    assert abs(robust["ratio"] / plain["ratio"] - 1.0) <= 0.005
