"""The day-long soak (issue 10): paper-random for 24 simulated hours with ten times the sensor
noise and the plant's stiffness drifting over the day, run with the paper's law and with the
``robust`` preset's controller settings (and with ``--detectors`` a third run, the robust preset
with the fault-injection scenario's sensor-fault detectors), and a table per hour of

- the platform/target ratio: rms platform velocity over rms ideal-skyhook velocity (DOF 0), leaving out the
  run's first ``settle`` seconds (the passive platform before the engage at 5 s and the engage
  transient: the skyhook target isolates 2-40 Hz base motion ~170x, so those seconds would swamp
  the first hour);
- max |a-hat - a-hat(1 h)| per parameter (k, c, m, f), a-hat(1 h) the estimate at the end of the
  first period;
- the step statuses (``status`` channel): how many recorded rows had each status other than ok.

::

    skyreach soak [--out DIR] [--duration S] [--period S] [--settle S] [--drift D] [--noise-scale X]
                  [--record-every M] [--seed N] [--detectors] [--jobs N] [--keep-records]
                  [--from-records] [--set KEY=VALUE ...]

The runs record ``platform_velocity``, ``target_velocity``, ``params`` and ``status`` on every
M-th sample (float32) into record directories on disk (a day at M = 10: 2.9 GB per run), which
are read back an hour at a time, memory-mapped, and deleted unless ``--keep-records``. Writes
``soak.md``, ``soak.json``, ``soak.png`` (a-hat over the run) and ``soak-series.npz`` (what the
figure shows) into DIR. The status counts are of the recorded rows: with M > 1 a fault shorter
than M samples can fall between them.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import sys
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .paper import json_ready
from .scenario import Scenario, load_scenario, read_builtin

__all__ = [
    "SoakSettings",
    "soak_scenarios",
    "period_table",
    "run_soak",
    "write_markdown",
    "combined_table",
    "plot_soak",
    "RECORDED",
    "RUNS",
    "DETECT",
]

#: The channels a soak run records.
RECORDED = ("platform_velocity", "target_velocity", "params", "status")
#: The two runs: the paper's law, and the robust preset's controller settings; with
#: ``detectors``, a third: the robust preset with the built-in fault-injection scenario's
#: sensor-fault detectors (its [controller] table, without its faults).
RUNS = ("plain", "robust")
DETECT = "detect"
TITLES = {
    "plain": "plain law (eq. 12)",
    "robust": "robust preset's controller settings",
    DETECT: "robust preset + the fault-injection scenario's sensor-fault detectors",
}
_FORMAT = "skyreach-soak-1"
_SERIES_POINTS = 20000  # per run, for the figure


@dataclass(frozen=True)
class SoakSettings:
    """What a soak runs. ``noise_scale`` multiplies both of paper-random's sensor noise densities
    (``sensors.gap_noise_density`` and ``sensors.geophone_noise_density``); ``drift`` is
    ``plant.stiffness_drift``, the relative change of K over the run."""

    duration: float = 86400.0  # s
    period: float = 3600.0  # s, one row of the table
    settle: float = 60.0  # s: the rows before it are left out of the ratio
    drift: float = -0.1
    noise_scale: float = 10.0
    record_every: int = 10
    seed: int = 1
    overrides: tuple[str, ...] = ()  # --set, applied to every run
    detectors: bool = False  # also the DETECT run

    @property
    def runs(self) -> tuple[str, ...]:
        return RUNS + ((DETECT,) if self.detectors else ())

    def check(self) -> None:
        for name, v in (("--duration", self.duration), ("--period", self.period), ("--noise-scale", self.noise_scale)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be a number > 0, got {v!r}")
        if not (isinstance(self.settle, (int, float)) and 0 <= self.settle < self.period):
            raise ValueError(
                f"--settle: must be a time >= 0 (s) within the first period ({self.period:g} s), got {self.settle!r}"
            )
        if self.period > self.duration:
            raise ValueError(f"--period: {self.period:g} s is longer than the run ({self.duration:g} s, --duration)")
        if not (isinstance(self.record_every, int) and self.record_every >= 1):
            raise ValueError(f"--record-every: must be a whole number of samples >= 1, got {self.record_every!r}")


def soak_scenarios(settings: SoakSettings) -> dict[str, Scenario]:
    """The resolved scenarios: paper-random with the soak's noise, drift, length and records,
    without and with the controller keys of the built-in ``robust`` scenario (its whole
    [controller] table; its [sensors] gap noise is superseded by the soak's), and with
    ``detectors`` those of the built-in ``fault-injection`` scenario on top (not its faults)."""
    base = load_scenario("paper-random")
    common: dict[str, Any] = {
        "simulation.duration": float(settings.duration),
        "simulation.seed": int(settings.seed),
        "simulation.record_every": int(settings.record_every),
        "simulation.record": list(RECORDED),
        "simulation.record_dtype": "float32",
        "plant.stiffness_drift": float(settings.drift),
        "sensors.gap_noise_density": settings.noise_scale * float(base.get_key("sensors.gap_noise_density")),
        "sensors.geophone_noise_density": settings.noise_scale * float(base.get_key("sensors.geophone_noise_density")),
    }
    robust = {f"controller.{k}": v for k, v in read_builtin("robust").get("controller", {}).items()}
    detectors = read_builtin("fault-injection").get("controller", {})
    detect = {**robust, **{f"controller.{k}": v for k, v in detectors.items()}}
    extras = {"plain": {}, "robust": robust, DETECT: detect}
    out: dict[str, Scenario] = {}
    for name in settings.runs:
        extra = extras[name]
        sc = base.with_overrides({**common, **extra})
        if settings.overrides:
            sc = sc.with_overrides(list(settings.overrides))
        sc.name = f"soak-{name}"
        out[name] = sc
    return out


def _status_names() -> list[str]:
    """StepStatus names by value ("ok", "saturated", ..., "geophone_disconnected")."""
    from . import _core

    by_value = {int(v): k.lower() for k, v in _core.StepStatus.__members__.items()}
    return [by_value.get(i, str(i)) for i in range(max(by_value) + 1)]


def period_table(run: Any, period: float, drift: float, settle: float = 0.0) -> list[dict[str, Any]]:
    """The per-period rows of a run (a :class:`Run` recording :data:`RECORDED`), read a period at a
    time (a memory-mapped record stays on disk). Period i holds the rows with t in
    [i period, (i + 1) period); its ratio leaves out the rows with t < settle."""
    t = run["t"]
    rows = len(t)
    fs = run.sample_rate_hz
    per = max(1, int(round(period * fs / run.record_every)))  # rows per period
    ref_row = min(per, rows) - 1  # a-hat(1 h): the last row of the first period
    ref = np.asarray(run["params"][ref_row], dtype=float)
    true = np.asarray(run["true_params"], dtype=float)
    names = list(run.param_names)
    total = run.samples / fs  # the drift's time base (rig.hpp: the run's length)
    status_names = _status_names()
    out: list[dict[str, Any]] = []
    first_settled = int(np.searchsorted(np.asarray(t[:per], dtype=float), settle)) if settle > 0 else 0
    for i, start in enumerate(range(0, rows, per)):
        sl = slice(start, min(start + per, rows))
        settled = slice(max(start, first_settled), sl.stop)
        pv = np.asarray(run["platform_velocity"][settled, 0], dtype=float)
        tv = np.asarray(run["target_velocity"][settled, 0], dtype=float)
        p = np.asarray(run["params"][sl], dtype=float)
        st = np.bincount(np.asarray(run["status"][sl], dtype=np.int64), minlength=len(status_names))
        t_end = float(t[sl.stop - 1])
        counts = {(status_names[k] if k < len(status_names) else str(k)): int(c) for k, c in enumerate(st) if c}
        out.append(
            {
                "period": i + 1,
                "t_start": float(t[start]),
                "t_end": t_end,
                "rows": sl.stop - start,
                "ratio": float(np.sqrt(np.mean(pv * pv) / np.mean(tv * tv))) if pv.size else math.nan,
                "ratio_from": float(t[settled.start]) if pv.size else math.nan,
                "max_deviation": {n: float(v) for n, v in zip(names, np.max(np.abs(p - ref), axis=0), strict=True)},
                "estimates_end": {n: float(v) for n, v in zip(names, p[-1], strict=True)},
                "true_stiffness_end": float(true[0] * (1.0 + drift * t_end / total)),
                "status_rows": counts,
            }
        )
    return out


def _series(run: Any, points: int = _SERIES_POINTS) -> tuple[np.ndarray, np.ndarray]:
    step = max(1, len(run["t"]) // points)
    return np.asarray(run["t"][::step], dtype=float), np.asarray(run["params"][::step], dtype=float)


def _machine() -> dict[str, Any]:
    info: dict[str, Any] = {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
    }
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            model = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), None)
        if model:
            info["cpu_model"] = model
    except OSError:
        pass
    if hasattr(os, "getloadavg"):
        info["load_average_at_start"] = os.getloadavg()[0]
    return info


def run_soak(
    out: str | os.PathLike[str],
    settings: SoakSettings = SoakSettings(),
    jobs: int = 1,
    keep_records: bool = False,
    progress: Callable[[str], None] | None = None,
    sim_progress: Callable[[str], Callable[[int, int], Any] | None] | None = None,
    from_records: bool = False,
) -> dict[str, Any]:
    """Runs both soak runs (``jobs`` at a time), writes soak.md, soak.json, soak.png and
    soak-series.npz into ``out``, and returns what soak.json holds. ``sim_progress(name)`` may
    give a ``progress(done, total)`` callback for each run. ``from_records``: analyse the records
    an earlier soak kept in ``out``/records (``keep_records``) instead of simulating those runs
    again (they must be of these settings' scenarios); the runs without records are simulated."""
    from .simulation import Run, simulate

    settings.check()
    if jobs < 1:
        raise ValueError(f"--jobs: must be at least 1, got {jobs}")
    say = progress if progress is not None else (lambda m: print(m, file=sys.stderr, flush=True))
    scenarios = soak_scenarios(settings)
    keep_records = keep_records or from_records
    for sc in scenarios.values():  # refused before anything is written or run
        sc.to_config().validate()
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    records = out_dir / "records"
    names = settings.runs
    reuse: set[str] = set()
    for name in names:
        kept = (records / name).exists() and any((records / name).iterdir())
        if kept and not from_records:
            raise ValueError(
                f"{records / name}: holds the records of an earlier soak; remove it first (or analyse "
                "them again with --from-records)"
            )
        if kept:
            # Resolved again, so that keys added since (at their defaults) compare equal.
            recorded = Scenario.from_json(Run.open(records / name).config_json, name=scenarios[name].name)
            if recorded != scenarios[name]:
                raise ValueError(
                    f"{records / name}: recorded with other settings than these (--duration, --drift, "
                    "--noise-scale, --record-every, --seed, --set); give the ones it was run with"
                )
            reuse.add(name)
    machine = _machine()

    def one(name: str) -> dict[str, Any]:
        folder = records / name
        # What the simulating soak knew besides the records (its CPU time, the machine), kept next to them.
        facts_file = records / f"{name}.soak.json"
        if name in reuse:
            say(f"soak: {name}: the records in {folder}")
            run = Run.open(folder)
            facts = json.loads(facts_file.read_text(encoding="utf-8")) if facts_file.exists() else {}
        else:
            say(
                f"soak: {name}: {settings.duration:g} s of paper-random "
                f"({scenarios[name].get_key('controller.sample_rate_hz'):g} Hz), every {settings.record_every}th "
                f"sample recorded into {folder}"
            )
            folder.mkdir(parents=True, exist_ok=True)
            cpu0 = time.thread_time()
            run = simulate(
                scenarios[name], record_dir=folder, progress=sim_progress(name) if sim_progress is not None else None
            )
            facts = {"thread_cpu_time": time.thread_time() - cpu0, "machine": machine}
            if keep_records:
                facts_file.write_text(json.dumps(facts) + "\n", encoding="utf-8")
            say(
                f"soak: {name}: simulated in {run.wall_time:.1f} s wall ({run.samples / run.wall_time:.3g} "
                "samples/s); analysing"
            )
        table = period_table(run, settings.period, settings.drift, settings.settle)
        t, params = _series(run)
        result = {
            "scenario": json.loads(run.config_json),
            "wall_time": run.wall_time,
            "thread_cpu_time": facts.get("thread_cpu_time", math.nan),
            "machine": facts.get("machine"),
            "samples": run.samples,
            "rows": run.rows,
            "record_every": run.record_every,
            "param_names": list(run.param_names),
            "true_params": [float(v) for v in run["true_params"]],
            "reference_estimates": dict(table[0]["estimates_end"]),
            "friction_events": int(run["friction_events"][()]),
            "periods": table,
            "_series": (t, params),
        }
        del run
        if not keep_records:
            shutil.rmtree(folder)
        return result

    start = time.perf_counter()
    if jobs == 1:
        results = {name: one(name) for name in names}
    else:
        with ThreadPoolExecutor(max_workers=min(jobs, len(names))) as pool:
            futures = {name: pool.submit(one, name) for name in names}
            results = {name: f.result() for name, f in futures.items()}
    if not keep_records and records.exists() and not any(records.iterdir()):
        records.rmdir()
    series = {name: results[name].pop("_series") for name in names}
    np.savez(
        out_dir / "soak-series.npz",
        **{f"{n}_t": series[n][0] for n in names},
        **{f"{n}_params": series[n][1] for n in names},
        param_names=np.array(results[names[0]]["param_names"], dtype=str),
    )
    report: dict[str, Any] = {
        "format": _FORMAT,
        "version": _version(),
        "settings": {
            **asdict(settings),
            "overrides": list(settings.overrides),
            "scaled": {
                k: scenarios["plain"].get_key(k)
                for k in ("sensors.gap_noise_density", "sensors.geophone_noise_density")
            },
            "recorded": list(RECORDED),
        },
        "machine": machine,
        "wall_time": time.perf_counter() - start,
        "jobs": jobs,
        "runs": results,
    }
    figure = plot_soak(series, report, out_dir / "soak.png")
    report["figure"] = figure.name
    (out_dir / "soak.json").write_text(
        json.dumps(json_ready(report), indent=1, allow_nan=False) + "\n", encoding="utf-8"
    )
    (out_dir / "soak.md").write_text(write_markdown(report), encoding="utf-8")
    return report


def _version() -> str:
    from . import _core

    return str(_core.__version__)


def _fmt(v: float, digits: int = 3) -> str:
    if v == 0:
        return "0"
    return f"{v:.{digits}g}"


def _ratio(p: Mapping[str, Any]) -> str:
    return "—" if p["ratio"] is None or not math.isfinite(p["ratio"]) else f"{p['ratio']:.4f}"


def _statuses(p: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} {v}" for k, v in p["status_rows"].items() if k.lower() != "ok") or "—"


def combined_table(report: Mapping[str, Any]) -> str:
    """Every run side by side, one row per period: each cell "plain / robust [/ detect]"."""
    runs = list(report["runs"])
    first = report["runs"][runs[0]]
    names = first["param_names"]
    unit = "h" if report["settings"]["period"] == 3600.0 else f"× {report['settings']['period']:g} s"
    lines = [
        f"| {unit} | true k at end | ratio | {names[0]}̂ at end | "
        + " | ".join(f"max \\|Δ{n}̂\\|" for n in names)
        + " | statuses |",
        "| " + " | ".join(["---"] * (5 + len(names))) + " |",
    ]
    for i, p0 in enumerate(first["periods"]):
        ps = [report["runs"][n]["periods"][i] for n in runs]
        cells = [
            str(p0["period"]),
            f"{p0['true_stiffness_end']:.1f}",
            " / ".join(_ratio(p) for p in ps),
            " / ".join(f"{p['estimates_end'][names[0]]:.1f}" for p in ps),
        ]
        cells += [" / ".join(_fmt(p["max_deviation"][n]) for p in ps) for n in names]
        cells.append(" / ".join(_statuses(p) for p in ps))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_markdown(report: Mapping[str, Any]) -> str:
    """The per-period tables of the runs as markdown: all side by side, then one per run."""
    s = report["settings"]
    unit = "h" if s["period"] == 3600.0 else f"× {s['period']:g} s"
    lines = [
        f"# Soak: paper-random, {s['duration'] / 3600:g} h",
        "",
        f"Sensor noise × {s['noise_scale']:g} (sensors.gap_noise_density = "
        f"{s['scaled']['sensors.gap_noise_density']:g} "
        f"m/√Hz, sensors.geophone_noise_density = {s['scaled']['sensors.geophone_noise_density']:g} (m/s)/√Hz), "
        f"plant.stiffness_drift = {s['drift']:g} over the run, seed {s['seed']}, records every "
        f"{s['record_every']}th sample. ratio: rms platform / rms target velocity over the period (from "
        f"t = {s['settle']:g} s on); "
        f"max |Δâ|: max |â − â(end of period 1)| over the period; statuses: recorded rows (every "
        f"{s['record_every']}th sample) with a status other than ok.",
        "",
        f"## All runs: {' / '.join(report['runs'])}",
        "",
        combined_table(report),
    ]
    for name in report["runs"]:
        r = report["runs"][name]
        names = r["param_names"]
        ref = r["reference_estimates"]
        title = TITLES.get(name, name)
        cpu = r.get("thread_cpu_time")
        cpu_text = f", {cpu:.0f} s CPU ({r['samples'] / cpu:.3g} samples/s)" if cpu and math.isfinite(cpu) else ""
        lines += [
            f"## {title}: {r['wall_time']:.0f} s wall{cpu_text}",
            "",
            "â(end of period 1) = " + ", ".join(f"{n} {_fmt(ref[n], 5)}" for n in names),
            "",
            f"| {unit} | ratio | k̂ at end | true k at end | "
            + " | ".join(f"max \\|Δ{n}\\|" for n in names)
            + " | statuses |",
            "| " + " | ".join(["---"] * (5 + len(names))) + " |",
        ]
        for p in r["periods"]:
            lines.append(
                f"| {p['period']} | {_ratio(p)} | {p['estimates_end'][names[0]]:.1f} | "
                f"{p['true_stiffness_end']:.1f} | "
                + " | ".join(_fmt(p["max_deviation"][n]) for n in names)
                + f" | {_statuses(p)} |"
            )
        lines.append("")
    return "\n".join(lines)


def plot_soak(
    series: Mapping[str, tuple[np.ndarray, np.ndarray]], report: Mapping[str, Any], path: str | os.PathLike[str]
) -> Path:
    """a-hat over the run for both runs, one panel per parameter, with the true values (k drifting)
    and the robust preset's box."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    runs = list(series)
    first = report["runs"][runs[0]]
    names, true = first["param_names"], first["true_params"]
    s = report["settings"]
    box = report["runs"]["robust"]["scenario"]["controller"]
    lo, hi = box.get("projection_min"), box.get("projection_max")
    fig, axes = plt.subplots(
        len(names), 1, figsize=(9, 2.3 * len(names)), sharex=True, constrained_layout=True, squeeze=False
    )
    scale = 3600.0 if s["duration"] >= 7200 else 1.0
    for j, (ax, n) in enumerate(zip(axes[:, 0], names, strict=True)):
        for name in runs:
            t, p = series[name]
            label = {"plain": "plain law", "robust": "robust preset", DETECT: "robust + detectors"}.get(name, name)
            ax.plot(t / scale, p[:, j], ":" if name == DETECT else "-", lw=0.8, label=label)
        t = series[runs[0]][0]
        truth = true[j] * (1.0 + s["drift"] * t / s["duration"]) if j == 0 else np.full_like(t, true[j])
        ax.plot(t / scale, truth, "k--", lw=0.8, label="true")
        if isinstance(lo, list) and isinstance(hi, list) and j < len(lo):
            for b in (lo[j], hi[j]):
                ax.axhline(b, color="0.6", lw=0.6, ls=":")
        allp = np.concatenate([series[name][1][:, j] for name in runs] + [truth])
        a, b = np.nanpercentile(allp, [0.5, 99.5])
        pad = 0.1 * max(b - a, abs(true[j]) * 0.05, 1e-12)
        ax.set_ylim(a - pad, b + pad)
        ax.set_ylabel(f"$\\hat{{{n}}}$")
        if j == 0:
            ax.legend(loc="best", ncols=3)
    axes[-1, 0].set_xlabel("time (h)" if scale == 3600.0 else "time (s)")
    axes[0, 0].set_title(
        f"paper-random, sensor noise × {s['noise_scale']:g}, K drifting {100 * s['drift']:+g} % over "
        f"{s['duration'] / scale:g} {'h' if scale == 3600.0 else 's'}: â (the robust preset's box "
        "dotted)"
    )
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main_soak(
    out: str | os.PathLike[str],
    settings: SoakSettings,
    jobs: int = 1,
    keep_records: bool = False,
    quiet: bool = False,
    from_records: bool = False,
) -> dict[str, Any]:
    """``skyreach soak``: run_soak with progress on stderr; prints where the results are."""
    from .cli import Progress

    settings.check()
    fs = float(soak_scenarios(settings)["plain"].get_key("controller.sample_rate_hz"))

    def sim_progress(name: str) -> Callable[[int, int], Any] | None:
        return None if quiet or jobs > 1 else Progress(sys.stderr, fs)

    report = run_soak(
        out,
        settings,
        jobs=jobs,
        keep_records=keep_records,
        progress=(lambda m: None) if quiet else None,
        sim_progress=sim_progress,
        from_records=from_records,
    )
    if not quiet:
        print(f"wrote      {Path(out) / 'soak.md'}, soak.json, soak.png, soak-series.npz")
        for name in report["runs"]:
            r = report["runs"][name]
            last = r["periods"][-1]
            print(
                f"{name:<7}    {r['wall_time']:.0f} s wall; last period ratio {last['ratio']:.4f}, "
                f"max |Δk̂| {last['max_deviation'][r['param_names'][0]]:.3g}"
            )
    return report
