"""What ``skyreach paper`` runs: the durations and analysis windows, and every experiment."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "BASELINES",
    "COMPACT_RECORD_DTYPE",
    "COMPACT_RECORD_EVERY",
    "EXPERIMENTS",
    "FULL_RECORD",
    "Experiment",
    "PaperSettings",
]


@dataclass(frozen=True)
class PaperSettings:
    """Durations and analysis windows; ``quick`` shortens the runs for tests."""

    quick: bool = False
    sine_duration: float = 25.0
    random_duration: float = 65.0
    small_p_duration: float = 60.0
    engage_at: float = 5.0
    converged_window: float = 10.0  # s at the end of a sine run
    highpass_hz: float = 5.0  # high-pass of the 10 Hz comparisons (metrics.py)
    random_converged_from: float = 10.0  # s after engagement: the random runs' analysis starts here
    settling_window: float = 0.5  # s per 10 Hz fit
    settling_tolerance: float = 0.05  # on the 10 Hz ratio to the skyhook
    estimate_tolerance: float = 0.05  # k-hat within 5 % of its final value
    pe_window: float = 2.0  # s, eq. (14)
    pe_count: int = 4
    nperseg: int = 16384  # Welch segment: 1.64 s at 10 kHz, 0.61 Hz bins
    band: tuple[float, float] = (2.0, 30.0)  # Hz, transmissibility comparison band
    fixed_gain_error: float = 0.2  # the fixed-gain controller's parameters are (1 + this) x true
    zoom: tuple[float, float] = (0.0, 0.3)  # s, offset of Fig. 5/6 zoom from the converged window start

    @staticmethod
    def of(quick: bool) -> PaperSettings:
        if not quick:
            return PaperSettings()
        return PaperSettings(
            quick=True,
            sine_duration=16.0,
            random_duration=30.0,
            small_p_duration=30.0,
            engage_at=2.0,
            converged_window=5.0,
            random_converged_from=8.0,
            pe_count=2,
        )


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
    Experiment(
        "sine_no_friction",
        "model-reaching, no friction term",
        "paper-10hz",
        "sine",
        {"controller.friction_term": False},
    ),
    Experiment("sine_small_p", "model-reaching, P / 10", "paper-small-p", "sine", small_p=True),
    Experiment(
        "sine_realistic_base",
        "model-reaching, band-limited base sensor configured",
        "paper-10hz",
        "sine",
        _REALISTIC_BASE,
    ),
    Experiment("sine_mrac_ideal", "model-reference, ideal base sensor", "paper-10hz", "sine", _MRAC),
    Experiment(
        "sine_mrac_realistic",
        "model-reference, band-limited base sensor",
        "paper-10hz",
        "sine",
        {**_MRAC, **_REALISTIC_BASE},
    ),
    Experiment("sine_passive", "passive (control off)", "paper-10hz", "sine", _PASSIVE),
    Experiment("sine_fixed", "fixed-gain skyhook, +20 % parameters", "paper-10hz", "sine", _FIXED, fixed_gain=True),
    Experiment("random", "model-reaching", "paper-random", "random"),
    Experiment("random_mrac_ideal", "model-reference, ideal base sensor", "paper-random", "random", _MRAC),
    Experiment(
        "random_mrac_realistic",
        "model-reference, band-limited base sensor",
        "paper-random",
        "random",
        {**_MRAC, **_REALISTIC_BASE},
    ),
    Experiment("random_passive", "passive (control off)", "paper-random", "random", _PASSIVE),
    Experiment(
        "random_fixed", "fixed-gain skyhook, +20 % parameters", "paper-random", "random", _FIXED, fixed_gain=True
    ),
    # Persistent excitation only: random base motion reaching below the 1.68 Hz corner of
    # K-bar s / (s + C-bar), where the stiffness and mass columns of Y part.
    Experiment(
        "broadband",
        "model-reaching, random base motion 0.3-20 Hz",
        "paper-random",
        "random",
        {"excitation.band_low_hz": 0.3, "excitation.band_high_hz": 20.0},
    ),
)

#: The baselines compared side by side, in report order (suffix of the experiment keys).
BASELINES: tuple[tuple[str, str], ...] = (
    ("", "model-reaching (this library)"),
    ("_mrac_ideal", "model-reference, ideal base sensor"),
    ("_mrac_realistic", "model-reference, band-limited base sensor"),
    ("_fixed", "fixed-gain skyhook, +20 % parameters"),
    ("_passive", "passive (control off)"),
)

#: What the analysis needs of a run: every sample of every channel, in float64.
FULL_RECORD: dict[str, Any] = {
    "simulation.record_every": 1,
    "simulation.record": [],
    "simulation.record_dtype": "float64",
}
#: How ``skyreach paper`` stores its runs by default (``--full-runs``: as simulated): every 10th
#: sample (1 kHz rows of the 10 kHz loop) of every channel, in float32. Each stored run is exactly
#: what its stored configuration records, so ``skyreach simulate --scenario runs/<key>.npz``
#: re-runs it bit for bit, and with ``--set simulation.record_every=1 --set
#: simulation.record_dtype=float64`` gives the full run the report was computed from.
COMPACT_RECORD_EVERY = 10
COMPACT_RECORD_DTYPE = "float32"
