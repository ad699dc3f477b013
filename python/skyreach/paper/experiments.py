"""Running the experiments of ``skyreach paper``: each one a built-in scenario with overrides,
simulated in C++, ``jobs`` at a time."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from .. import _core
from ..scenario import load_scenario
from ..simulation import Run, simulate
from .settings import EXPERIMENTS, FULL_RECORD, Experiment, PaperSettings

__all__ = ["check_full_records", "experiment_overrides", "run_experiments"]

#: The channels the metrics read.
NEEDED_CHANNELS = ("t", "platform_velocity", "target_velocity", "base_velocity", "params", "sigma", "control")


def experiment_overrides(exp: Experiment, s: PaperSettings) -> dict[str, Any]:
    """The scenario overrides of one experiment: its durations, then its own overrides; the fixed-gain
    baseline's a-hat(0) is the plant's true parameters times (1 + ``fixed_gain_error``)."""
    duration = s.small_p_duration if exp.small_p else s.sine_duration if exp.kind == "sine" else s.random_duration
    o: dict[str, Any] = {"simulation.duration": duration, "simulation.engage_at": s.engage_at}
    o.update(exp.overrides)
    if exp.fixed_gain:
        plant = load_scenario(exp.scenario).to_config().plant
        true = [float(plant.K[0, 0]), float(plant.C[0, 0]), float(plant.M[0, 0]), float(plant.friction[0])]
        o["controller.initial_estimates"] = [(1.0 + s.fixed_gain_error) * v for v in true]
    return o


def run_experiments(
    settings: PaperSettings, jobs: int = 2, progress: Callable[[str], None] | None = None
) -> dict[str, Run]:
    """Simulates every experiment (``jobs`` at a time: the C++ runs release the GIL), every sample
    of every channel in float64 (what the analysis needs). Ctrl-C stops the runs in progress
    (``_core.stop_all_runs()``) and cancels the others."""
    total = len(EXPERIMENTS)
    done = 0

    def one(exp: Experiment) -> tuple[str, Run]:
        return exp.key, simulate(exp.scenario, {**experiment_overrides(exp, settings), **FULL_RECORD})

    runs: dict[str, Run] = {}
    pool = ThreadPoolExecutor(max_workers=max(1, jobs))
    try:
        for key, run in pool.map(one, EXPERIMENTS):
            done += 1
            runs[key] = run
            if progress is not None:
                progress(f"[{done:2d}/{total}] {key:<24} {run.duration:5.1f} s simulated in {run.wall_time:5.2f} s")
    except KeyboardInterrupt:
        pool.shutdown(wait=False, cancel_futures=True)
        _core.stop_all_runs()  # the runs in the worker threads see no Ctrl-C of their own
        raise
    finally:
        pool.shutdown(wait=True)
    return runs


def check_full_records(runs: Mapping[str, Run]) -> None:
    """The metrics read every sample at the control rate: refuse decimated or partial records."""
    for key, run in runs.items():
        missing = [c for c in NEEDED_CHANNELS if c not in run]
        if run.record_every != 1 or missing or run.interrupted:
            why = (
                f"record_every = {run.record_every}"
                if run.record_every != 1
                else f"no {', '.join(missing)}"
                if missing
                else "interrupted"
            )
            raise ValueError(
                f"runs[{key!r}]: the paper's analysis needs every sample of every channel ({why}); "
                "simulate with simulation.record_every = 1 and simulation.record = []"
            )
