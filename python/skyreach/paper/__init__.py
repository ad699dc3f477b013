"""``skyreach paper``: the paper's section III experiments in simulation, with baselines.

The package's modules import one way only:

- :mod:`~skyreach.paper.settings`: durations, windows and every experiment (:data:`EXPERIMENTS`);
- :mod:`~skyreach.paper.experiments`: running them (built-in scenarios with overrides, simulated in C++);
- :mod:`~skyreach.paper.metrics`: every number, measured with :mod:`skyreach.analysis`, as frozen
  dataclasses (:class:`Results`, which is report.json); the definitions are in its docstring;
- :mod:`~skyreach.paper.figures` and :mod:`~skyreach.paper.report`: the PNG figures and report.md;
- :mod:`~skyreach.paper.compare`: two report.json files side by side;
- this module: :func:`main_paper`, which runs them in turn.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from .compare import compare_results, comparison_markdown
from .experiments import check_full_records, experiment_overrides, run_experiments
from .figures import write_figures
from .metrics import Results, RunsStorage, Timing, compute_results, json_ready
from .report import LITERALS, lookup, render_report, write_report
from .settings import (
    BASELINES,
    COMPACT_RECORD_DTYPE,
    COMPACT_RECORD_EVERY,
    EXPERIMENTS,
    FULL_RECORD,
    Experiment,
    PaperSettings,
)

__all__ = [
    "BASELINES",
    "COMPACT_RECORD_DTYPE",
    "COMPACT_RECORD_EVERY",
    "EXPERIMENTS",
    "FULL_RECORD",
    "LITERALS",
    "Experiment",
    "PaperSettings",
    "Results",
    "check_full_records",
    "compare_results",
    "comparison_markdown",
    "compute_results",
    "experiment_overrides",
    "json_ready",
    "lookup",
    "main_paper",
    "render_report",
    "run_experiments",
    "write_figures",
    "write_report",
]


def _read_old(path: str | os.PathLike[str]) -> dict[str, Any]:
    try:
        old = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ValueError(f"compare: cannot read {os.fspath(path)!r} as a report.json ({e})") from None
    if not isinstance(old, dict) or "sine" not in old:
        raise ValueError(f"compare: {os.fspath(path)!r} is not a report.json of skyreach paper")
    return old


def main_paper(
    out: str | os.PathLike[str],
    quick: bool = False,
    jobs: int = 2,
    save_runs: bool = True,
    progress: Callable[[str], None] | None = None,
    full_runs: bool = False,
    compare: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """Runs everything, writes the figures, report.md, report.json and the runs' .npz into ``out``;
    returns report.json's content. The figures and numbers come from the full runs in memory; the
    runs are stored compact (:data:`COMPACT_RECORD_EVERY`, :data:`COMPACT_RECORD_DTYPE`) unless
    ``full_runs``. ``compare``: an earlier report.json, printed side by side with the new numbers
    and written to comparison.md."""
    say = progress if progress is not None else (lambda m: print(m, file=sys.stderr, flush=True))
    old = _read_old(compare) if compare is not None else None  # before the runs: a bad path fails at once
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
    results = replace(results, figures={k: p.name for k, p in figures.items()})
    if save_runs:
        runs_dir = out_dir / "runs"
        runs_dir.mkdir(exist_ok=True)
        stored = 0
        for key in list(runs):
            run = (
                runs[key] if full_runs else runs[key].decimated(COMPACT_RECORD_EVERY, record_dtype=COMPACT_RECORD_DTYPE)
            )
            stored += run.save(runs_dir / f"{key}.npz").stat().st_size
            del runs[key]  # the full run is no longer needed
        results = replace(
            results,
            runs={exp.key: f"runs/{exp.key}.npz" for exp in EXPERIMENTS},
            runs_storage=RunsStorage(
                record_every=1 if full_runs else COMPACT_RECORD_EVERY,
                record_dtype="float64" if full_runs else COMPACT_RECORD_DTYPE,
                bytes=stored,
            ),
        )
    results = replace(
        results, timing=Timing(simulation_wall_time=sim_wall, total_wall_time=time.perf_counter() - start, jobs=jobs)
    )
    clean = results.to_dict()
    clean["quoted"] = write_report(results, out_dir / "report.md")
    (out_dir / "report.json").write_text(json.dumps(clean, indent=2) + "\n", encoding="utf-8")
    runs_text = f", runs/*.npz ({results.runs_storage.bytes / 1e6:.0f} MB)" if results.runs_storage is not None else ""
    say(
        f"wrote {out_dir / 'report.md'}, report.json, {len(figures)} figures{runs_text} in "
        f"{time.perf_counter() - start:.1f} s"
    )
    if old is not None:
        assert compare is not None
        table = comparison_markdown(compare_results(old, clean), os.fspath(compare), os.fspath(out_dir / "report.json"))
        (out_dir / "comparison.md").write_text(table, encoding="utf-8")
        print(table, end="")
        say(f"wrote {out_dir / 'comparison.md'}")
    return clean
