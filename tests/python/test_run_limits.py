"""Counts from user numbers, the cost of a run, and stopping one (issue 8, classes 1, 5 and 9).

- Sample counts are formed and checked in floating point before any cast: a duration or a rate
  whose product wraps an integer is an error naming the key, not a segfault.
- The work (samples x substeps x DOF) is bounded before anything is allocated, with a message that
  says how to shrink the run; records beyond the memory bound go to disk as the run goes, and a
  disk without room for them is refused before the run.
- Ctrl-C (SIGINT) stops a running simulation, and a controller's process(), within a fraction of a
  second; the simulation keeps the samples simulated so far.
"""

from __future__ import annotations

import _thread
import re
import shutil
import signal
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import skyreach
from skyreach import _core
from skyreach.cli import main


def _error(capsys: pytest.CaptureFixture[str], *sets: str) -> str:
    argv = ["simulate"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    return err


@pytest.mark.parametrize(
    ("override", "key", "says"),
    [
        ("simulation.duration=1e-12", "simulation.duration", "a run needs at least 2"),
        ("simulation.duration=1e-300", "simulation.duration", "a run needs at least 2"),
        ("simulation.duration=1e15", "simulation.duration", "more than 1e+10"),
        ("simulation.duration=1e308", "simulation.duration", "more than 1e+10"),
        ("controller.sample_rate_hz=1e308", "controller.sample_rate_hz", "the control rate is in Hz"),
        ("controller.sample_rate_hz=1e9", "controller.sample_rate_hz", "the control rate is in Hz"),
        ("simulation.integrator=rk4 simulation.substeps=100000", "simulation.substeps", "lower simulation.substeps"),
        ("simulation.memory_limit_gb=-1", "simulation.memory_limit_gb", "must be a number of GB"),
        ("plant.mass=1e308", "plant.mass", "beyond the range of a double"),
        ("plant.natural_frequency_hz=1e300", "plant.natural_frequency_hz", "beyond the range of a double"),
    ],
)
def test_counts_and_costs_are_checked_before_the_run(
    capsys: pytest.CaptureFixture[str], override: str, key: str, says: str
) -> None:
    err = _error(capsys, *override.split())
    assert err.startswith(f"skyreach: error: {key}: "), err
    assert says in err


def test_the_work_bound_says_how_long_the_run_would_take(capsys: pytest.CaptureFixture[str]) -> None:
    err = _error(capsys, "simulation.integrator=rk4", "simulation.substeps=100000")
    assert "2.5e+10 integration steps" in err and "about 50 min" in err


def test_the_memory_bound_counts_every_recorded_array() -> None:
    cfg = skyreach.load_scenario().to_config()
    run = skyreach.simulate(None, {"simulation.duration": 0.01})
    recorded = sum(np.asarray(run[name]).nbytes for name in run.channels)
    # The estimate is what the simulator stores: exactly the recorded channels' bytes.
    assert recorded == cfg.record_bytes(run.samples)
    assert run.record_dir is None
    small = skyreach.load_scenario(
        None, {"simulation.record_every": 10, "simulation.record": ["params"], "simulation.record_dtype": "float32"}
    ).to_config()
    assert small.record_bytes(100) == 10 * (8 + 4 * 4)  # 10 rows of t (float64) and 4 float32 parameters


def test_records_beyond_the_memory_bound_go_to_disk(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # 0.01 GB = 10 MB: paper-10hz records ~190 B a sample, so 1 s (10^4 samples) fits and 10 s does
    # not: its records are written to a fresh directory under the temporary folder as the run goes.
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # this test's temporary folder
    over = {"simulation.memory_limit_gb": 0.01, "simulation.duration": 10.0, "simulation.engage_at": 1.0}
    run = skyreach.simulate(None, over)
    try:
        assert run.record_dir is not None and run.record_dir.parent == tmp_path
        assert run.record_dir.name.startswith("skyreach-run-")
        assert isinstance(run["platform_velocity"], np.memmap)
        assert f"records    {run.record_dir}" in run.summary()
        ref = skyreach.simulate(None, {**over, "simulation.memory_limit_gb": 0.0})
        assert ref.record_dir is None and ref.channels == run.channels
        for name in ref.channels:
            assert np.array_equal(run[name], ref[name]), name
        # A recorded motion whose records do not fit goes the same way.
        motion = np.zeros((200_000, 1))
        rec = skyreach.simulate(
            None,
            {"excitation.kind": "recorded", "simulation.memory_limit_gb": 0.001, "simulation.engage_at": -1.0},
            base_displacement=motion,
        )
        assert rec.record_dir is not None and rec.samples == 200_000
        shutil.rmtree(rec.record_dir)
    finally:
        shutil.rmtree(run.record_dir)


def test_a_disk_without_room_is_refused_before_the_run(tmp_path: Path) -> None:
    # 1e10 samples (the most a run may have) of every channel: about 1.9 TB.
    cfg = skyreach.load_scenario(None, {"simulation.duration": 1e6}).to_config()
    need = cfg.record_bytes(cfg.samples)
    if shutil.disk_usage(tmp_path).free >= need:  # pragma: no cover - a disk of over 1.9 TB free
        pytest.skip("this disk has room for 1.9 TB of records")
    t0 = time.perf_counter()
    assert 1.8e12 < need < 2e12
    with pytest.raises(
        ValueError,
        match=rf"^record_dir: the records need {re.escape(f'{need / 1e9:.3g}')} GB but "
        rf"{tmp_path / 'r'} has only [\d.]+ GB free",
    ):
        skyreach.simulate(cfg, record_dir=tmp_path / "r")
    assert time.perf_counter() - t0 < 5.0  # refused, not run
    assert not (tmp_path / "r").exists()
    # Without record_dir the same run does not fit in memory either, and the temporary folder has no
    # room: one error says both.
    with pytest.raises(
        ValueError,
        match=r"^simulation\.duration: the records of 1e\+10 samples need .* memory limit"
        r".* free in ",
    ):
        skyreach.simulate(cfg)


def test_a_record_dir_must_be_new_or_empty(tmp_path: Path) -> None:
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match=rf"^record_dir: {tmp_path / 'full'} is not empty; give a new or empty"):
        skyreach.simulate(None, {"simulation.duration": 0.01}, record_dir=tmp_path / "full")
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match=r"^record_dir: .* exists and is not a directory"):
        skyreach.simulate(None, {"simulation.duration": 0.01}, record_dir=tmp_path / "file")
    with pytest.raises(TypeError, match=r"^record_dir: expected a directory path"):
        skyreach.simulate(None, {"simulation.duration": 0.01}, record_dir=3)  # type: ignore[arg-type]


@pytest.fixture(autouse=True)
def _sigint_raises() -> object:
    # Python installs its KeyboardInterrupt handler only if SIGINT was not ignored at start-up, and a
    # shell ignores SIGINT in a background job (`cmd &` without job control): these tests are about
    # what Ctrl-C does at a terminal, so they install that handler whatever launched them.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _interrupt_after(seconds: float) -> threading.Timer:
    # What Ctrl-C does: the main thread's SIGINT handler raises KeyboardInterrupt.
    timer = threading.Timer(seconds, _thread.interrupt_main)
    timer.start()
    return timer


# Generous on a loaded 2-core machine; the loops check every 4096 samples, a few milliseconds.
STOP_WITHIN_S = 1.0


def test_ctrl_c_stops_a_simulation() -> None:
    cfg = skyreach.load_scenario(None, ["simulation.duration=2000"]).to_config()  # ~30 s of wall time
    timer = _interrupt_after(0.3)
    t0 = time.perf_counter()
    result = _core.simulate(cfg)  # the rows so far, not an exception: they can still be kept
    stopped = time.perf_counter() - t0
    timer.join()
    assert stopped < 0.3 + STOP_WITHIN_S, f"stopped after {stopped:.2f} s"
    assert result["interrupted"] and 0 < result["completed_samples"] < result["samples"] == cfg.samples
    assert result["completed_samples"] == result["t"].shape[0] == result["params"].shape[0]
    # skyreach.simulate raises a KeyboardInterrupt that carries the partial run.
    timer = _interrupt_after(0.3)
    with pytest.raises(skyreach.RunInterrupted) as info:
        skyreach.simulate(cfg)
    timer.join()
    part = info.value.run
    assert isinstance(info.value, KeyboardInterrupt) and part.interrupted
    assert 0 < part.samples < part.planned_samples == cfg.samples and part.rows == part.samples
    assert str(info.value) == f"interrupted after {part.samples} of {cfg.samples} samples"
    assert np.array_equal(part["t"], np.arange(part.rows) * (1.0 / 1e4))  # t_k = k T


def test_ctrl_c_stops_the_cli_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    timer = _interrupt_after(0.5)
    t0 = time.perf_counter()
    assert main(["simulate", "--set", "simulation.duration=2000"]) == 130
    stopped = time.perf_counter() - t0
    timer.join()
    err = capsys.readouterr().err.strip()
    assert re.fullmatch(
        r"skyreach: interrupted after \d+ of 20000000 samples \([\d.]+ of 2000 s simulated\); "
        r"nothing saved \(give --out to keep a partial run\)",
        err,
    ), err
    assert stopped < 0.5 + STOP_WITHIN_S + 1.0, f"stopped after {stopped:.2f} s"  # + scenario loading


def test_ctrl_c_stops_a_controller_process() -> None:
    ctl = _core.Controller(_core.ControllerConfig())
    rows = np.zeros((20_000_000, 1))  # ~10 s of process() at ~0.5 us a row
    timer = _interrupt_after(0.3)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        ctl.process(rows, rows, 0)
    stopped = time.perf_counter() - t0
    timer.join()
    assert stopped < 0.3 + STOP_WITHIN_S, f"stopped after {stopped:.2f} s"


INPUT_FAULT = int(_core.StepStatus.INPUT_FAULT)


def test_the_simulator_bounds_the_inputs_by_what_the_adc_can_deliver() -> None:
    short = {"simulation.duration": 0.5, "simulation.engage_at": 0.1}
    # A gap channel 1000x too sensitive clips its ADC on most samples: a clipped reading is still a
    # reading the ADC can deliver (adc_range / gap_gain), so it is not an input fault.
    clipped = skyreach.simulate(None, {**short, "sensors.gap_gain": 2e7})
    assert np.mean(np.abs(clipped["measured_relative_displacement"]) >= 0.999 * 10.0 / 2e7) > 0.5
    assert not np.any(clipped["status"] == INPUT_FAULT)
    # A bound set below the motion (the 10 Hz base moves 5 um) refuses those samples.
    bounded = skyreach.simulate(None, {**short, "controller.max_relative_displacement": 1e-6})
    assert np.mean(bounded["status"][bounded.engage_index :] == INPUT_FAULT) > 0.5
