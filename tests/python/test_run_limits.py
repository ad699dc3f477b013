"""Counts from user numbers, the cost of a run, and stopping one (issue 8, classes 1, 5 and 9).

- Sample counts are formed and checked in floating point before any cast: a duration or a rate
  whose product wraps an integer is an error naming the key, not a segfault.
- The work (samples x substeps x DOF) and the memory of the records are bounded before anything is
  allocated, with a message that says how to shrink the run.
- Ctrl-C (SIGINT) stops a running simulation, and a controller's process(), within a fraction of a
  second.
"""

from __future__ import annotations

import _thread
import threading
import time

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
        ("simulation.duration=1e15", "simulation.duration", "more than 1e+08"),
        ("simulation.duration=1e308", "simulation.duration", "more than 1e+08"),
        ("controller.sample_rate_hz=1e308", "controller.sample_rate_hz", "the control rate is in Hz"),
        ("controller.sample_rate_hz=1e9", "controller.sample_rate_hz", "the control rate is in Hz"),
        ("simulation.substeps=100000", "simulation.substeps", "lower simulation.substeps"),
        ("simulation.memory_limit_gb=-1", "simulation.memory_limit_gb", "must be a number of GB"),
        ("plant.mass=1e308", "plant.mass", "beyond the range of a double"),
        ("plant.natural_frequency_hz=1e300", "plant.natural_frequency_hz", "beyond the range of a double"),
    ],
)
def test_counts_and_costs_are_checked_before_the_run(capsys: pytest.CaptureFixture[str], override: str, key: str,
                                                      says: str) -> None:
    err = _error(capsys, override)
    assert err.startswith(f"skyreach: error: {key}: "), err
    assert says in err


def test_the_work_bound_says_how_long_the_run_would_take(capsys: pytest.CaptureFixture[str]) -> None:
    err = _error(capsys, "simulation.substeps=100000")
    assert "2.5e+10 integration steps" in err and "about 50 min" in err


def test_the_memory_bound_counts_every_recorded_array(capsys: pytest.CaptureFixture[str]) -> None:
    cfg = skyreach.load_scenario().to_config()
    run = skyreach.simulate(None, {"simulation.duration": 0.01})
    recorded = sum(np.asarray(run[name]).nbytes for name in run if np.asarray(run[name]).ndim >= 1
                   and np.asarray(run[name]).shape[0] == run.samples)
    # The estimate is what the C++ result holds; the run's arrays (minus the few the Python layer
    # adds, such as the recorded motion) must not exceed it.
    assert recorded <= cfg.record_bytes(run.samples) * 1.0001
    assert recorded >= 0.9 * cfg.record_bytes(run.samples)
    # 0.01 GB = 10 MB: paper-10hz records ~190 B a sample, so 1 s (10^4 samples) fits and 10 s does not.
    err = _error(capsys, "simulation.memory_limit_gb=0.01", "simulation.duration=10")
    assert err.startswith("skyreach: error: simulation.duration: the records of 100000 samples"), err
    assert "more than the 0.01 GB limit (simulation.memory_limit_gb)" in err
    assert main(["simulate", "--set", "simulation.memory_limit_gb=0.01", "--set", "simulation.duration=1"]) == 0
    capsys.readouterr()


def test_a_recorded_motion_is_bounded_too() -> None:
    motion = np.zeros((200_000, 1))
    with pytest.raises(ValueError, match=r"^simulation\.duration: the records of 200000 samples"):
        skyreach.simulate(None, {"excitation.kind": "recorded", "simulation.memory_limit_gb": 0.001},
                          base_displacement=motion)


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
    with pytest.raises(KeyboardInterrupt):
        _core.simulate(cfg)
    stopped = time.perf_counter() - t0
    timer.join()
    assert stopped < 0.3 + STOP_WITHIN_S, f"stopped after {stopped:.2f} s"


def test_ctrl_c_stops_the_cli_with_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    timer = _interrupt_after(0.5)
    t0 = time.perf_counter()
    assert main(["simulate", "--set", "simulation.duration=2000"]) == 130
    stopped = time.perf_counter() - t0
    timer.join()
    err = capsys.readouterr().err.strip()
    assert err == "skyreach: interrupted", err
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
    assert np.mean(bounded["status"][bounded.engage_index:] == INPUT_FAULT) > 0.5
