"""``report.md`` of ``skyreach paper``: the numbers of report.json, in words, with the figures.

Every number in the report is written through :class:`Quoter`, which looks it up in the
:class:`~skyreach.paper.metrics.Results` by its dotted path, the path of the same number in
report.json, and records (path, text). ``report.json`` stores that record under ``"quoted"``, so a
reader (and the tests) can check that every number the report quotes is in ``report.json``.
Numbers that are names rather than quantities (figure and equation numbers) are in
:data:`LITERALS`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .metrics import Results

__all__ = ["LITERALS", "Quoter", "lookup", "render_report", "write_report"]

#: Names that contain digits but are not quantities: figure and equation numbers, references, symbols.
LITERALS = (
    "Fig. 2",
    "Fig. 4",
    "Fig. 5",
    "Fig. 6",
    "Fig. 7",
    "Fig. 8",
    "Fig. 9",
    "Fig. 10",
    "Fig. 11",
    "Figs. 5 and 6",
    "Figs. 10 and 11",
    "eq. (2)",
    "eq. (10)",
    "eq. (12)",
    "eq. (14)",
    "eq. (16)",
    "eq. (17)",
    "(18)",
    "[14]-[16]",
    "H1",
    "x0",
    "Y1",
    "Y3",
    "fig2",
    "fig4",
    "fig5",
    "fig6",
    "fig7",
    "fig8",
    "fig9",
    "fig10",
    "fig11",
    "10hz",
    "P / 10",
)


def lookup(results: Any, path: str) -> Any:
    """The value at a dotted path ("sine.sine.ratio_to_target", indices as numbers), in the
    :class:`Results` (fields, mapping keys, sequence indices) or in the report.json made of them."""
    node: Any = results
    for part in path.split("."):
        if dataclasses.is_dataclass(node):
            node = getattr(node, part)
        elif isinstance(node, Mapping):
            node = node[part]
        elif isinstance(node, Sequence) and not isinstance(node, str):
            node = node[int(part)]
        else:
            raise KeyError(f"{path}: {part!r} is inside a {type(node).__name__}")
    return node


class Quoter:
    """Formats numbers from the results and records what was quoted."""

    def __init__(self, results: Results) -> None:
        self.results = results
        self.quoted: dict[str, str] = {}

    def __call__(self, path: str, fmt: str = ".3g", scale: float = 1.0) -> str:
        v = lookup(self.results, path)
        if v is None or (isinstance(v, float) and not math.isfinite(v)):  # null in report.json
            text = "n/a"
        elif isinstance(v, bool):
            text = "yes" if v else "no"
        elif isinstance(v, str):
            text = v
        else:
            text = format(float(v) * scale, fmt)
        self.quoted.setdefault(f"{path}|{fmt}|{scale:g}", text)
        return text

    def pct(self, path: str, fmt: str = ".1f") -> str:
        return self("" + path, fmt, 100.0)

    def db(self, path: str, fmt: str = ".2f") -> str:
        return self(path, fmt)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def render_report(res: Results) -> tuple[str, dict[str, str]]:
    """The report's markdown and the record of quoted numbers."""
    q = Quoter(res)
    s = "settings"
    S, R = "sine", "random"
    L: list[str] = []
    quick = " (quick run: shortened, for tests)" if res.settings.quick else ""
    L += [f"# skyreach paper: section III of Zuo, Slotine & Nayfeh in simulation{quick}", ""]
    stored = ""
    if res.runs_storage is not None:
        stored = (
            f" Every run is saved in `runs/` ({q('runs_storage.bytes', '.0f', 1e-6)} MB in all) as "
            "`skyreach simulate` writes it, and `skyreach simulate --scenario runs/<key>.npz` re-runs it "
            "bit for bit."
        )
        if res.runs_storage.record_every != 1:
            stored += (
                " The numbers and figures come from the full runs in memory; the files keep one sample "
                f"in {q('runs_storage.record_every', '.0f')} of every channel, in "
                f"{q('runs_storage.record_dtype', 's')}, as their configurations say "
                "(`simulation.record_every`, `simulation.record_dtype`): set back to their defaults, "
                "the re-run gives the full run of this report."
            )
    L += [
        f"skyreach {q('version', 's')}. Simulation wall time {q('timing.simulation_wall_time', '.1f')} s "
        f"({q('timing.jobs', '.0f')} runs at a time).{stored}",
        "",
    ]

    # ---- definitions ----
    L += ["## Definitions", ""]
    L += [
        f"- **Converged window**: the last {q(f'{s}.converged_window', 'g')} s of a 10 Hz run; random runs are "
        f"analysed from {q(f'{s}.random_converged_from', 'g')} s after engagement to the end.",
        "- **10 Hz ratio**: amplitude of the least-squares 10 Hz fit of the platform velocity over a window, "
        "divided by that of the target skyhook's (or of the base's) over the same window.",
        f"- **High-passed**: for the 10 Hz runs, both velocities pass the same fourth-order high-pass at "
        f"{q(f'{s}.highpass_hz', 'g')} Hz before they are compared. It removes the slow transient of the "
        f"dynamics on the manifold (pole pair at {q('geophone.slow_pole_hz', '.2f')} Hz, damping "
        f"{q('geophone.slow_pole_damping', '.2f')}, time constant {q('geophone.slow_pole_time_constant', '.2f')} s, "
        "excited when control engages with the platform moving at its passive amplitude); the same filter on "
        "both signals leaves their 10 Hz ratio unchanged.",
        "- **Tracking error**: rms of (platform velocity − target skyhook velocity) over the window, as a "
        "fraction of the target's rms: high-passed for the 10 Hz runs (the slow transient is reported "
        'separately, unfiltered, as "all frequencies"), unfiltered for the random runs. It includes the '
        "friction pulses and the sensor noise.",
        f"- **Settling time**: time from engagement until the high-passed 10 Hz ratio to the target, fitted over "
        f"consecutive {q(f'{s}.settling_window', 'g')}-s windows, enters 1 ± {q(f'{s}.settling_tolerance', 'g')} "
        f"and stays there; for an estimate, until it stays within ±{q(f'{s}.estimate_tolerance', '.0f', 100.0)} % "
        "of its final value (mean of the last second).",
        f"- **Transmissibility**: H1 = Pxy/Pxx from base to platform displacement (Welch, Hann window, "
        f"{q(f'{s}.nperseg', '.0f')}-sample segments, 50 % overlap), compared over "
        f"{q(f'{s}.band.0', 'g')}–{q(f'{s}.band.1', 'g')} Hz.",
        "",
    ]

    # ---- Fig. 2 ----
    g = "geophone"
    L += ["## Fig. 2: transmissibility, ideal and achieved", "", "![Fig. 2](fig2_transmissibility.png)", ""]
    L += [
        f"Left: the analytic transmissibilities (c = 2ζω, k = ω²). Right: what the adaptive loop achieves "
        f"under band-limited random base motion, against the ideal {q(f'{g}.target_frequency_hz', 'g')} Hz "
        f"skyhook and against the dynamics on the manifold with the {q(f'{g}.corrected_frequency_hz', 'g')} Hz "
        "corrected geophone (eq. (16)).",
        "",
    ]
    L += [
        f"- eq. (17): ω_s/ω_g = {q(f'{g}.eq17_ratio', '.3g')} against the bound ζ_s/ζ_g + ζ_g/ζ_s = "
        f"{q(f'{g}.eq17_bound', '.3g')}: stable {q(f'{g}.eq17_stable')}, with a small margin.",
        f"- Largest deviation of the estimate from the manifold prediction over the band: "
        f"**{q('random.random.max_abs_deviation_db_manifold', '.2f')} dB** (at "
        f"{q('random.random.deviation_db_manifold_at', '.3g')} Hz); from the ideal skyhook: "
        f"{q('random.random.max_abs_deviation_db_skyhook', '.2f')} dB (at "
        f"{q('random.random.deviation_db_skyhook_at', '.3g')} Hz).",
        f"- Lowest coherence base → platform in the band: {q('random.random.min_coherence_in_band', '.3f')}.",
        "",
    ]

    # ---- Fig. 4 ----
    m = f"{S}.sine"
    L += ["## Fig. 4: engaging under 10 Hz base excitation", "", "![Fig. 4](fig4_engage_10hz.png)", ""]
    L += [
        f"- Control off, the platform's {q('excitation.sine_frequency_hz', 'g')} Hz velocity is "
        f"**{q(f'{m}.passive_ratio_to_base', '.3g')} ×** the base's: the {q('plant.natural_frequency_hz', 'g')} Hz "
        "resonance amplifies it.",
        f"- Engaged, over the converged window, it is **{q(f'{m}.ratio_to_target', '.4f')} ×** the target "
        f"skyhook's ({q(f'{m}.ratio_to_base', '.3g')} × the base's).",
        f"- σ at the engaging sample: {q(f'{m}.sigma_at_engage', 'g')} (the manifold is seated).",
        f"- Settling time: {q(f'{m}.settling.settling_time', '.3g')} s after engaging. Unfiltered, the tracking "
        f"error over the converged window is {q(f'{m}.tracking_error_all_frequencies', '.3g')} of the target's "
        f"rms (high-passed: {q(f'{m}.tracking_error', '.3g')}): the slow transient on the manifold, which the "
        "geophone's dynamics add (eq. (17) is met with a small margin), is what remains longest.",
        "",
    ]

    # ---- Fig. 5/6/7 ----
    n = f"{S}.sine_no_friction"
    L += [
        "## Figs. 5 and 6: the friction term; Fig. 7: control effort",
        "",
        "![Fig. 5](fig5_zoom_no_friction.png)",
        "",
        "![Fig. 6](fig6_zoom_friction.png)",
        "",
        "![Fig. 7](fig7_control_effort.png)",
        "",
    ]
    L += [
        "The paper's text and captions disagree on which of Figs. 5 and 6 is which; here Fig. 5 is without and "
        "Fig. 6 with the friction term, as the issue orders them. Same P and k_d in both runs.",
        "",
    ]
    L += _table(
        ["", "with friction term", "without"],
        [
            ["10 Hz ratio to target", q(f"{m}.ratio_to_target", ".4f"), q(f"{n}.ratio_to_target", ".4f")],
            [
                "tracking error, high-passed (fraction of target rms)",
                q(f"{m}.tracking_error", ".3g"),
                q(f"{n}.tracking_error", ".3g"),
            ],
            [
                "tracking error, all frequencies",
                q(f"{m}.tracking_error_all_frequencies", ".3g"),
                q(f"{n}.tracking_error_all_frequencies", ".3g"),
            ],
            ["control effort, rms (V)", q(f"{m}.control_rms", ".3g"), q(f"{n}.control_rms", ".3g")],
        ],
    )
    L += ["", "The pulses near zero relative velocity are where the Coulomb model sgn(ẋ − ẋ0) is not valid.", ""]

    # ---- Fig. 8 ----
    L += ["## Fig. 8: parameter estimates under 10 Hz excitation", "", "![Fig. 8](fig8_estimates.png)", ""]
    estimated = list(res.sine["sine"].estimates or {})
    rows = []
    for name in estimated:
        e = f"{m}.estimates.{name}"
        rows.append(
            [name, q(f"{e}.final", ".4g"), q(f"{e}.true", ".4g"), q(f"{e}.relative_error", "+.1f", 100.0) + " %"]
        )
    L += _table(["parameter", "final", "true (plant)", "error"], rows)
    L += ["", "As in the paper, m-hat need not converge to the mass: see the persistent excitation below.", ""]

    # ---- PE ----
    pe = "persistent_excitation"
    L += ["## Persistent excitation, eq. (14)", ""]
    L += [
        f"∫YᵀY dt over a {q(f'{pe}.sine.window', 'g')}-s window starting at "
        f"{q(f'{pe}.sine.t_first.0', 'g')} s (10 Hz excitation), columns k, c, m, f as in (18):",
        "",
        "```",
    ]
    grams = res.persistent_excitation
    names = grams.sine.parameter_names
    for i in range(len(names)):
        L.append("  ".join(q(f"{pe}.sine.gram.{i}.{j}", "11.3e") for j in range(len(names))))
    L += ["```", ""]
    rows = []
    kinds = {
        "sine": f"sine, {q('excitation.sine_frequency_hz', 'g')} Hz",
        "random": f"random {q('excitation.random_band_hz.0', 'g')}–{q('excitation.random_band_hz.1', 'g')} Hz (Fig. 9)",
        "broadband": f"random {q('excitation.broadband_band_hz.0', 'g')}–{q('excitation.broadband_band_hz.1', 'g')} Hz",
    }
    for kind, label in kinds.items():
        for w in range(len(getattr(grams, kind).t_first)):
            rows.append(
                [
                    label,
                    q(f"{pe}.{kind}.t_first.{w}", "g"),
                    ", ".join(q(f"{pe}.{kind}.singular_values.{w}.{j}", ".3g") for j in range(len(names))),
                    q(f"{pe}.{kind}.dominance.{w}", ".3g"),
                    q(f"{pe}.{kind}.correlation_condition_number.{w}", ".3g"),
                    q(f"{pe}.{kind}.stiffness_mass_angle_deg.{w}", ".3g"),
                ]
            )
    L += _table(
        [
            "excitation",
            "window from (s)",
            "singular values",
            "σ1/σ2",
            "condition number, unit-norm columns",
            "angle k–m columns (deg)",
        ],
        rows,
    )
    L += [
        "",
        "The raw singular values carry the columns' units (the friction column sgn(d') has ∫ = window length); "
        "the condition number of the Gram of unit-norm columns is unit-free: near-singular means the regressor "
        "is not persistently excited in the sense of eq. (14).",
    ]
    L += [
        "",
        "Mean angle between the stiffness and mass columns over the windows: "
        + "; ".join(
            f"{label} {q(f'{pe}.{kind}.mean_stiffness_mass_angle_deg', '.3g')}°" for kind, label in kinds.items()
        )
        + ".",
    ]
    L += [
        "",
        "Under 10 Hz excitation one singular value dominates (the friction column) and the stiffness and "
        "mass columns of Y are nearly collinear: Y3 = −K̄s/(s + C̄)·d ≈ −K̄·Y1 well above the "
        f"{q('geophone.mass_signal_corner_hz', '.3g')} Hz corner of s/(s + C̄), so m-hat and k-hat trade off (the "
        "negative m-hat). What parts the two columns is relative motion near and below that corner. The Fig. 9 "
        "excitation is flat in displacement over its band, so most of its energy lies well above the corner "
        "too, and its angle is barely larger than the sine's; random base motion reaching down to "
        f"{q('excitation.broadband_band_hz.0', 'g')} Hz opens it clearly.",
        "",
    ]

    # ---- Fig. 9 ----
    r = f"{R}.random"
    L += ["## Fig. 9: band-limited random base excitation", "", "![Fig. 9](fig9_random.png)", ""]
    L += [
        f"- Platform velocity rms / target skyhook's, converged: {q(f'{r}.rms_ratio_to_target', '.4f')}; "
        f"tracking error {q(f'{r}.tracking_error', '.3g')}.",
        f"- Base velocity rms {q(f'{r}.base_rms', '.3g')} m/s, platform {q(f'{r}.platform_rms', '.3g')} m/s.",
        "",
    ]

    # ---- Fig. 10/11 ----
    p = f"{S}.sine_small_p"
    L += [
        "## Figs. 10 and 11: P reduced tenfold",
        "",
        "![Fig. 10](fig10_small_p.png)",
        "",
        "![Fig. 11](fig11_small_p_estimates.png)",
        "",
    ]

    def settling(run: str) -> str:
        if lookup(res, f"{run}.settling.settled"):
            return q(f"{run}.settling.settling_time", ".3g")
        return f"not settled in {q(f'{run}.settling.observed_for', '.3g')}"

    L += _table(
        ["", "P (paper)", "P / 10"],
        [
            ["settling time, 10 Hz ratio (s)", settling(m), settling(p)],
            ["10 Hz ratio to target, converged", q(f"{m}.ratio_to_target", ".4f"), q(f"{p}.ratio_to_target", ".4f")],
        ]
        + [
            [
                f"settling time, {nm}-hat (s)",
                q(f"{m}.settling.estimates.{nm}", ".3g"),
                q(f"{p}.settling.estimates.{nm}", ".3g"),
            ]
            for nm in estimated
        ]
        + [
            [f"final {nm}-hat", q(f"{m}.estimates.{nm}.final", ".4g"), q(f"{p}.estimates.{nm}.final", ".4g")]
            for nm in estimated
        ],
    )
    L += [
        "",
        f"The runs last {q('sine.sine.duration', 'g')} s and {q('sine.sine_small_p.duration', 'g')} s; "
        "an estimate's settling time is measured against its own final value, so a slow drift late in a run "
        "shows as a late settling time.",
        "",
    ]
    L += [""]

    # ---- Baselines ----
    fe = q(f"{s}.fixed_gain_error", ".0f", 100.0)
    labels = [
        ("", "model-reaching (this library)"),
        ("_mrac_ideal", "model-reference, ideal base sensor"),
        ("_mrac_realistic", "model-reference, band-limited base sensor"),
        ("_fixed", f"fixed-gain skyhook, parameters +{fe} %"),
        ("_passive", "passive (control off)"),
    ]
    L += [
        "## Baselines",
        "",
        "![baselines at 10 Hz](baselines_10hz.png)",
        "",
        "![baselines, transmissibility](baselines_transmissibility.png)",
        "",
    ]
    L += [
        "The model-reference adaptive controller of the paper's refs [14]-[16] makes the plant track a skyhook "
        "reference model driven by a *measured* base velocity, with the same regressor and Lyapunov adaptation; "
        "it runs with an ideal base sensor and with a realistic one (a second-order low-pass at "
        f"{q('base_sensor.bandwidth_hz', 'g')} Hz with white noise of {q('base_sensor.noise_density', 'g')} "
        "(m/s)/√Hz and the ADC: valid only below its bandwidth, like the wheel-hub sensor of the paper's "
        "introduction). The fixed-gain skyhook is the same control law (eq. (10)) with adaptation off and every "
        f"parameter {fe} % above the plant's.",
        "",
    ]
    rows = []
    for suffix, label in labels:
        a, b = f"{S}.sine{suffix}", f"{R}.random{suffix}"
        rows.append(
            [
                label,
                q(f"{a}.ratio_to_target", ".4f"),
                q(f"{a}.tracking_error", ".3g"),
                q(f"{b}.rms_ratio_to_target", ".4f"),
                q(f"{b}.max_abs_deviation_db_skyhook", ".2f"),
                q(f"{b}.tracking_error", ".3g"),
            ]
        )
    L += _table(
        [
            "controller",
            "10 Hz: ratio to target",
            "10 Hz: tracking error",
            "random: rms ratio to target",
            "random: max dev. from skyhook (dB)",
            "random: tracking error",
        ],
        rows,
    )
    L += [""]
    L += ["Where model-reaching wins and where it does not:", ""]
    L += _verdicts(res, q, labels)
    L += [
        "- Why the model-reference controller with a *perfect* base sensor can be closer under random excitation: "
        "it tracks the ideal skyhook model itself, while model-reaching reaches the manifold with the corrected "
        f"geophone (eq. (16)), whose pole pair at {q('geophone.slow_pole_hz', '.2f')} Hz (damping "
        f"{q('geophone.slow_pole_damping', '.2f')}) amplifies base motion near it (Fig. 2, right). That is the "
        "price of needing no base sensor; it shows wherever the excitation reaches low frequencies.",
        "- With a base sensor valid only below its bandwidth, the model-reference controller drives its "
        "reference with the wrong base motion, and the platform follows that error: at the sensor's corner "
        "the error is about the base motion itself, against an isolated platform moving at a small fraction of "
        "it.",
    ]
    L += [
        f"- The model-reaching controller never reads the base sensor: with the band-limited sensor configured "
        f"its 10 Hz ratio is {q(f'{S}.sine_realistic_base.ratio_to_target', '.4f')} (ideal sensor: "
        f"{q(f'{m}.ratio_to_target', '.4f')}).",
        "",
    ]
    return "\n".join(L) + "\n", q.quoted


def _verdicts(res: Results, q: Quoter, labels: list[tuple[str, str]]) -> list[str]:
    """Plain statements from the numbers: for each metric, who is closer to the target than model-reaching."""
    out = []
    metrics = (
        ("sine", "ratio_to_target", "the 10 Hz ratio to the target", True),
        ("sine", "tracking_error", "the 10 Hz tracking error", False),
        ("random", "rms_ratio_to_target", "the random-excitation rms ratio to the target", True),
        ("random", "max_abs_deviation_db_skyhook", "the transmissibility's deviation from the skyhook", False),
        ("random", "tracking_error", "the random-excitation tracking error", False),
    )
    for kind, key, what, around_one in metrics:
        scores = {suffix: float(lookup(res, f"{kind}.{kind}{suffix}.{key}")) for suffix, _ in labels}
        distance = {suffix: abs(v - 1.0) if around_one else abs(v) for suffix, v in scores.items()}
        better = [label for suffix, label in labels[1:] if distance[suffix] < distance[""]]
        base = f"{kind}.{kind}.{key}"
        if better:
            out.append(
                f"- On {what} ({q(base, '.4g')} for model-reaching), model-reaching does **not** win: "
                + "; ".join(
                    f"{lab} is closer ({q(f'{kind}.{kind}{suf}.{key}', '.4g')})"
                    for suf, lab in labels[1:]
                    if lab in better
                )
                + "."
            )
        else:
            out.append(f"- On {what}, model-reaching is closest to the target ({q(base, '.4g')}).")
    return out


def write_report(results: Results, path: Path) -> dict[str, str]:
    """Writes report.md; returns the record of quoted numbers (report.json's ``quoted``)."""
    text, quoted = render_report(results)
    path.write_text(text, encoding="utf-8")
    return quoted
