"""The ``skyreach`` command line.

::

    skyreach simulate [--scenario NAME|PATH] [--set section.key=value ...] [--out run.npz] [--record-dir DIR]
    skyreach scenarios            # built-in scenarios
    skyreach keys [SECTION]       # every scenario key, its default and unit
    skyreach plot run.npz --out run.png
    skyreach paper [--out DIR] [--quick] [--full-runs]   # section III: figures, report.md, report.json
    skyreach soak [--out DIR] [--duration S] [--period S]  # issue 10's day-long soak: per-hour table, figure
    skyreach faults [SCENARIO|RUN.npz] [--set ...] [--out run.npz]   # injected faults: the per-fault report
    skyreach sweep STUDY.toml|robustness [--out STORE.zarr] [--resume] [--scheduler ADDRESS]  # studies on Dask
    skyreach sweep plot STORE.zarr --x KEY --y KEY --metric NAME [--sel DIM=VALUE ...]
    skyreach fmu --scenario S [--fmi 2] [--what controller|rig] --out FILE.fmu   # the controller or the rig as an FMU
    skyreach --version

Bad input (an unknown key, a wrong type, a configuration the C++ core refuses, a file that is
missing or cannot be read, a run too large for the memory) prints one line
``skyreach: error: <key or file>: <what is wrong>`` to stderr and exits with status 2. A run longer
than about 2 s of wall time shows its progress on stderr. Ctrl-C stops a run cleanly: ``simulate``
saves the samples simulated so far to ``--out`` and says how many; any command prints
``skyreach: interrupted ...`` and exits with status 130.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from . import scenario as _scenario
from ._files import check_output_path

if TYPE_CHECKING:
    from .simulation import Run

__all__ = ["main", "build_parser", "Progress"]

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

_OUT_OF_MEMORY = (
    "out of memory: this needs more memory than is free; to shrink a run, shorten "
    "simulation.duration, lower controller.sample_rate_hz, or use fewer DOF"
)


def _version() -> str:
    try:
        from ._core import __version__
    except ImportError as e:  # pragma: no cover - broken install
        return f"unknown (compiled module not importable: {e})"
    return str(__version__)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    parser = argparse.ArgumentParser(
        prog="skyreach",
        description="Model-reaching adaptive vibration isolation (Zuo, Slotine & Nayfeh): simulate scenarios.",
    )
    parser.add_argument("--version", action="version", version=f"skyreach {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    sim = sub.add_parser(
        "simulate",
        help="run a scenario and write its arrays to a .npz",
        description="Run a scenario (built-in defaults <- scenario file <- --set overrides) in the C++ simulator.",
    )
    sim.add_argument(
        "--scenario",
        default=_scenario.DEFAULT_SCENARIO,
        metavar="NAME|PATH",
        help="built-in scenario name, or a .toml scenario / .json config / .npz run to re-run "
        f"(default: {_scenario.DEFAULT_SCENARIO})",
    )
    sim.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one key, e.g. plant.mass=2.0, controller.P=[1e13,1e9,3e7,1e2], "
        "excitation.kind=random (TOML literals; repeatable)",
    )
    sim.add_argument(
        "--out",
        type=Path,
        metavar="PATH",
        help="write the run's arrays to this .npz (on Ctrl-C: the samples simulated so far)",
    )
    sim.add_argument(
        "--record-dir",
        type=Path,
        metavar="DIR",
        help="write the records to this new or empty directory as the run goes (one .npy per "
        "channel and run.json; numpy.load reads them); records too big for memory go to a "
        "temporary directory without it",
    )
    sim.add_argument("--compress", action="store_true", help="compress the .npz (smaller, slower)")
    sim.add_argument("--plot", type=Path, metavar="PNG", help="also plot the run to this image file")
    sim.add_argument(
        "--print-config", choices=("toml", "json"), help="print the resolved scenario and exit without simulating"
    )
    sim.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")

    sc = sub.add_parser("scenarios", help="list the built-in scenarios")
    sc.add_argument("--show", metavar="NAME", help="print a built-in scenario, fully resolved, as TOML")

    ks = sub.add_parser("keys", help="list every scenario key with its default")
    ks.add_argument(
        "section",
        nargs="?",
        choices=(*_scenario.SECTIONS, _scenario.FAULTS),
        help="only this section (faults: the keys of each [[faults]] entry)",
    )

    pp = sub.add_parser(
        "paper",
        help="reproduce the paper's experiments (section III) with baselines: figures and a report",
        description="Runs every experiment of the paper's section III in simulation, plus the model-reference, "
        "fixed-gain and passive baselines, and writes PNG figures, report.md, report.json and the "
        "runs' .npz into --out.",
    )
    pp.add_argument(
        "--out", type=Path, default=Path("paper"), metavar="DIR", help="output directory (default: ./paper)"
    )
    pp.add_argument("--quick", action="store_true", help="shortened runs (for tests; the numbers are noisier)")
    pp.add_argument("--jobs", type=int, default=2, metavar="N", help="simulations run at a time (default 2)")
    pp.add_argument("--no-runs", action="store_true", help="do not write the runs' .npz files")
    pp.add_argument(
        "--full-runs",
        action="store_true",
        help="store the runs with every sample in float64 (about 1.2 GB) instead of every 10th sample in float32",
    )
    pp.add_argument(
        "--compare",
        type=Path,
        metavar="OLD_REPORT_JSON",
        help="an earlier report.json: print every number side by side with its old value (and write comparison.md)",
    )

    fa = sub.add_parser(
        "faults",
        help="run a scenario with injected faults ([[faults]]) and print the per-fault report",
        description="Runs a scenario with a fault table (default: the built-in fault-injection) and prints, per "
        "fault: the sample it was detected at and the latency, max |u| during it and whether the output "
        "was the safe one, the change of a-hat during it, and the recovery time (docs/guides/fault-injection.md). "
        "A saved run (.npz or record directory) is reported as recorded.",
    )
    fa.add_argument(
        "scenario",
        nargs="?",
        default="fault-injection",
        metavar="SCENARIO|RUN",
        help="built-in scenario name, .toml scenario, or a saved run to report on (default: fault-injection)",
    )
    fa.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one key, e.g. 'faults[0].value=2e-5' or controller.frozen_samples=20 (repeatable; "
        "a saved run is then simulated again)",
    )
    fa.add_argument("--out", type=Path, metavar="PATH", help="also write the run's arrays to this .npz")
    fa.add_argument(
        "--band",
        type=float,
        metavar="M/S",
        help="recovery band on the rms velocity error (default: 2x its rms over the 1 s before the first fault)",
    )
    fa.add_argument(
        "--window", type=float, default=0.1, metavar="S", help="window of the recovery test's rms (default 0.1 s)"
    )
    fa.add_argument("-q", "--quiet", action="store_true", help="no progress line")
    fa.set_defaults(compress=False)  # what an interrupted run's --out is written with

    so = sub.add_parser(
        "soak",
        help="the day-long soak: paper-random with noisy sensors and a drifting K, plain law and robust "
        "preset, a table per hour",
        description="Runs paper-random for --duration (default 24 h) with both sensor noise densities times "
        "--noise-scale and plant.stiffness_drift = --drift, once with the paper's law and once with the "
        "robust preset's controller settings, one run at a time, and writes soak.md, soak.json, soak.png "
        "and soak-series.npz into --out: per period, the platform/target rms velocity ratio, "
        "max |a-hat - a-hat(end of period 1)| and the step statuses of the recorded rows (the docs' "
        '"Day-long soak", docs/results/soak.md).',
    )
    so.add_argument("--out", type=Path, default=Path("soak"), metavar="DIR", help="output directory (default: ./soak)")
    so.add_argument("--duration", type=float, default=86400.0, metavar="S", help="simulated time (default 86400)")
    so.add_argument("--period", type=float, default=3600.0, metavar="S", help="one row of the table (default 3600)")
    so.add_argument(
        "--settle",
        type=float,
        default=60.0,
        metavar="S",
        help="leave the run's first S seconds (before and just after the engage) out of the ratio (default 60)",
    )
    so.add_argument(
        "--drift",
        type=float,
        default=-0.1,
        metavar="D",
        help="plant.stiffness_drift: K changes by this fraction over the run (default -0.1)",
    )
    so.add_argument(
        "--noise-scale",
        type=float,
        default=10.0,
        metavar="X",
        help="factor on both sensor noise densities of paper-random (default 10)",
    )
    so.add_argument(
        "--record-every",
        type=int,
        default=10,
        metavar="M",
        help="record every M-th sample (default 10; a day is then 2.9 GB per run, on disk)",
    )
    so.add_argument("--seed", type=int, default=1, help="simulation.seed (default 1)")
    so.add_argument("--jobs", type=int, default=1, metavar="N", help="runs at a time (default 1)")
    so.add_argument(
        "--detectors",
        action="store_true",
        help="a third run: the robust preset with the fault-injection scenario's sensor-fault detectors "
        "(their false positives)",
    )
    so.add_argument("--keep-records", action="store_true", help="keep the record directories (DIR/records/)")
    so.add_argument(
        "--from-records",
        action="store_true",
        help="analyse the records an earlier --keep-records soak left in DIR/records/ (same settings) "
        "instead of simulating those runs again; the others are simulated (and kept)",
    )
    so.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one key in both runs (repeatable)",
    )
    so.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")

    sw = sub.add_parser(
        "sweep",
        help="run a grid / Monte Carlo study on Dask into a zarr store ('skyreach sweep plot STORE' draws it)",
        description="Runs a study (a .toml file, or a built-in study: robustness) on a local Dask cluster "
        "(threads) or the dask.distributed scheduler at --scheduler, writing each run's metrics to the zarr "
        "store --out as it finishes. Ctrl-C or a killed process loses only the runs in progress: --resume "
        "continues. 'skyreach sweep plot STORE --x KEY --y KEY --metric NAME' draws the results.",
    )
    sw.add_argument("study", metavar="STUDY", help="a study .toml file, or a built-in study name (robustness)")
    sw.add_argument("--out", type=Path, metavar="STORE", help="the zarr store (default: ./<study name>.zarr)")
    sw.add_argument("--resume", action="store_true", help="continue the study in --out: run only its pending runs")
    sw.add_argument(
        "--retry-failed",
        action="store_true",
        help="with --resume: also run the failed runs again (e.g. those a killed worker took with it)",
    )
    sw.add_argument("--scheduler", metavar="ADDRESS", help="a dask.distributed scheduler, e.g. tcp://10.0.0.5:8786")
    sw.add_argument("--workers", type=int, metavar="N", help="threads of the local cluster (default: one per core)")
    sw.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a key of the study's base scenario (added to its [set]; repeatable)",
    )
    sw.add_argument(
        "--report", type=Path, metavar="DIR", help="also write report.md (and for robustness, robustness.png) to DIR"
    )
    sw.add_argument(
        "--write-every", type=float, default=1.0, metavar="S", help="seconds between writes to the store (default 1)"
    )
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    sp = sub.add_parser(
        "sweep-plot", help=argparse.SUPPRESS, description="Draws a study's results (skyreach sweep plot)."
    )
    sp.prog = "skyreach sweep plot"
    sp.add_argument("store", type=Path, metavar="STORE", help="a study's zarr store")
    sp.add_argument("--metric", default="ratio", metavar="NAME", help="the metric to draw (default: ratio)")
    sp.add_argument("--x", required=True, metavar="KEY", help="the swept key (or dimension) along x")
    sp.add_argument("--y", metavar="KEY", help="the second grid key (heat map) or the colour (random study)")
    sp.add_argument(
        "--sel",
        action="append",
        default=[],
        metavar="DIM=VALUE",
        help="fix another dimension, e.g. --sel variant=fixed_gain --sel plant.friction=0.05 (repeatable)",
    )
    sp.add_argument("--log-x", action="store_true", help="logarithmic x axis")
    sp.add_argument("--out", type=Path, metavar="PNG", help="image file (default: STORE's name with _<metric>.png)")

    fm = sub.add_parser(
        "fmu",
        help="export the controller or the rig as an FMI co-simulation FMU (Simulink, OpenModelica, any FMI tool)",
        description="Writes an FMU of the scenario's controller (--what controller: its controller keys as "
        "parameters) or of its rig (--what rig: the plant, sensors and excitation keys as parameters): "
        "modelDescription.xml with the scenario's values as start values and their units, the binary built "
        "into this installation, and its resources. docs/guides/fmu.md says how to import them into Simulink "
        "and OpenModelica.",
    )
    fm.add_argument(
        "--scenario",
        default=_scenario.DEFAULT_SCENARIO,
        metavar="NAME|PATH",
        help=f"built-in scenario name or scenario file (default: {_scenario.DEFAULT_SCENARIO})",
    )
    fm.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override a key (repeatable)"
    )
    fm.add_argument("--fmi", type=int, default=2, choices=(2, 3), help="FMI version (default 2)")
    from .fmu import FMU_KINDS

    fm.add_argument("--what", default="controller", choices=FMU_KINDS, help="which FMU (default controller)")
    fm.add_argument("--out", type=Path, required=True, metavar="FILE.fmu", help="the FMU to write")

    pl = sub.add_parser("plot", help="plot a run written by 'skyreach simulate --out'")
    pl.add_argument("run", type=Path, help="the .npz run")
    pl.add_argument("--out", type=Path, metavar="PNG", help="image file (default: the run's name with .png)")
    return parser


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .simulation import Run, simulate

    sc = _scenario.load_scenario(args.scenario, args.overrides or None)
    if args.print_config == "toml":
        print(sc.to_toml(), end="")
        return EXIT_OK
    if args.print_config == "json":
        print(sc.to_json(indent=2))
        return EXIT_OK
    # Where the results go is checked before the simulation runs, not after.
    if args.out is not None:
        check_output_path(Run.save_path(args.out), "--out")
    if args.plot is not None:
        from .plot import check_image_path

        check_image_path(args.plot, "--plot")
    from .simulation import RunInterrupted

    progress = None if args.quiet else Progress(sys.stderr, float(sc.get_key("controller.sample_rate_hz")))
    try:
        run = simulate(sc, record_dir=args.record_dir, progress=progress)
    except RunInterrupted as e:
        if progress is not None:
            progress.finish()
        return _interrupted(e.run, args)
    except (ValueError, OSError) as e:
        text = str(e)
        if text.startswith("record_dir: "):  # the option's name, as typed
            raise type(e)("--record-dir: " + text[len("record_dir: ") :]) from None
        raise
    if progress is not None:
        progress.finish()
    written = run.save(args.out, compress=args.compress) if args.out is not None else None
    if args.plot is not None:
        from .plot import plot_run

        plot_run(run, args.plot)
    if not args.quiet:
        print(run.summary(out_path=written))
        if args.plot is not None:
            print(f"plotted    {args.plot}")
    return EXIT_OK


def _interrupted(run: Run, args: argparse.Namespace) -> int:
    """Ctrl-C stopped a simulation: save what was simulated to --out, say how much, exit 130."""
    text = (
        f"skyreach: interrupted after {run.samples} of {run.planned_samples} samples "
        f"({run.duration:g} of {run.planned_samples / run.sample_rate_hz:g} s simulated)"
    )
    if args.out is not None and run.rows > 0:
        written = run.save(args.out, compress=args.compress)
        text += f"; the partial run ({run.rows} rows) is in {written}"
    elif args.out is not None:
        text += f"; nothing to write to {args.out} (no sample was simulated)"
    if run.record_dir is not None:
        text += f"; its records are in {run.record_dir}"
    if args.out is None and run.record_dir is None:
        text += "; nothing saved (give --out to keep a partial run)"
    print(text, file=sys.stderr)
    return EXIT_INTERRUPTED


class Progress:
    """Progress of a simulation on a stream (stderr), from ``simulate(progress=...)``: nothing for
    the first ``after`` seconds of wall time, then one line updated in place on a terminal, or a
    new line every ``every`` seconds otherwise (a log, a pipe)."""

    def __init__(self, stream: TextIO, sample_rate_hz: float, after: float = 2.0, every: float = 10.0) -> None:
        self.stream, self.fs, self.after, self.every = stream, sample_rate_hz, after, every
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.start = time.monotonic()
        self.last: float | None = None

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        elapsed = now - self.start
        if elapsed < self.after or (not self.tty and self.last is not None and now - self.last < self.every):
            return
        self.last = now
        rate = done / elapsed if elapsed > 0 else 0.0
        left = (total - done) / rate if rate > 0 else math.inf
        text = (
            f"simulating {done / self.fs:.6g} of {total / self.fs:.6g} s ({100.0 * done / max(total, 1):.1f} %), "
            f"{_clock(elapsed)} elapsed, about {_clock(left)} left"
        )
        self.stream.write(f"\r{text}\x1b[K" if self.tty else text + "\n")
        self.stream.flush()

    def finish(self) -> None:
        """Clears the terminal line (a log keeps its lines)."""
        if self.tty and self.last is not None:
            self.stream.write("\r\x1b[K")
            self.stream.flush()


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, sec = divmod(rest, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}" if m else f"{sec} s"


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .scenario import parse_override
    from .studies import load_study, run_study

    overrides = dict(parse_override(o) for o in args.overrides)
    study = load_study(args.study, overrides or None)
    store = args.out if args.out is not None else Path(f"{study.name}.zarr")
    if not args.quiet:
        dims = ", ".join(f"{d} ({n})" for d, n in zip(study.dims, study.shape, strict=True))
        print(f"study {study.name}: {study.size} runs over {dims}", file=sys.stderr)
    start = time.perf_counter()
    try:
        ds = run_study(
            study,
            store=store,
            resume=args.resume,
            scheduler=args.scheduler,
            workers=args.workers,
            progress=not args.quiet,
            write_every=args.write_every,
            retry_failed=args.retry_failed,
        )
    except KeyboardInterrupt:
        from .studies import open_results

        done = int((open_results(store)["run_state"] != 0).sum()) if store.exists() else 0
        print(
            f"skyreach: interrupted: {done} of {study.size} runs are in {store}; continue with "
            f"skyreach sweep {args.study} --out {store} --resume",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    wall = time.perf_counter() - start
    state = ds["run_state"].values
    done, failed = int((state == 1).sum()), int((state == 2).sum())
    diverged = int((ds["diverged"].values & (state == 1)).sum())
    print(f"{done} runs done, {failed} failed, {diverged} diverged, in {wall:.1f} s; results in {store}")
    if args.report is not None:
        args.report.mkdir(parents=True, exist_ok=True)
        from .studies import robustness

        if study.name == "robustness":
            text = robustness.report_markdown(ds, wall_time=wall)
            robustness.write_figure(ds, args.report / "robustness.png")
        else:
            text = f"# {study.name}\n\n{done} runs done, {failed} failed, {diverged} diverged; {wall:.1f} s.\n"
        (args.report / "report.md").write_text(text, encoding="utf-8")
        print(text, end="")
    return EXIT_OK


def _cmd_sweep_plot(args: argparse.Namespace) -> int:
    from .studies import open_results
    from .studies.plot import plot_study

    ds = open_results(args.store)
    sel: dict[str, str] = {}
    for item in args.sel:
        key, eq, value = item.partition("=")
        if not eq:
            raise ValueError(f"--sel: expected DIM=VALUE, got {item!r}")
        sel[key.strip()] = value.strip()
    out = args.out if args.out is not None else args.store.with_name(f"{args.store.stem}_{args.metric}.png")
    check_output_path(out, "--out")
    path = plot_study(ds, args.x, args.y, args.metric, out, sel=sel, log_x=args.log_x)
    print(f"written {path}")
    return EXIT_OK


def _cmd_fmu(args: argparse.Namespace) -> int:
    from .fmu import export_fmu

    check_output_path(args.out, "--out")
    sc = _scenario.load_scenario(args.scenario, args.overrides or None)
    path = export_fmu(sc, args.out, fmi=args.fmi, what=args.what)
    print(f"written {path} (FMI {args.fmi}.0 co-simulation, {args.what}, scenario {sc.name})")
    return EXIT_OK


def _cmd_scenarios(args: argparse.Namespace) -> int:
    if args.show:
        print(_scenario.load_scenario(args.show).to_toml(), end="")
        return EXIT_OK
    builtins = _scenario.builtin_scenarios()
    width = max(len(n) for n in builtins)
    for name, description in builtins.items():
        default = " (default)" if name == _scenario.DEFAULT_SCENARIO else ""
        print(f"{name:<{width}}  {description}{default}")
    return EXIT_OK


def _cmd_keys(args: argparse.Namespace) -> int:
    defaults = _scenario.load_scenario(_scenario.DEFAULT_SCENARIO)
    for section in (
        _scenario.SECTIONS if args.section is None else () if args.section == _scenario.FAULTS else (args.section,)
    ):
        print(f"[{section}]")
        for key in _scenario.keys(section):
            value = defaults.get_key(key.dotted)
            shown = "(not set)" if value is None else _scenario.toml_value(value)
            unit = f" [{key.unit}]" if key.unit else ""
            choices = f" ({' | '.join(key.choices)})" if key.choices else ""
            print(f"  {key.name} = {shown}    # {key.doc}{unit}{choices}")
    if args.section in (None, _scenario.FAULTS):  # an array of tables: no defaults, none in paper-10hz
        print(f"[[{_scenario.FAULTS}]]    # one table per injected fault (docs/guides/fault-injection.md)")
        for key in _scenario.keys(_scenario.FAULTS):
            unit = f" [{key.unit}]" if key.unit else ""
            choices = f" ({' | '.join(key.choices)})" if key.choices else ""
            print(f"  {key.name}    # {key.doc}{unit}{choices}")
    return EXIT_OK


def _cmd_plot(args: argparse.Namespace) -> int:
    from .plot import check_image_path, plot_run
    from .simulation import Run

    out = args.out if args.out is not None else args.run.with_suffix(".png")
    check_image_path(out, "--out")
    run = Run.load(args.run)
    plot_run(run, out)
    print(f"plotted    {out}")
    return EXIT_OK


def _cmd_paper(args: argparse.Namespace) -> int:
    from .paper import main_paper

    if args.jobs < 1:
        raise ValueError(f"--jobs: must be at least 1, got {args.jobs}")
    main_paper(
        args.out,
        quick=args.quick,
        jobs=args.jobs,
        save_runs=not args.no_runs,
        full_runs=args.full_runs,
        compare=args.compare,
    )
    return EXIT_OK


def _cmd_faults(args: argparse.Namespace) -> int:
    from .faults import fault_report
    from .simulation import Run, RunInterrupted, simulate

    path = Path(args.scenario)
    saved = path.suffix.lower() == ".npz" or (path.is_dir() and (path / "run.json").exists())
    if args.out is not None:
        check_output_path(Run.save_path(args.out), "--out")
    if saved and not args.overrides:
        run = Run.load(path)
        if args.out is not None:
            run.save(args.out)
    else:
        sc = _scenario.load_scenario(args.scenario, args.overrides or None)
        progress = None if args.quiet else Progress(sys.stderr, float(sc.get_key("controller.sample_rate_hz")))
        try:
            run = simulate(sc, progress=progress)
        except RunInterrupted as e:
            if progress is not None:
                progress.finish()
            return _interrupted(e.run, args)
        if progress is not None:
            progress.finish()
        if args.out is not None:
            run.save(args.out)
    report = fault_report(run, band=args.band, window=args.window)
    print(
        f"scenario   {run.scenario_name}: {run.duration:g} s, engaged at "
        f"{run.engage_time if run.engage_time is not None else float('nan'):g} s, {report.faults} faults"
    )
    print(report.table())
    return EXIT_OK


_COMMANDS = {
    "simulate": _cmd_simulate,
    "scenarios": _cmd_scenarios,
    "keys": _cmd_keys,
    "plot": _cmd_plot,
    "paper": _cmd_paper,
    "faults": _cmd_faults,
    "sweep": _cmd_sweep,
    "sweep-plot": _cmd_sweep_plot,
    "fmu": _cmd_fmu,
}


def _cmd_soak(args: argparse.Namespace) -> int:
    from .soak import SoakSettings, main_soak

    settings = SoakSettings(
        duration=args.duration,
        period=args.period,
        settle=args.settle,
        drift=args.drift,
        noise_scale=args.noise_scale,
        record_every=args.record_every,
        seed=args.seed,
        overrides=tuple(args.overrides),
        detectors=args.detectors,
    )
    main_soak(
        args.out,
        settings,
        jobs=args.jobs,
        keep_records=args.keep_records,
        quiet=args.quiet,
        from_records=args.from_records,
    )
    return EXIT_OK


_COMMANDS["soak"] = _cmd_soak


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``skyreach`` console script. Returns the exit status."""
    try:
        parser = build_parser()
        argv = list(sys.argv[1:] if argv is None else argv)
        if argv[:2] == ["sweep", "plot"]:  # 'sweep plot' is its own command
            argv = ["sweep-plot", *argv[2:]]
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        return _COMMANDS[args.command](args)
    except (ValueError, OSError) as e:  # ScenarioError, FileError, C++ config errors
        return _error(str(e) or type(e).__name__)
    except MemoryError:
        return _error(_OUT_OF_MEMORY)
    except RecursionError:
        return _error("input nested too deeply (lists inside lists)")
    except KeyboardInterrupt:
        print("skyreach: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _error(text: str) -> int:
    message = " ".join(text.split())  # one line
    print(f"skyreach: error: {message}", file=sys.stderr)
    return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
