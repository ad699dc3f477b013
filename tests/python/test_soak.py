"""The day-long soak (issue 10 item 6; skyreach.soak, ``skyreach soak``) on a one-minute run: the
scenarios it builds, the per-period table's structure and values, the files it writes; and
plant.stiffness_drift through the scenario layer (its physics: tests/cpp/test_sim_drift.cpp)."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

import skyreach
from skyreach import soak
from skyreach.cli import main
from skyreach.scenario import read_builtin


def test_scenarios_scale_both_noises_and_apply_the_robust_controller() -> None:
    base = skyreach.load_scenario("paper-random")
    sc = soak.soak_scenarios(soak.SoakSettings(duration=120.0, drift=-0.1, noise_scale=10.0))
    for name in soak.RUNS:
        s = sc[name]
        assert s.get_key("sensors.gap_noise_density") == pytest.approx(10 * base.get_key("sensors.gap_noise_density"))
        assert s.get_key("sensors.geophone_noise_density") == pytest.approx(
            10 * base.get_key("sensors.geophone_noise_density")
        )
        assert s.get_key("plant.stiffness_drift") == -0.1
        assert s.get_key("excitation.kind") == "random"
        assert s.get_key("simulation.record") == ["t", *soak.RECORDED]
    assert sc["plain"]["controller"] == base["controller"]
    for key, value in read_builtin("robust")["controller"].items():
        assert sc["robust"].get_key(f"controller.{key}") == value, key
    assert sc["robust"]["controller"] != base["controller"]


def test_short_soak_table(tmp_path) -> None:
    settings = soak.SoakSettings(duration=90.0, period=30.0, settle=20.0, drift=-0.02, record_every=10)
    report = soak.run_soak(tmp_path, settings, progress=lambda m: None, keep_records=True)
    for f in ("soak.md", "soak.json", "soak.png", "soak-series.npz"):
        assert (tmp_path / f).stat().st_size > 0, f
    written = json.loads((tmp_path / "soak.json").read_text())
    # The kept records analysed again give the same table; other settings are refused, and so is
    # a second soak into the same records.
    again = soak.run_soak(tmp_path, settings, progress=lambda m: None, from_records=True)
    assert (
        json.loads((tmp_path / "soak.json").read_text())["runs"]["robust"]["periods"]
        == written["runs"]["robust"]["periods"]
    )
    assert again["runs"]["plain"]["samples"] == report["runs"]["plain"]["samples"]
    with pytest.raises(ValueError, match="other settings"):
        soak.run_soak(
            tmp_path,
            soak.SoakSettings(duration=90.0, period=30.0, settle=20.0, drift=-0.03),
            progress=lambda m: None,
            from_records=True,
        )
    with pytest.raises(ValueError, match="earlier soak"):
        soak.run_soak(tmp_path, settings, progress=lambda m: None)
    assert written["format"] == "skyreach-soak-1"
    assert set(written["runs"]) == set(soak.RUNS)
    assert written["settings"]["scaled"]["sensors.gap_noise_density"] == pytest.approx(1e-9)
    assert written["settings"]["scaled"]["sensors.geophone_noise_density"] == pytest.approx(3e-9)
    rows_per = 30 * 10_000 // 10  # 30 s at 10 kHz, every 10th sample
    for name in soak.RUNS:
        r = written["runs"][name]
        periods = r["periods"]
        assert [p["period"] for p in periods] == [1, 2, 3]
        assert all(p["rows"] == rows_per for p in periods)
        assert sum(p["rows"] for p in periods) == r["rows"] == r["samples"] // 10
        assert periods[0]["t_start"] == 0.0
        for a, b in itertools.pairwise(periods):
            assert b["t_start"] == pytest.approx(a["t_end"] + 1e-3)  # contiguous rows, 1 ms apart
        names = r["param_names"]
        assert len(names) == 4
        k0 = r["true_params"][0]
        assert k0 == pytest.approx(5684.89, rel=1e-5)
        trues = [p["true_stiffness_end"] for p in periods]
        assert all(b < a for a, b in itertools.pairwise(trues))  # K softens ...
        assert trues[-1] == pytest.approx(k0 * (1 - 0.02 * periods[-1]["t_end"] / 90.0))  # ... as the drift says
        for p in periods:
            assert set(p["max_deviation"]) == set(names)
            assert all(math.isfinite(v) and v >= 0 for v in p["max_deviation"].values())
            assert all(math.isfinite(v) for v in p["estimates_end"].values())
            assert sum(p["status_rows"].values()) == p["rows"]
            assert set(p["status_rows"]) <= {"ok", "saturated", "disengaged"}  # no fault detectors are on
        # The first period holds the 5 s before engage (every 10th sample: 5000 rows), no later one.
        assert periods[0]["status_rows"]["disengaged"] == 5000
        assert all("disengaged" not in p["status_rows"] for p in periods[1:])
        # a-hat(end of period 1) is the reference: period 1's last row deviates by 0.
        assert r["reference_estimates"] == periods[0]["estimates_end"]
        # Sane: engaged and settled (the ratio from t = 20 s), the platform near its target
        # (measured 1.1-1.2; passive it moves ~170x the target), and period 1 (a-hat moving from
        # a-hat(0)) has the largest k deviation.
        assert periods[0]["ratio_from"] == pytest.approx(20.0)
        assert [p["ratio_from"] for p in periods[1:]] == [p["t_start"] for p in periods[1:]]
        for p in periods:
            assert 1.0 < p["ratio"] < 1.3, (name, p["ratio"])
        assert periods[0]["max_deviation"]["k"] == max(p["max_deviation"]["k"] for p in periods)
    # The robust preset keeps a-hat in its box (the figure's series).
    with np.load(tmp_path / "soak-series.npz") as series:  # closed here, not at some later GC
        p, plain = series["robust_params"], series["plain_params"]
    box = written["runs"]["robust"]["scenario"]["controller"]
    assert np.all(p >= np.array(box["projection_min"]) - 1e-9) and np.all(p <= np.array(box["projection_max"]) + 1e-9)
    assert plain.shape[1] == 4
    md = (tmp_path / "soak.md").read_text()
    assert md.count("\n| 3 |") == 3 and "plain law" in md and "robust preset" in md  # all side by side, then each
    assert (
        "\n| 3 | "
        + f"{written['runs']['plain']['periods'][2]['true_stiffness_end']:.1f} | "
        + " / ".join(f"{written['runs'][n]['periods'][2]['ratio']:.4f}" for n in soak.RUNS)
        in md
    )
    assert report["runs"]["plain"]["periods"][2]["ratio"] == written["runs"]["plain"]["periods"][2]["ratio"]


def test_bad_options_are_refused_by_name(tmp_path, capsys) -> None:
    for args, word in (
        (["--period", "0"], "--period"),
        (["--period", "100", "--duration", "50"], "--period"),
        (["--settle", "-1"], "--settle"),
        (["--record-every", "0"], "--record-every"),
        (["--jobs", "0"], "--jobs"),
        (["--drift", "-1"], "plant.stiffness_drift"),
    ):
        assert (
            main(
                [
                    "soak",
                    "--out",
                    str(tmp_path / "x"),
                    "-q",
                    "--duration",
                    "50",
                    "--period",
                    "10",
                    "--settle",
                    "5",
                    *args,
                ]
            )
            == 2
        )
        err = capsys.readouterr().err
        assert err.startswith("skyreach: error: ") and word in err, (args, err)
    assert not (tmp_path / "x").exists()  # refused before anything is written


def test_stiffness_drift_key() -> None:
    assert skyreach.load_scenario("paper-10hz").get_key("plant.stiffness_drift") == 0.0
    cfg = skyreach.load_scenario("paper-10hz", ["plant.stiffness_drift=-0.25"]).to_config()
    assert cfg.plant.stiffness_drift == -0.25
    assert skyreach.Scenario.from_config(cfg).get_key("plant.stiffness_drift") == -0.25
    for bad in (-1.0, -3.0, 101.0, 1e300, math.nan):
        with pytest.raises(ValueError, match=r"^plant\.stiffness_drift: "):
            skyreach.simulate("paper-10hz", {"plant.stiffness_drift": bad, "simulation.duration": 0.01})
    # A stiffening drift that takes the plant past what the simulator integrates names the drift
    # when the plant without it is fine, and the plant's own key when it is not.
    fast = {"plant.natural_frequency_hz": 3e8, "simulation.duration": 0.01}
    skyreach.simulate("paper-10hz", fast)
    with pytest.raises(ValueError, match=r"^plant\.stiffness_drift: the plant's highest natural frequency at the end"):
        skyreach.simulate("paper-10hz", {**fast, "plant.stiffness_drift": 99.0})
    with pytest.raises(ValueError, match=r"^plant\.natural_frequency_hz: the plant's highest natural frequency"):
        skyreach.simulate("paper-10hz", {**fast, "plant.natural_frequency_hz": 3e9, "plant.stiffness_drift": 99.0})
    with pytest.raises(ValueError, match=r"^plant\.stiffness_drift: expected a number"):
        skyreach.load_scenario("paper-10hz", {"plant.stiffness_drift": "soft"})
