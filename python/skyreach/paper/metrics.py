"""The measurements of ``skyreach paper``, from the runs, as frozen dataclasses (one per experiment kind
and metric family); :class:`Results` is what report.json holds (:meth:`Results.to_dict`).

Definitions used throughout (also written into the report):

- *10 Hz ratio*: the amplitude of the least-squares 10 Hz fit of the platform velocity over a window,
  divided by that of the ideal skyhook's (or the base's) over the same window.
- *converged window*: the last ``converged_window`` seconds of a run.
- *high-passed*: both velocities through the same fourth-order high-pass at ``highpass_hz`` (two
  sections s^2 / (s^2 + 2 zeta w s + w^2), zeta 0.7, run over the whole record with the C++
  filters). It removes the slow transient of the dynamics on the manifold (its slow pole pair,
  excited at engagement) from the 10 Hz comparisons; the same filter on both signals leaves their
  10 Hz ratio unchanged.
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

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core, analysis
from ..simulation import Run
from .experiments import check_full_records, experiment_overrides
from .settings import EXPERIMENTS, PaperSettings

__all__ = [
    "BaseSensor",
    "Estimate",
    "ExcitationBands",
    "ExperimentInfo",
    "Geophone",
    "PersistentExcitation",
    "Plant",
    "RandomMetrics",
    "Results",
    "RunsStorage",
    "SineMetrics",
    "SineSettling",
    "Timing",
    "WindowGram",
    "compute_results",
    "json_ready",
]

#: Field metadata: kept for the figures, left out of report.json.
FIGURES_ONLY = {"json": False}


def json_ready(obj: Any) -> Any:
    """Plain JSON values: dataclasses (without their ``FIGURES_ONLY`` fields) and mappings as dicts,
    sequences and arrays as lists, numpy scalars as Python ones, non-finite floats as None."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {
            f.name: json_ready(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.metadata.get("json", True)
        }
    if isinstance(obj, Mapping):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


# --------------------------------------------------------------------------- result types
@dataclass(frozen=True)
class Estimate:
    """A parameter estimate at the end of a run against the plant's true value."""

    final: float
    true: float
    relative_error: float | None  # (final - true) / |true|; None for a true value of 0


@dataclass(frozen=True)
class SineSettling:
    """The high-passed 10 Hz ratio to the skyhook per ``settling_window`` after engagement, and when it
    and each estimate settle."""

    window_start: list[float]  # s after engagement
    ratio: list[float]
    settled: bool
    settling_time: float | None  # s after engagement; None: not settled
    observed_for: float  # s from engagement to the end: a run that has not settled settles later
    estimates: dict[str, float | None]  # s after engagement until each estimate stays within tolerance


@dataclass(frozen=True)
class SineMetrics:
    """A 10 Hz run: the ratios and errors over the converged window (``window``)."""

    passive_ratio_to_base: float  # 10 Hz ratio platform / base before engagement (from 1 s)
    ratio_to_target: float  # high-passed
    ratio_to_base: float
    tracking_error: float  # high-passed
    tracking_error_all_frequencies: float
    platform_rms: float  # m/s
    target_rms: float  # m/s
    control_rms: float  # V
    window: tuple[float, float]  # s
    wall_time: float  # s
    duration: float  # s
    # Engaged runs only (None for the passive baseline):
    sigma_at_engage: float | None = None
    estimates: dict[str, Estimate] | None = None
    settling: SineSettling | None = None


@dataclass(frozen=True)
class RandomMetrics:
    """A random-excitation run from ``analysis_from`` to its end, with its transmissibility against the
    dynamics on the manifold (eq. 16) and the ideal skyhook over the comparison band."""

    analysis_from: float  # s
    tracking_error: float
    platform_rms: float  # m/s
    target_rms: float
    base_rms: float
    rms_ratio_to_target: float
    min_coherence_in_band: float
    max_abs_deviation_db_manifold: float
    deviation_db_manifold_at: float  # Hz
    max_abs_deviation_db_skyhook: float
    deviation_db_skyhook_at: float  # Hz
    wall_time: float
    duration: float
    estimates: dict[str, Estimate] | None  # None for the passive baseline
    transmissibility: analysis.TransferFunction = field(metadata=FIGURES_ONLY)  # base -> platform displacement


@dataclass(frozen=True)
class WindowGram:
    """Eq. (14) over ``len(t_first)`` consecutive windows of ``window`` seconds."""

    parameter_names: list[str]
    window: float  # s
    t_first: list[float]  # s
    gram: list[list[float]]  # the first window's G
    singular_values: list[list[float]]  # per window, descending
    dominance: list[float]  # sigma_1 / sigma_2 per window
    correlation_condition_number: list[float]  # unit-free: the Gram of the unit-norm columns
    stiffness_mass_angle_deg: list[float]
    mean_stiffness_mass_angle_deg: float


@dataclass(frozen=True)
class PersistentExcitation:
    sine: WindowGram
    random: WindowGram
    broadband: WindowGram


@dataclass(frozen=True)
class Geophone:
    """The skyhook target, the corrected geophone and eq. (17), and the manifold's slow pole pair."""

    target_frequency_hz: float
    target_damping: float
    corrected_frequency_hz: float
    corrected_damping: float
    eq17_ratio: float
    eq17_bound: float
    eq17_stable: bool
    manifold_poles: list[list[float]]  # [real, imaginary], rad/s
    slow_pole_hz: float
    slow_pole_damping: float
    slow_pole_time_constant: float  # s
    mass_signal_corner_hz: float  # C-bar / 2 pi


@dataclass(frozen=True)
class Plant:
    natural_frequency_hz: float
    mass: float


@dataclass(frozen=True)
class ExcitationBands:
    sine_frequency_hz: float
    random_band_hz: tuple[float, float]
    broadband_band_hz: tuple[float, float]


@dataclass(frozen=True)
class BaseSensor:
    """The band-limited base sensor of the realistic model-reference baseline."""

    bandwidth_hz: float
    damping: float
    noise_density: float  # (m/s) / sqrt(Hz)


@dataclass(frozen=True)
class ExperimentInfo:
    label: str
    scenario: str
    overrides: dict[str, Any]


@dataclass(frozen=True)
class RunsStorage:
    record_every: int
    record_dtype: str
    bytes: int


@dataclass(frozen=True)
class Timing:
    simulation_wall_time: float  # s
    total_wall_time: float  # s
    jobs: int


@dataclass(frozen=True)
class Results:
    """Every number of ``skyreach paper``; the last four are filled in as the outputs are written."""

    settings: PaperSettings
    experiments: dict[str, ExperimentInfo]
    sine: dict[str, SineMetrics]
    random: dict[str, RandomMetrics]
    persistent_excitation: PersistentExcitation
    geophone: Geophone
    plant: Plant
    excitation: ExcitationBands
    engage_time: float
    base_sensor: BaseSensor
    version: str
    figures: dict[str, str] | None = None  # figure key -> file name
    runs: dict[str, str] | None = None  # experiment key -> stored run
    runs_storage: RunsStorage | None = None
    timing: Timing | None = None

    def to_dict(self) -> dict[str, Any]:
        """report.json (without ``quoted``, which the report adds)."""
        out: dict[str, Any] = json_ready(self)
        return out


# --------------------------------------------------------------------------- measurements
def _v(run: Run, name: str) -> NDArray[np.float64]:
    return np.asarray(run[name])[:, 0]


def _ratio(
    run: Run, a: str | NDArray[np.float64], b: str | NDArray[np.float64], t0: float, t1: float, f: float = 10.0
) -> float:
    fs = run.sample_rate_hz
    x = _v(run, a) if isinstance(a, str) else a
    y = _v(run, b) if isinstance(b, str) else b
    return float(analysis.tone_amplitude(x, fs, f, t0, t1) / analysis.tone_amplitude(y, fs, f, t0, t1))


def _highpassed(run: Run, name: str, s: PaperSettings) -> NDArray[np.float64]:
    """The record through the fourth-order high-pass of the 10 Hz comparisons (the C++ filters)."""
    x = _v(run, name)
    for _ in range(2):
        x = _core.Filter(_core.design.geophone(2.0 * math.pi * s.highpass_hz, 0.7), run.sample_rate_hz).filter(x)
    return x


def _rms(
    x: NDArray[np.float64], fs: float, start: float, window: float, reference: NDArray[np.float64] | None = None
) -> float:
    """Rms of x - reference over [start, start + window)."""
    return float(analysis.windowed_rms(x, fs, window, reference=reference, start=start, count=1).rms[0])


def _tracking_error(
    run: Run, t0: float, t1: float, v: NDArray[np.float64] | None = None, target: NDArray[np.float64] | None = None
) -> float:
    fs = run.sample_rate_hz
    v = _v(run, "platform_velocity") if v is None else v
    target = _v(run, "target_velocity") if target is None else target
    return _rms(v, fs, t0, t1 - t0, reference=target) / _rms(target, fs, t0, t1 - t0)


def _estimates(run: Run) -> dict[str, Estimate]:
    final = np.asarray(run["params"])[-1]
    true = np.asarray(run["true_params"])
    return {
        str(n): Estimate(final=float(a), true=float(b), relative_error=float((a - b) / abs(b)) if b else None)
        for n, a, b in zip(run.param_names, final, true, strict=True)
    }


def _settling(
    run: Run, s: PaperSettings, t_e: float, v: NDArray[np.float64], target: NDArray[np.float64]
) -> SineSettling:
    """10 Hz ratio (high-passed) per window after engagement at t_e, and when it enters 1 +/- tolerance for
    good."""
    fs, t_end = run.sample_rate_hz, run.duration
    w = s.settling_window
    starts = np.arange(t_e, t_end - w + 1e-9, w)
    ratios = np.array([_ratio(run, v, target, t, t + w) for t in starts])
    # The ratio record has one sample per window, sampled at 1 / w.
    st = analysis.settling_time(ratios, 1.0 / w, 0.0, reference=1.0, rtol=s.settling_tolerance)
    est = analysis.settling_time(
        np.asarray(run["params"]), fs, t_e, final_window=1.0, rtol=s.estimate_tolerance, axis=0
    )
    return SineSettling(
        window_start=(starts - t_e).tolist(),
        ratio=ratios.tolist(),
        settled=bool(st.settled),
        settling_time=float(st.time) if st.settled else None,
        observed_for=float(t_end - t_e),
        estimates={
            str(name): float(time) if settled else None
            for name, time, settled in zip(
                run.param_names, np.atleast_1d(est.time), np.atleast_1d(est.settled), strict=True
            )
        },
    )


def _sine_metrics(run: Run, s: PaperSettings) -> SineMetrics:
    fs, t_end = run.sample_rate_hz, run.duration
    t0 = t_end - s.converged_window
    t_e = run.engage_time if run.engage_index is not None else None
    pre_end = t_e if t_e is not None else t_end
    v, target = _highpassed(run, "platform_velocity", s), _highpassed(run, "target_velocity", s)
    return SineMetrics(
        passive_ratio_to_base=_ratio(run, "platform_velocity", "base_velocity", 1.0, pre_end),
        ratio_to_target=_ratio(run, v, target, t0, t_end),
        ratio_to_base=_ratio(run, "platform_velocity", "base_velocity", t0, t_end),
        tracking_error=_tracking_error(run, t0, t_end, v, target),
        tracking_error_all_frequencies=_tracking_error(run, t0, t_end),
        platform_rms=_rms(_v(run, "platform_velocity"), fs, t0, t_end - t0),
        target_rms=_rms(_v(run, "target_velocity"), fs, t0, t_end - t0),
        control_rms=_rms(_v(run, "control"), fs, t0, s.converged_window),
        window=(t0, t_end),
        wall_time=run.wall_time,
        duration=run.duration,
        sigma_at_engage=float(np.asarray(run["sigma"])[run.engage_row, 0]) if t_e is not None else None,
        estimates=_estimates(run) if t_e is not None else None,
        settling=_settling(run, s, t_e, v, target) if t_e is not None else None,
    )


def _deviation_db(
    measured_db: NDArray[np.float64], f: NDArray[np.float64], predicted: NDArray[np.complex128]
) -> tuple[float, float]:
    """Largest |measured - predicted| in dB over the band, and the frequency where it is."""
    dev = np.abs(measured_db - 20.0 * np.log10(np.abs(predicted)))
    return float(np.max(dev)), float(f[int(np.argmax(dev))])


def _random_metrics(
    run: Run,
    s: PaperSettings,
    manifold: Callable[[NDArray[np.float64]], NDArray[np.complex128]],
    skyhook: Callable[[NDArray[np.float64]], NDArray[np.complex128]],
) -> RandomMetrics:
    fs = run.sample_rate_hz
    t_from = (run.engage_time if run.engage_time is not None else s.engage_at) + s.random_converged_from
    k0 = int(math.ceil(t_from * fs - 1e-9))
    tr = analysis.transfer_function(
        np.asarray(run["base_displacement"])[k0:, 0],
        np.asarray(run["platform_displacement"])[k0:, 0],
        fs,
        nperseg=s.nperseg,
    )
    in_band = tr.band(*s.band)
    measured_db = 20.0 * np.log10(np.abs(in_band.response))
    dev_manifold, at_manifold = _deviation_db(measured_db, in_band.frequencies, manifold(in_band.frequencies))
    dev_skyhook, at_skyhook = _deviation_db(measured_db, in_band.frequencies, skyhook(in_band.frequencies))
    t_end = run.duration
    platform_rms = _rms(_v(run, "platform_velocity"), fs, t_from, t_end - t_from)
    target_rms = _rms(_v(run, "target_velocity"), fs, t_from, t_end - t_from)
    return RandomMetrics(
        analysis_from=float(t_from),
        tracking_error=_tracking_error(run, t_from, t_end),
        platform_rms=platform_rms,
        target_rms=target_rms,
        base_rms=_rms(_v(run, "base_velocity"), fs, t_from, t_end - t_from),
        rms_ratio_to_target=platform_rms / target_rms,
        min_coherence_in_band=float(np.min(in_band.coherence)),
        max_abs_deviation_db_manifold=dev_manifold,
        deviation_db_manifold_at=at_manifold,
        max_abs_deviation_db_skyhook=dev_skyhook,
        deviation_db_skyhook_at=at_skyhook,
        wall_time=run.wall_time,
        duration=run.duration,
        estimates=_estimates(run) if run.engage_index is not None else None,
        transmissibility=tr,
    )


def _window_gram(run: Run, start: float, s: PaperSettings) -> WindowGram:
    g = analysis.excitation_gram(
        _v(run, "regressor_displacement"),
        _v(run, "regressor_relative_velocity"),
        _v(run, "regressor_mass_signal"),
        _v(run, "regressor_friction_signal"),
        run.sample_rate_hz,
        start,
        s.pe_window,
        s.pe_count,
    )
    angles = np.asarray(g.angle_between("k", "m"))
    sv = np.asarray(g.singular_values)
    return WindowGram(
        parameter_names=[str(n) for n in g.parameter_names],
        window=s.pe_window,
        t_first=np.asarray(g.t_first).tolist(),
        gram=np.asarray(g.gram)[0].tolist(),
        singular_values=sv.tolist(),
        dominance=(sv[:, 0] / sv[:, 1]).tolist(),
        correlation_condition_number=np.asarray(g.correlation_condition_number).tolist(),
        stiffness_mass_angle_deg=angles.tolist(),
        mean_stiffness_mass_angle_deg=float(np.mean(angles)),
    )


def _first(v: Any) -> float:
    """A scenario value that may be per DOF: the first DOF's."""
    return float(np.ravel(v)[0])


def _geophone(target: Any, wg: float, zg: float) -> Geophone:
    stab = _core.geophone_stability(target, wg, zg)
    poles = list(_core.manifold_poles(target, wg, zg))
    slow = min(poles, key=lambda p: abs(p.real))
    return Geophone(
        target_frequency_hz=target.omega / (2 * math.pi),
        target_damping=target.zeta,
        corrected_frequency_hz=wg / (2 * math.pi),
        corrected_damping=zg,
        eq17_ratio=stab.ratio,
        eq17_bound=stab.bound,
        eq17_stable=bool(stab.stable),
        manifold_poles=[[float(p.real), float(p.imag)] for p in poles],
        slow_pole_hz=abs(slow) / (2 * math.pi),
        slow_pole_damping=-slow.real / abs(slow),
        slow_pole_time_constant=-1.0 / slow.real,
        mass_signal_corner_hz=target.cbar / (2 * math.pi),
    )


def compute_results(runs: Mapping[str, Run], s: PaperSettings) -> Results:
    """Every number of the report, from the runs (see the module docstring for the definitions)."""
    check_full_records(runs)
    sine, rnd = runs["sine"], runs["random"]
    if sine.engage_time is None:
        raise ValueError("runs['sine']: the controller never engaged; the paper's analysis starts at engagement")
    ctl = sine.scenario["controller"]
    target = _core.SkyhookTarget.from_hz(_first(ctl["target_frequency_hz"]), _first(ctl["target_damping"]))
    wg = 2.0 * math.pi * _first(ctl["corrected_frequency_hz"])
    zg = _first(ctl["corrected_damping"])

    def manifold(f: NDArray[np.float64]) -> NDArray[np.complex128]:
        return np.asarray(_core.manifold_transmissibility(target, wg, zg, f))

    def skyhook(f: NDArray[np.float64]) -> NDArray[np.complex128]:
        return np.asarray(target.transmissibility(f))

    pe_start_sine = sine.duration - s.pe_window * s.pe_count
    pe_start_random = rnd.duration - s.pe_window * s.pe_count
    plant = sine.scenario["plant"]
    exc, exc_random, exc_broadband = (runs[k].scenario["excitation"] for k in ("sine", "random", "broadband"))
    sens = runs["sine_mrac_realistic"].scenario["sensors"]
    return Results(
        settings=s,
        experiments={e.key: ExperimentInfo(e.label, e.scenario, experiment_overrides(e, s)) for e in EXPERIMENTS},
        sine={e.key: _sine_metrics(runs[e.key], s) for e in EXPERIMENTS if e.kind == "sine"},
        random={e.key: _random_metrics(runs[e.key], s, manifold, skyhook) for e in EXPERIMENTS if e.kind != "sine"},
        persistent_excitation=PersistentExcitation(
            sine=_window_gram(sine, pe_start_sine, s),
            random=_window_gram(rnd, pe_start_random, s),
            broadband=_window_gram(runs["broadband"], pe_start_random, s),
        ),
        geophone=_geophone(target, wg, zg),
        plant=Plant(natural_frequency_hz=float(plant["natural_frequency_hz"]), mass=float(plant["mass"])),
        excitation=ExcitationBands(
            sine_frequency_hz=float(exc["frequency_hz"]),
            random_band_hz=(float(exc_random["band_low_hz"]), float(exc_random["band_high_hz"])),
            broadband_band_hz=(float(exc_broadband["band_low_hz"]), float(exc_broadband["band_high_hz"])),
        ),
        engage_time=float(sine.engage_time),
        base_sensor=BaseSensor(
            bandwidth_hz=float(sens["base_sensor_bandwidth_hz"]),
            damping=float(sens["base_sensor_damping"]),
            noise_density=float(sens["base_sensor_noise_density"]),
        ),
        version=str(_core.__version__),
    )
