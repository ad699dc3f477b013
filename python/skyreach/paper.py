"""``skyreach paper``: the paper's section III experiments in simulation, with baselines.

Every run is a built-in scenario with overrides (:data:`EXPERIMENTS`), simulated in C++; every number
is computed by the C++ analysis functions (:mod:`skyreach.analysis`); this module only chooses the
windows, collects the numbers into one JSON-ready dictionary and hands it to the figures
(:mod:`skyreach.paper_figures`) and the report (:mod:`skyreach.paper_report`).

Definitions used throughout (also written into the report):

- *10 Hz ratio*: the amplitude of the least-squares 10 Hz fit of the platform velocity over a window,
  divided by that of the ideal skyhook's (or the base's) over the same window.
- *converged window*: the last ``converged_window`` seconds of a run.
- *high-passed*: both velocities through the same fourth-order high-pass at ``highpass_hz`` (two
  sections s^2 / (s^2 + 2 zeta w s + w^2), zeta 0.7, run over the whole record in C++). It removes
  the slow transient of the dynamics on the manifold (its 0.77 Hz, zeta 0.1 pole pair, excited at
  engagement) from the 10 Hz comparisons; the same filter on both signals leaves their 10 Hz ratio
  unchanged.
- *tracking error*: rms of (platform velocity - ideal skyhook velocity) over the converged window,
  relative to the rms of the skyhook velocity there; for 10 Hz runs both high-passed, and also
  unfiltered ("all frequencies").
- *settling time*: time from engagement until the 10 Hz ratio to the skyhook of the high-passed
  velocities, fitted over consecutive ``settling_window``-s windows, enters
  ``1 +/- settling_tolerance`` and stays there.
- *transmissibility*: the H1 estimate Pxy/Pxx from base to platform displacement (Welch, Hann,
  ``nperseg`` samples, 50 % overlap) over the converged part of a random-excitation run.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import analysis
from .scenario import load_scenario
from .simulation import Run, simulate

__all__ = ["EXPERIMENTS", "Experiment", "PaperSettings", "run_experiments", "compute_results", "main_paper"]


@dataclass(frozen=True)
class PaperSettings:
    """Durations and analysis windows; ``quick`` shortens the runs for tests."""

    quick: bool = False
    sine_duration: float = 25.0
    random_duration: float = 65.0
    small_p_duration: float = 60.0
    engage_at: float = 5.0
    converged_window: float = 10.0   # s at the end of a sine run
    highpass_hz: float = 5.0         # high-pass of the 10 Hz comparisons (see the module docstring)
    random_converged_from: float = 10.0  # s after engagement: the random runs' analysis starts here
    settling_window: float = 0.5     # s per 10 Hz fit
    settling_tolerance: float = 0.05  # on the 10 Hz ratio to the skyhook
    estimate_tolerance: float = 0.05  # k-hat within 5 % of its final value
    pe_window: float = 2.0           # s, eq. (14)
    pe_count: int = 4
    nperseg: int = 16384             # Welch segment: 1.64 s at 10 kHz, 0.61 Hz bins
    band: tuple[float, float] = (2.0, 30.0)  # Hz, transmissibility comparison band
    fixed_gain_error: float = 0.2    # the fixed-gain controller's parameters are (1 + this) x true
    zoom: tuple[float, float] = (0.0, 0.3)  # s, offset of Fig. 5/6 zoom from the converged window start

    @staticmethod
    def of(quick: bool) -> PaperSettings:
        if not quick:
            return PaperSettings()
        return PaperSettings(quick=True, sine_duration=16.0, random_duration=30.0, small_p_duration=30.0,
                             engage_at=2.0, converged_window=5.0, random_converged_from=8.0, pe_count=2)

    def to_dict(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class Experiment:
    """One simulation: a built-in scenario and overrides (dotted keys, values)."""

    key: str
    label: str
    scenario: str
    kind: str  # "sine" or "random": which durations apply
    overrides: Mapping[str, Any] = field(default_factory=dict)
    #: True: the fixed-gain baseline, whose a-hat(0) is set from the plant's true parameters.
    fixed_gain: bool = False
    small_p: bool = False


_MRAC = {"controller.law": "model_reference"}
_REALISTIC_BASE = {"sensors.base_sensor": "band_limited"}
_PASSIVE = {"simulation.engage_at": -1.0}
_FIXED = {"controller.adaptation": False}

#: Every run of ``skyreach paper``.
EXPERIMENTS: tuple[Experiment, ...] = (
    Experiment("sine", "model-reaching", "paper-10hz", "sine"),
    Experiment("sine_no_friction", "model-reaching, no friction term", "paper-10hz", "sine",
               {"controller.friction_term": False}),
    Experiment("sine_small_p", "model-reaching, P / 10", "paper-small-p", "sine", small_p=True),
    Experiment("sine_realistic_base", "model-reaching, band-limited base sensor configured", "paper-10hz", "sine",
               _REALISTIC_BASE),
    Experiment("sine_mrac_ideal", "model-reference, ideal base sensor", "paper-10hz", "sine", _MRAC),
    Experiment("sine_mrac_realistic", "model-reference, band-limited base sensor", "paper-10hz", "sine",
               {**_MRAC, **_REALISTIC_BASE}),
    Experiment("sine_passive", "passive (control off)", "paper-10hz", "sine", _PASSIVE),
    Experiment("sine_fixed", "fixed-gain skyhook, +20 % parameters", "paper-10hz", "sine", _FIXED, fixed_gain=True),
    Experiment("random", "model-reaching", "paper-random", "random"),
    Experiment("random_mrac_ideal", "model-reference, ideal base sensor", "paper-random", "random", _MRAC),
    Experiment("random_mrac_realistic", "model-reference, band-limited base sensor", "paper-random", "random",
               {**_MRAC, **_REALISTIC_BASE}),
    Experiment("random_passive", "passive (control off)", "paper-random", "random", _PASSIVE),
    Experiment("random_fixed", "fixed-gain skyhook, +20 % parameters", "paper-random", "random", _FIXED,
               fixed_gain=True),
    # Persistent excitation only: random base motion reaching below the 1.68 Hz corner of
    # K-bar s / (s + C-bar), where the stiffness and mass columns of Y part.
    Experiment("broadband", "model-reaching, random base motion 0.3-20 Hz", "paper-random", "random",
               {"excitation.band_low_hz": 0.3, "excitation.band_high_hz": 20.0}),
)

#: The baselines compared side by side, in report order (suffix of the experiment keys).
BASELINES: tuple[tuple[str, str], ...] = (
    ("", "model-reaching (this library)"),
    ("_mrac_ideal", "model-reference, ideal base sensor"),
    ("_mrac_realistic", "model-reference, band-limited base sensor"),
    ("_fixed", "fixed-gain skyhook, +20 % parameters"),
    ("_passive", "passive (control off)"),
)


def _overrides(exp: Experiment, s: PaperSettings) -> dict[str, Any]:
    duration = s.small_p_duration if exp.small_p else s.sine_duration if exp.kind == "sine" else s.random_duration
    o: dict[str, Any] = {"simulation.duration": duration, "simulation.engage_at": s.engage_at}
    o.update(exp.overrides)
    if exp.fixed_gain:
        plant = load_scenario(exp.scenario).to_config().plant
        true = [float(plant.K[0, 0]), float(plant.C[0, 0]), float(plant.M[0, 0]), float(plant.friction[0])]
        o["controller.initial_estimates"] = [(1.0 + s.fixed_gain_error) * v for v in true]
    return o


def run_experiments(settings: PaperSettings, jobs: int = 2,
                    progress: Callable[[str], None] | None = None) -> dict[str, Run]:
    """Simulates every experiment (``jobs`` at a time: the C++ runs release the GIL), every sample
    of every channel in float64 (what the analysis needs). Ctrl-C stops the runs in progress
    (``_core.stop_all_runs()``) and cancels the others."""
    from . import _core

    total = len(EXPERIMENTS)
    done = 0

    def one(exp: Experiment) -> tuple[str, Run]:
        return exp.key, simulate(exp.scenario, {**_overrides(exp, settings), **FULL_RECORD})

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


#: What the analysis needs of a run: every sample of every channel, in float64.
FULL_RECORD: dict[str, Any] = {"simulation.record_every": 1, "simulation.record": [],
                               "simulation.record_dtype": "float64"}
#: How ``skyreach paper`` stores its runs by default (``--full-runs``: as simulated): every 10th
#: sample (1 kHz rows of the 10 kHz loop) of every channel, in float32. Each stored run is exactly
#: what its stored configuration records, so ``skyreach simulate --scenario runs/<key>.npz``
#: re-runs it bit for bit, and with ``--set simulation.record_every=1 --set
#: simulation.record_dtype=float64`` gives the full run the report was computed from.
COMPACT_RECORD_EVERY = 10
COMPACT_RECORD_DTYPE = "float32"


def _check_full(runs: Mapping[str, Run]) -> None:
    """The metrics read every sample at the control rate: refuse decimated or partial records."""
    for key, run in runs.items():
        missing = [c for c in ("t", "platform_velocity", "target_velocity", "base_velocity", "params", "sigma",
                               "control") if c not in run]
        if run.record_every != 1 or missing or run.interrupted:
            why = f"record_every = {run.record_every}" if run.record_every != 1 else \
                f"no {', '.join(missing)}" if missing else "interrupted"
            raise ValueError(f"runs[{key!r}]: the paper's analysis needs every sample of every channel ({why}); "
                             "simulate with simulation.record_every = 1 and simulation.record = []")


# --------------------------------------------------------------------------- metrics
def _v(run: Run, name: str) -> np.ndarray:
    return np.asarray(run[name])[:, 0]


def _ratio(run: Run, a: str | np.ndarray, b: str | np.ndarray, t0: float, t1: float, f: float = 10.0) -> float:
    fs = run.sample_rate_hz
    x = _v(run, a) if isinstance(a, str) else a
    y = _v(run, b) if isinstance(b, str) else b
    return analysis.tone_amplitude(x, fs, f, t0, t1) / analysis.tone_amplitude(y, fs, f, t0, t1)


def _highpassed(run: Run, name: str, s: PaperSettings) -> np.ndarray:
    """The record through the fourth-order high-pass of the 10 Hz comparisons (C++ filters)."""
    from . import _core

    x = _v(run, name)
    for _ in range(2):
        x = _core.Filter(_core.design.geophone(2.0 * math.pi * s.highpass_hz, 0.7), run.sample_rate_hz).filter(x)
    return x


def _tracking_error(run: Run, t0: float, t1: float, v: np.ndarray | None = None,
                    target: np.ndarray | None = None) -> float:
    fs = run.sample_rate_hz
    v = _v(run, "platform_velocity") if v is None else v
    target = _v(run, "target_velocity") if target is None else target
    err = analysis.windowed_rms(v, fs, t1 - t0, reference=target, start=t0, count=1).rms[0]
    ref = analysis.windowed_rms(target, fs, t1 - t0, start=t0, count=1).rms[0]
    return float(err / ref)


def _rms(run: Run, name: str, t0: float, t1: float) -> float:
    return float(analysis.windowed_rms(_v(run, name), run.sample_rate_hz, t1 - t0, start=t0, count=1).rms[0])


def _settling(run: Run, s: PaperSettings, v: np.ndarray, target: np.ndarray) -> dict[str, Any]:
    """10 Hz ratio (high-passed) per window after engagement, and when it enters 1 +/- tolerance for good."""
    fs, t_e, t_end = run.sample_rate_hz, run.engage_time, run.duration
    w = s.settling_window
    starts = np.arange(t_e, t_end - w + 1e-9, w)
    ratios = np.array([_ratio(run, v, target, t, t + w) for t in starts])
    # The settling time itself comes from the C++ settling analysis on the ratio record (one sample
    # per window, sampled at 1 / w).
    st = analysis.settling_time(ratios, 1.0 / w, 0.0, reference=1.0, rtol=s.settling_tolerance)
    estimates = analysis.settling_time(np.asarray(run["params"]), fs, t_e, final_window=1.0,
                                       rtol=s.estimate_tolerance)
    return {"window_start": (starts - t_e).tolist(), "ratio": ratios.tolist(),
            "settled": bool(st.settled), "settling_time": float(st.time) if st.settled else None,
            "observed_for": float(t_end - t_e),  # a run that has not settled settles later than this
            "estimates": {str(name): float(e.time) if e.settled else None
                          for name, e in zip(run.param_names, estimates)}}


def _estimates(run: Run) -> dict[str, Any]:
    names = [str(n) for n in run.param_names]
    final = np.asarray(run["params"])[-1]
    true = np.asarray(run["true_params"])
    return {n: {"final": float(a), "true": float(b), "relative_error": float((a - b) / abs(b)) if b else None}
            for n, a, b in zip(names, final, true)}


def _sine_metrics(run: Run, s: PaperSettings) -> dict[str, Any]:
    t_end = run.duration
    t0 = t_end - s.converged_window
    engaged = run.engage_index is not None
    pre_end = run.engage_time if engaged else t_end
    v, target = _highpassed(run, "platform_velocity", s), _highpassed(run, "target_velocity", s)
    out: dict[str, Any] = {
        "passive_ratio_to_base": _ratio(run, "platform_velocity", "base_velocity", 1.0, pre_end),
        "ratio_to_target": _ratio(run, v, target, t0, t_end),
        "ratio_to_base": _ratio(run, "platform_velocity", "base_velocity", t0, t_end),
        "tracking_error": _tracking_error(run, t0, t_end, v, target),
        "tracking_error_all_frequencies": _tracking_error(run, t0, t_end),
        "platform_rms": _rms(run, "platform_velocity", t0, t_end),
        "target_rms": _rms(run, "target_velocity", t0, t_end),
        "control_rms": float(analysis.windowed_rms(np.asarray(run["control"])[:, 0], run.sample_rate_hz,
                                                   s.converged_window, start=t0, count=1).rms[0]),
        "window": [t0, t_end],
        "wall_time": run.wall_time,
        "duration": run.duration,
    }
    if engaged:
        out["sigma_at_engage"] = float(np.asarray(run["sigma"])[run.engage_row, 0])
        out["estimates"] = _estimates(run)
        out["settling"] = _settling(run, s, v, target)
    return out


def _transmissibility(run: Run, s: PaperSettings) -> dict[str, Any]:
    fs = run.sample_rate_hz
    t0 = (run.engage_time + s.random_converged_from) if run.engage_time is not None else \
        s.engage_at + s.random_converged_from
    k0 = int(math.ceil(t0 * fs - 1e-9))
    x0 = np.asarray(run["base_displacement"])[k0:, 0]
    x = np.asarray(run["platform_displacement"])[k0:, 0]
    est = analysis.transfer_function(x0, x, fs, s.nperseg)
    return {"t_from": float(t0), "frequencies": est.frequencies, "response": est.response,
            "coherence": est.coherence}


def _random_metrics(run: Run, s: PaperSettings, predictions: Mapping[str, Callable[[np.ndarray], np.ndarray]]
                    ) -> dict[str, Any]:
    tr = _transmissibility(run, s)
    f = tr["frequencies"]
    band = analysis.frequency_band(f, *s.band)
    measured_db = 20.0 * np.log10(np.abs(tr["response"][band]))
    out: dict[str, Any] = {
        "analysis_from": tr["t_from"],
        "tracking_error": _tracking_error(run, tr["t_from"], run.duration),
        "platform_rms": _rms(run, "platform_velocity", tr["t_from"], run.duration),
        "target_rms": _rms(run, "target_velocity", tr["t_from"], run.duration),
        "base_rms": _rms(run, "base_velocity", tr["t_from"], run.duration),
        "min_coherence_in_band": float(np.min(tr["coherence"][band])),
        "wall_time": run.wall_time,
        "duration": run.duration,
    }
    out["rms_ratio_to_target"] = out["platform_rms"] / out["target_rms"]
    for name, fn in predictions.items():
        dev = measured_db - 20.0 * np.log10(np.abs(fn(f[band])))
        out[f"max_abs_deviation_db_{name}"] = float(np.max(np.abs(dev)))
        out[f"deviation_db_{name}_at"] = float(f[band][int(np.argmax(np.abs(dev)))])
    if run.engage_index is not None:
        out["estimates"] = _estimates(run)
    out["_transmissibility"] = tr  # arrays for the figures; dropped from report.json
    return out


def _pe(run: Run, start: float, s: PaperSettings) -> dict[str, Any]:
    g = analysis.excitation_gram(_v(run, "regressor_displacement"), _v(run, "regressor_relative_velocity"),
                                 _v(run, "regressor_mass_signal"), _v(run, "regressor_friction_signal"),
                                 run.sample_rate_hz, start, s.pe_window, s.pe_count)
    names = list(g.parameter_names)
    angles = np.asarray(g.angle_between("k", "m"))
    sv = np.asarray(g.singular_values)
    return {"parameter_names": names, "window": s.pe_window, "t_first": np.asarray(g.t_first).tolist(),
            "gram": np.asarray(g.gram)[0].tolist(), "singular_values": sv.tolist(),
            "dominance": (sv[:, 0] / sv[:, 1]).tolist(),
            # Unit-free: the Gram of the unit-norm columns; near-singular = not persistently excited.
            "correlation_condition_number": np.asarray(g.correlation_condition_number).tolist(),
            "stiffness_mass_angle_deg": angles.tolist(),
            "mean_stiffness_mass_angle_deg": float(np.mean(angles))}


def compute_results(runs: Mapping[str, Run], s: PaperSettings) -> dict[str, Any]:
    """Every number of the report, from the runs (see the module docstring for the definitions)."""
    from . import _core

    _check_full(runs)
    ctl = runs["sine"].scenario["controller"]
    target = _core.SkyhookTarget.from_hz(float(np.ravel(ctl["target_frequency_hz"])[0]),
                                         float(np.ravel(ctl["target_damping"])[0]))
    wg = 2.0 * math.pi * float(np.ravel(ctl["corrected_frequency_hz"])[0])
    zg = float(np.ravel(ctl["corrected_damping"])[0])
    predictions = {
        "manifold": lambda f: _core.manifold_transmissibility(target, wg, zg, f),
        "skyhook": lambda f: target.transmissibility(f),
    }
    stab = _core.geophone_stability(target, wg, zg)

    res: dict[str, Any] = {"settings": s.to_dict(), "experiments": {}, "sine": {}, "random": {}}
    for exp in EXPERIMENTS:
        res["experiments"][exp.key] = {"label": exp.label, "scenario": exp.scenario,
                                       "overrides": {k: v for k, v in _overrides(exp, s).items()}}
    for exp in EXPERIMENTS:
        if exp.kind == "sine":
            res["sine"][exp.key] = _sine_metrics(runs[exp.key], s)
        else:
            res["random"][exp.key] = _random_metrics(runs[exp.key], s, predictions)

    sine, rnd = runs["sine"], runs["random"]
    t_e = sine.engage_time
    pe_start_sine = sine.duration - s.pe_window * s.pe_count
    pe_start_random = rnd.duration - s.pe_window * s.pe_count
    res["persistent_excitation"] = {"sine": _pe(sine, pe_start_sine, s), "random": _pe(rnd, pe_start_random, s),
                                    "broadband": _pe(runs["broadband"], pe_start_random, s)}
    res["geophone"] = {"target_frequency_hz": target.omega / (2 * math.pi), "target_damping": target.zeta,
                       "corrected_frequency_hz": wg / (2 * math.pi), "corrected_damping": zg,
                       "eq17_ratio": stab.ratio, "eq17_bound": stab.bound, "eq17_stable": bool(stab.stable),
                       "manifold_poles": [[float(p.real), float(p.imag)]
                                          for p in _core.manifold_poles(target, wg, zg)]}
    slow = min(_core.manifold_poles(target, wg, zg), key=lambda p: abs(p.real))
    res["geophone"].update({"slow_pole_hz": abs(slow) / (2 * math.pi), "slow_pole_damping": -slow.real / abs(slow),
                            "slow_pole_time_constant": -1.0 / slow.real,
                            "mass_signal_corner_hz": target.cbar / (2 * math.pi)})
    plant = runs["sine"].scenario["plant"]
    res["plant"] = {"natural_frequency_hz": float(plant["natural_frequency_hz"]), "mass": float(plant["mass"])}
    res["excitation"] = {"sine_frequency_hz": float(runs["sine"].scenario["excitation"]["frequency_hz"]),
                         "random_band_hz": [float(runs["random"].scenario["excitation"]["band_low_hz"]),
                                            float(runs["random"].scenario["excitation"]["band_high_hz"])],
                         "broadband_band_hz": [float(runs["broadband"].scenario["excitation"]["band_low_hz"]),
                                               float(runs["broadband"].scenario["excitation"]["band_high_hz"])]}
    res["engage_time"] = float(t_e)
    sens = runs["sine_mrac_realistic"].scenario["sensors"]
    res["base_sensor"] = {"bandwidth_hz": float(sens["base_sensor_bandwidth_hz"]),
                          "damping": float(sens["base_sensor_damping"]),
                          "noise_density": float(sens["base_sensor_noise_density"])}
    res["version"] = str(_core.__version__)
    return res


def json_ready(obj: Any) -> Any:
    """The results without the figure-only arrays (keys starting with '_'), as plain JSON values."""
    if isinstance(obj, Mapping):
        return {str(k): json_ready(v) for k, v in obj.items() if not str(k).startswith("_")}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def main_paper(out: str | os.PathLike[str], quick: bool = False, jobs: int = 2, save_runs: bool = True,
               progress: Callable[[str], None] | None = None, full_runs: bool = False) -> dict[str, Any]:
    """Runs everything, writes the figures, report.md, report.json and the runs' .npz into ``out``;
    returns the JSON-ready results. The figures and numbers come from the full runs in memory; the
    runs are stored compact (:data:`COMPACT_RECORD_EVERY`, :data:`COMPACT_RECORD_DTYPE`) unless
    ``full_runs``."""
    import json

    from .paper_figures import write_figures
    from .paper_report import write_report

    say = progress if progress is not None else (lambda m: print(m, file=sys.stderr, flush=True))
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    settings = PaperSettings.of(quick)
    start = time.perf_counter()
    say(f"skyreach paper: {len(EXPERIMENTS)} simulations{' (quick)' if quick else ''}, {jobs} at a time")
    runs = run_experiments(settings, jobs=jobs, progress=say)
    sim_wall = time.perf_counter() - start
    say("analysing")
    results = compute_results(runs, settings)
    say("writing figures")
    figures = write_figures(runs, results, settings, out_dir)
    results["figures"] = {k: p.name for k, p in figures.items()}
    if save_runs:
        runs_dir = out_dir / "runs"
        runs_dir.mkdir(exist_ok=True)
        stored = 0
        for key in list(runs):
            run = runs[key] if full_runs else runs[key].decimated(COMPACT_RECORD_EVERY,
                                                                  record_dtype=COMPACT_RECORD_DTYPE)
            stored += run.save(runs_dir / f"{key}.npz").stat().st_size
            del runs[key]  # the full run is no longer needed
        results["runs"] = {exp.key: f"runs/{exp.key}.npz" for exp in EXPERIMENTS}
        results["runs_storage"] = {"record_every": 1 if full_runs else COMPACT_RECORD_EVERY,
                                   "record_dtype": "float64" if full_runs else COMPACT_RECORD_DTYPE,
                                   "bytes": stored}
    results["timing"] = {"simulation_wall_time": sim_wall, "total_wall_time": time.perf_counter() - start,
                         "jobs": jobs}
    clean = json_ready(results)
    clean["quoted"] = write_report(clean, out_dir / "report.md")
    (out_dir / "report.json").write_text(json.dumps(clean, indent=2) + "\n", encoding="utf-8")
    runs_text = f", runs/*.npz ({results['runs_storage']['bytes'] / 1e6:.0f} MB)" if save_runs else ""
    say(f"wrote {out_dir / 'report.md'}, report.json, {len(figures)} figures{runs_text} in "
        f"{time.perf_counter() - start:.1f} s")
    return clean
