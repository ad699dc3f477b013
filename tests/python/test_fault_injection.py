"""Issue 10, item 4 (simulator side): fault injection (``[[faults]]``, sim/faults.hpp) and the
per-fault report (skyreach.faults), on the built-in ``fault-injection`` scenario's rig (the robust
preset with the sensor-fault detectors on).

One shared run (``TABLE``: a fault of each kind, 15 s apart after 20 s fault-free) serves the tests
per kind: each fault is detected where its detector says, the output on every faulted sample is
the safe one, a-hat is held from detection to the fault's end, and the loop recovers (status ok
and the velocity error back within 2x its fault-free level) before the next fault. Its fault-free
first 20 s check the detection settings' margins: no detector fires on a healthy rig. The rest are
short runs (a few seconds of simulated time) and configuration errors.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skyreach
from skyreach import _core
from skyreach.cli import main
from skyreach.faults import REPORT_COLUMNS, FaultReport, fault_report
from skyreach.scenario import ScenarioError, load_scenario, parse_override

SPACING = 15.0  # s between faults: the recovery to 2x the fault-free level takes ~10-14 s
FIRST = 20.0  # s: the first fault (the rig has converged by then; engaged at 1 s)
# One fault of each kind, each detectable by its detector (the built-in scenario's gain and
# actuator entries are ones the law absorbs: tested below, undetected).
TABLE: list[dict[str, Any]] = [
    {"kind": "spike", "channel": "gap", "value": 5e-5},
    {"kind": "stuck", "channel": "geophone", "duration": 0.02},
    {"kind": "dropout", "channel": "gap", "duration": 0.02},
    {"kind": "bias", "channel": "gap", "duration": 0.02, "value": 1e-3},  # beyond full scale: clips
    {"kind": "gain", "channel": "geophone", "duration": 0.02, "value": 0.0},  # a dead geophone amplifier
    {"kind": "saturation", "channel": "gap", "duration": 0.02, "value": -1.0},  # the ADC at its lower rail
    {"kind": "saturation", "channel": "actuator", "duration": 3e-4, "value": 1.0},  # 3 samples at +10 V
    {"kind": "gain", "channel": "geophone", "duration": 0.02, "value": 0.5},  # half sensitivity
]
DETECTED = range(6)  # the entries a detector sees
# What detects each, and by when (s): the readings' jump by the slew test at once; a held or zero
# reading by the frozen test after frozen_samples (100) samples.
EXPECTED = [
    ("spike input", 0.0),
    ("frozen input", 0.0099),
    ("frozen input", 0.0099),
    ("spike input", 0.0),
    ("frozen input", 0.0099),
    ("spike input", 0.0),
]

SPIKE = {"kind": "spike", "channel": "gap", "start": 2.0, "value": 5e-5}


@pytest.fixture(scope="module")
def table_run() -> skyreach.Run:
    faults = [{**f, "start": FIRST + SPACING * i} for i, f in enumerate(TABLE)]
    return skyreach.simulate(
        "fault-injection",
        {"faults": faults, "simulation.record_dtype": "float32", "simulation.duration": FIRST + SPACING * len(TABLE)},
    )


@pytest.fixture(scope="module")
def report(table_run: skyreach.Run) -> FaultReport:
    rep = fault_report(table_run)
    print("\n" + rep.table())
    return rep


def _short(faults: list[dict[str, Any]], duration: float = 4.0, **extra: Any) -> skyreach.Run:
    return skyreach.simulate("fault-injection", {"faults": faults, "simulation.duration": duration, **extra})


# ---------------------------------------------------------------- per kind, on the shared run


@pytest.mark.parametrize("i", DETECTED, ids=lambda i: f"{TABLE[i]['kind']}-{TABLE[i]['channel']}")
def test_each_kind_is_detected_held_safe_and_recovers(report: FaultReport, table_run: skyreach.Run, i: int) -> None:
    status, latency = EXPECTED[i]
    first, end = int(report["first_sample"][i]), int(report["end_sample"][i])
    assert first == round((FIRST + SPACING * i) * 1e4)
    # Detected, by its detector, within its latency.
    assert report["detected_sample"][i] >= first
    assert report["detected_as"][i] == status
    assert report["latency"][i] <= latency + 1e-9
    # The output: the safe output (0) on every faulted sample up to the next fault, and every sample
    # from detection to the fault's end faulted; never beyond the actuator range.
    assert report["safe_output"][i] and report["faulted_fraction"][i] == 1.0
    u = np.asarray(table_run["control"])
    assert np.all(np.abs(u) <= 10.0)
    assert np.all(u[int(report["detected_sample"][i]) : end] == 0.0)
    # a-hat held from detection to the end: exactly (and not at all when detected at once).
    assert report["params_held"][i]
    if latency == 0.0:
        assert report["param_drift"][i] == 0.0 and np.all(report["param_change"][i] == 0.0)
    # Recovered before the next fault: status ok again once the slew test has caught up with the
    # reading's return (at most full scale / slew limit) and the recovery period (recovery_samples
    # at the safe output while the front end settles) is over, the error within the band.
    ctl = table_run.scenario["controller"]
    settle = ctl["recovery_samples"] / ctl["sample_rate_hz"]
    assert (
        report["status_recovery"][i] <= ctl["max_relative_displacement"] / ctl["max_displacement_slew"] + settle + 1e-3
    )
    assert 0.0 <= report["recovery"][i] < SPACING - report.window
    assert not report["tripped"][i]


def test_faults_the_law_absorbs_are_not_detected_and_recover(report: FaultReport) -> None:
    # 3 samples at the DAC's +10 V rail kick the platform (3 mN s), but no reading leaves its
    # plausible range or moves faster than its slew limit: the law itself brings it back.
    i = 6
    assert report["detected_sample"][i] == -1 and report["detected_as"][i] == ""
    assert 0.5 < report["max_abs_u"][i] < 10.0  # the law fights the kick, within the actuator range
    assert 0.0 < report["recovery"][i] < SPACING - report.window
    # A halved geophone for 20 ms: plausible readings, a-hat barely moves.
    i = 7
    assert report["detected_sample"][i] == -1
    assert report["param_drift"][i] < 0.01
    assert 0.0 <= report["recovery"][i] < SPACING - report.window


def test_the_fault_channel_and_the_injected_readings(table_run: skyreach.Run, report: FaultReport) -> None:
    code = np.asarray(table_run["fault"])
    want = np.zeros_like(code)
    for i in range(report.faults):
        want[int(report["first_sample"][i]) : int(report["end_sample"][i])] = i + 1
    assert np.array_equal(code, want)
    d = np.asarray(table_run["measured_relative_displacement"])[:, 0]
    g = np.asarray(table_run["measured_velocity"])[:, 0]
    span = [slice(int(a), int(b)) for a, b in zip(report["first_sample"], report["end_sample"], strict=True)]
    full_gap = 10.0 / 2e4  # the ADC's range over the gap sensor's gain
    assert np.all(g[span[1]] == g[span[1].start])  # stuck
    assert np.all(d[span[2]] == 0.0) and np.all(g[span[4]] == 0.0)  # dropout, gain 0
    assert np.all(d[span[3]] == np.float32((10.0 - 20.0 / 65536) / 2e4))  # +1 mm: the upper end code
    assert np.all(d[span[5]] == np.float32(-full_gap))  # the lower rail
    applied = np.asarray(table_run["applied_control"])[:, 0]
    assert np.all(applied[span[6]] == np.float32(10.0 - 20.0 / 16384))  # the DAC's upper end code


def test_no_detector_fires_on_the_healthy_rig(table_run: skyreach.Run) -> None:
    """The detection settings against the fault-free first 20 s (engaged from 1 s): nothing is
    detected, and each threshold keeps the margin fault-injection.toml states."""
    sc = table_run.scenario
    ctl = sc["controller"]
    fs, k0, k1 = 1e4, 0, round(FIRST * 1e4)
    status = np.asarray(table_run["status"])[k0:k1]
    assert not np.any([_core.is_fault(_core.StepStatus(int(s))) for s in np.unique(status)])
    d = np.asarray(table_run["measured_relative_displacement"], dtype=float)[k0:k1, 0]
    g = np.asarray(table_run["measured_velocity"], dtype=float)[k0:k1, 0]

    def longest_repeat(x: np.ndarray) -> int:
        same = np.concatenate(([0], (x[1:] == x[:-1]).astype(int), [0]))
        edges = np.flatnonzero(np.diff(same))
        return int(np.max(edges[1::2] - edges[::2])) + 1 if edges.size else 1

    def window_ranges(x: np.ndarray, w: int) -> np.ndarray:
        m = x.size // w
        return np.ptp(x[: m * w].reshape(m, w), axis=1)

    w = ctl["disconnect_samples"]
    assert ctl["frozen_samples"] >= 5 * max(longest_repeat(d), longest_repeat(g))
    assert ctl["max_displacement_slew"] >= 5 * np.max(np.abs(np.diff(d))) * fs
    # The geophone's limit is the actuator's authority on the platform: the law's own transients
    # may approach it (the fault-free run's fastest change is far below).
    authority = 10.0 * 1.0 / sc["plant"]["mass"]
    assert ctl["max_geophone_slew"] >= authority and np.max(np.abs(np.diff(g))) * fs < 0.1 * authority
    assert ctl["disconnect_geophone_range"] <= 0.25 * np.min(window_ranges(g, w))
    assert ctl["disconnect_gap_range"] < np.median(window_ranges(d, w)) / 5
    assert np.max(np.abs(d)) < 0.5 * ctl["max_relative_displacement"]
    assert np.max(np.abs(g)) < 0.6 * ctl["max_geophone_velocity"]
    assert ctl["max_relative_displacement"] == 10.0 / sc["sensors"]["gap_gain"]
    assert ctl["max_geophone_velocity"] == 10.0 / sc["sensors"]["geophone_gain"]


# ---------------------------------------------------------------- short runs


def test_a_disconnected_geophone_is_detected_by_its_window() -> None:
    # With the frozen test off, a geophone that reads 0 while the gap moves is caught by the
    # disconnection window (200 samples): at the end of the first whole window inside the fault.
    run = _short(
        [{"kind": "dropout", "channel": "geophone", "start": 3.0, "duration": 0.1}], **{"controller.frozen_samples": 0}
    )
    rep = fault_report(run, band=1e-3)
    assert rep["detected_as"][0] == "geophone disconnected"
    assert 0.0 < rep["latency"][0] <= 2 * 200 / 1e4
    assert rep["safe_output"][0] and rep["params_held"][0]


def test_a_long_actuator_burst_trips_the_law_and_the_platform_stays_bounded() -> None:
    # 1 ms at +10 V (10 mN s) sends the geophone beyond its full scale: clipped, every faulted
    # sample at the safe output, and after disengage_after_faults faulted samples in a row the law
    # disengages itself: the platform rings down passively.
    run = _short(
        [{"kind": "saturation", "channel": "actuator", "start": 2.0, "duration": 1e-3, "value": 1.0}],
        duration=6.0,
        **{"controller.disengage_after_faults": 500},
    )
    rep = fault_report(run, band=1e-3)
    assert rep["detected_sample"][0] >= 20000 and rep["latency"][0] < 0.005
    assert rep["safe_output"][0] and rep["tripped"][0]
    assert math.isnan(rep["recovery"][0])  # disengaged: the law does not come back by itself
    status = np.asarray(run["status"])
    assert np.all(status[-10000:] == int(_core.StepStatus.DISENGAGED))
    assert np.all(np.asarray(run["control"])[-10000:] == 0.0)
    assert np.max(np.abs(np.asarray(run["platform_velocity"])[-10000:])) < 0.01  # ringing down, bounded


def test_hold_last_output_is_the_last_good_one() -> None:
    run = _short(
        [{"kind": "stuck", "channel": "gap", "start": 2.0, "duration": 0.05}],
        **{"controller.fault_output": "hold_last"},
    )
    rep = fault_report(run, band=1e-3)
    det = int(rep["detected_sample"][0])
    u = np.asarray(run["control"])[:, 0]
    assert rep["safe_output"][0] and u[det - 1] != 0.0 and np.all(u[det:20500] == u[det - 1])


def test_without_faults_the_run_is_unchanged() -> None:
    a = skyreach.simulate("fault-injection", {"faults": [], "simulation.duration": 0.5})
    b = skyreach.simulate("fault-injection", {"faults": [{**SPIKE, "start": 0.4}], "simulation.duration": 0.5})
    for c in ("measured_relative_displacement", "control", "params"):
        assert np.array_equal(np.asarray(a[c])[:4000], np.asarray(b[c])[:4000]), c
    assert not np.array_equal(
        np.asarray(a["measured_relative_displacement"]), np.asarray(b["measured_relative_displacement"])
    )
    assert not np.any(np.asarray(a["fault"]))
    assert "faults" not in json.loads(a.config_json)


# ---------------------------------------------------------------- the built-in scenario


def test_fault_injection_is_the_robust_preset_with_detection() -> None:
    fi, robust = load_scenario("fault-injection"), load_scenario("robust")
    detection = {
        "max_relative_displacement",
        "max_geophone_velocity",
        "clip_samples",
        "clip_fraction",
        "frozen_samples",
        "max_displacement_slew",
        "max_geophone_slew",
        "disconnect_samples",
        "disconnect_geophone_range",
        "disconnect_gap_range",
        "disengage_after_faults",
        "recovery_samples",
    }
    for section in ("plant", "sensors", "excitation"):
        assert fi[section] == robust[section], section
    differ = {
        k
        for k in set(fi["controller"]) | set(robust["controller"])
        if fi["controller"].get(k) != robust["controller"].get(k)
    }
    assert differ <= detection and {"clip_samples", "frozen_samples", "disconnect_samples"} <= differ
    assert sorted(f["kind"] for f in fi.faults) == sorted(["dropout", "stuck", "spike", "bias", "gain", "saturation"])
    starts = [f["start"] for f in fi.faults]
    assert starts == sorted(starts) and np.all(np.diff(starts) >= SPACING)
    assert fi["simulation"]["duration"] >= starts[-1] + SPACING


# ---------------------------------------------------------------- scenario layer


def test_faults_round_trip_through_toml_json_and_the_config(tmp_path: Path) -> None:
    sc = load_scenario("fault-injection")
    path = tmp_path / "fi.toml"
    path.write_text(sc.to_toml())
    assert "[[faults]]" in sc.to_toml()
    assert load_scenario(path) == sc
    assert skyreach.Scenario.from_json(sc.to_json()) == sc
    cfg = sc.to_config()
    assert [f.kind for f in cfg.faults] == [f["kind"] for f in sc.faults]
    assert cfg.faults[0].duration == 1e-4 and cfg.fault_spans()[0] == (200000, 200001)  # a spike: one sample
    again = skyreach.Scenario.from_config(cfg).to_config()
    assert [(f.kind, f.channel, f.index, f.start, f.duration, f.value) for f in again.faults] == [
        (f.kind, f.channel, f.index, f.start, f.duration, f.value) for f in cfg.faults
    ]


def test_set_replaces_the_table_or_edits_one_field() -> None:
    key, value = parse_override('faults=[{kind="spike", channel="gap", start=8.0, value=5e-5}]')
    assert key == "faults" and value[0]["kind"] == "spike"
    sc = load_scenario("fault-injection", ["faults[1].start=36.5", "faults[1].channel=gap"])
    assert sc.faults[1]["start"] == 36.5 and sc.faults[1]["channel"] == "gap"
    assert load_scenario(None, ['faults=[{kind="stuck", channel="gap", start=1.0, duration=0.1}]']).faults == [
        {"kind": "stuck", "channel": "gap", "start": 1.0, "duration": 0.1}
    ]
    assert load_scenario("fault-injection", ["faults=[]"]).faults == []


ERRORS = [
    ({"faults": [{**SPIKE, "valeu": 1.0}]}, "faults[0].valeu", "did you mean 'faults[0].value'"),
    ({"faults": [SPIKE, {**SPIKE, "start": "soon"}]}, "faults[1].start", "expected a number"),
    ({"faults": [{"channel": "gap", "start": 1.0}]}, "faults[0].kind", "missing"),
    ({"faults": [{"kind": "drift", "channel": "gap", "start": 1.0}]}, "faults[0].kind", "expected one of"),
    ({"faults": [{"kind": "stuck", "channel": "gap", "start": 1.0}]}, "faults[0].duration", "missing"),
    (
        {"faults": [{"kind": "bias", "channel": "gap", "start": 1.0, "duration": 0.1}]},
        "faults[0].value",
        "needs its offset in m",
    ),
    (
        {"faults": [{"kind": "stuck", "channel": "gap", "start": 1.0, "duration": 0.1, "value": 1.0}]},
        "faults[0].value",
        "takes no value",
    ),
    ({"faults": [{**SPIKE, "index": 1}]}, "faults[0].index", "DOF 0..0"),
    ({"faults": [{**SPIKE, "index": -1}]}, "faults[0].index", ">= 0"),
    ({"faults": {"kind": "spike"}}, "faults", "array of tables"),
    ({"faults": [3.0]}, "faults[0]", "table of keys"),
    ({"faults[2].start": 1.0}, "faults[2].start", "has no faults"),
    ({"faults[0].colour": 1.0, "faults": [SPIKE]}, "faults[0].colour", "unknown key"),
]


@pytest.mark.parametrize(("overrides", "key", "words"), ERRORS, ids=[e[1] + "-" + e[2].split()[0] for e in ERRORS])
def test_scenario_errors_name_the_entry_and_field(overrides: dict[str, Any], key: str, words: str) -> None:
    with pytest.raises(ScenarioError) as e:
        load_scenario(None, overrides)
    assert e.value.key == key and words in str(e.value), str(e.value)


CORE_ERRORS = [
    ([{**SPIKE, "duration": 2e-4}], "faults[0].duration", "one control sample"),
    ([{"kind": "dropout", "channel": "gap", "start": 1.0, "duration": 0.0}], "faults[0].duration", "> 0"),
    (
        [{"kind": "dropout", "channel": "gap", "start": 1.00002, "duration": 2e-5}],
        "faults[0].duration",
        "covers no control sample",
    ),
    ([{"kind": "dropout", "channel": "gap", "start": 5.0, "duration": 0.1}], "faults[0].start", "end of the run"),
    ([{"kind": "dropout", "channel": "gap", "start": -1.0, "duration": 0.1}], "faults[0].start", ">= 0"),
    (
        [{"kind": "saturation", "channel": "actuator", "start": 1.0, "duration": 0.1, "value": 0.5}],
        "faults[0].value",
        "+1",
    ),
    (
        [{"kind": "gain", "channel": "gap", "start": 1.0, "duration": 0.1, "value": math.inf}],
        "faults[0].value",
        "finite",
    ),
    (
        [
            {"kind": "stuck", "channel": "gap", "start": 1.0, "duration": 0.5},
            {"kind": "bias", "channel": "geophone", "start": 1.2, "duration": 0.5, "value": 1e-4},
            {"kind": "dropout", "channel": "gap", "start": 1.4, "duration": 0.1},
        ],
        "faults[2].start",
        "overlaps faults[0]",
    ),
]


@pytest.mark.parametrize(
    ("faults", "key", "words"), CORE_ERRORS, ids=[e[1] + "-" + e[2].split()[0] for e in CORE_ERRORS]
)
def test_core_errors_name_the_entry_and_field(faults: list[dict[str, Any]], key: str, words: str) -> None:
    with pytest.raises(ValueError) as e:
        skyreach.simulate(None, {"faults": faults, "simulation.duration": 2.0})
    assert str(e.value).startswith(key + ": ") and words in str(e.value), str(e.value)


# ---------------------------------------------------------------- the report and the CLI


def test_report_columns_and_errors(tmp_path: Path) -> None:
    run = _short([SPIKE], duration=4.0)
    rep = fault_report(run, band=1e-3)
    assert list(rep) == list(REPORT_COLUMNS) and rep.faults == 1 and rep["param_change"].shape == (1, 4)
    # Detected at once; ok again after the recovery period (recovery_samples at the safe output;
    # the zero output's own transient, the law's force removed at once, clips the readings again
    # within it and restarts it once or twice), the error within the band soon after.
    settle = run.scenario["controller"]["recovery_samples"] / 1e4
    assert rep["detected_sample"][0] == 20000
    assert settle <= rep["status_recovery"][0] <= rep["recovery"][0] < settle + 0.5
    assert rep.rows()[0]["kind"] == "spike" and "spike input" in rep.table()
    with pytest.raises(ValueError, match="record_every = 1"):
        fault_report(run.decimated(10))
    with pytest.raises(ValueError, match="does not record status"):
        fault_report(run.decimated(1, record=["control", "params", "platform_velocity", "target_velocity"]))
    with pytest.raises(ValueError, match="^band: "):
        fault_report(run, band=-1.0)
    with pytest.raises(ValueError, match="^window: "):
        fault_report(run, window=math.nan)
    with pytest.raises(ValueError, match="no injected faults"):
        fault_report(_short([], duration=1.0))
    early = _short([{**SPIKE, "start": 1.5}], duration=2.0)
    with pytest.raises(ValueError, match="^band: the 1 s before the first fault"):
        fault_report(early)  # engaged at 1 s: no fault-free reference second


def test_cli_faults_prints_the_report(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out_path = tmp_path / "run.npz"
    argv = [
        "faults",
        "fault-injection",
        "--set",
        "simulation.duration=3.0",
        "--set",
        'faults=[{kind="spike", channel="gap", start=2.0, value=5e-5}]',
        "--out",
        str(out_path),
        "-q",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "spike input" in out and "recovery:" in out and "spike      gap[0]" in out
    assert main(["faults", str(out_path)]) == 0  # the saved run, as recorded
    assert capsys.readouterr().out.splitlines()[1:] == out.splitlines()[1:]
    assert main(["faults", "paper-10hz", "--set", "simulation.duration=1.0", "-q"]) == 2
    assert "no injected faults" in capsys.readouterr().err
    assert main(["faults", "--set", "faults[0].duration=-1", "-q"]) == 2
    assert "faults[0].duration" in capsys.readouterr().err
    assert main(["keys", "faults"]) == 0
    keys_out = capsys.readouterr().out
    assert "[[faults]]" in keys_out and all(f"  {k} " in keys_out for k in ("kind", "channel", "start", "value"))
