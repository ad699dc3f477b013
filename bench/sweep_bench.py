"""The robustness study on Dask against the same runs one by one in one process (issue 12).

    python bench/sweep_bench.py [--out DIR] [--workers N] [--serial-runs K]

Runs the built-in ``robustness`` study with ``skyreach.studies.run_study`` (the default local cluster:
one worker, a thread per core; the C++ simulation releases the GIL), then the same runs in a plain loop
in this process (``skyreach.simulate`` and the same metrics, one thread). ``--serial-runs K`` times only
every (576 / K)-th run serially and scales the time (the runs cost about the same; the figure says so).
Prints the wall times, runs/s, their ratio and the per-run time percentiles, and writes DIR/report.md,
DIR/robustness.png and DIR/bench.json. Run it on an otherwise idle machine: the ratio is of two runs
measured in the same process, one after the other.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("build/sweep-bench"), help="output directory")
    ap.add_argument("--workers", type=int, default=None, help="threads of the local cluster (default: cores)")
    ap.add_argument("--serial-runs", type=int, default=0, help="time only this many runs serially (0: all)")
    ap.add_argument(
        "--processes", action="store_true", help="also time a LocalCluster of one single-threaded process per core"
    )
    args = ap.parse_args()

    from skyreach import simulate
    from skyreach.studies import load_study, robustness, run_study
    from skyreach.studies.execute import run_channels
    from skyreach.studies.metrics import measure

    study = load_study("robustness")
    args.out.mkdir(parents=True, exist_ok=True)
    store = args.out / "robustness.zarr"
    if store.exists():
        import shutil

        shutil.rmtree(store)
    t0 = time.perf_counter()
    ds = run_study(study, store=store, workers=args.workers, progress=sys.stderr.isatty())
    parallel = time.perf_counter() - t0
    n = study.size
    in_processes = None
    if args.processes:
        from dask.distributed import Client, LocalCluster

        cores = args.workers or os.cpu_count() or 1
        with LocalCluster(n_workers=cores, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            with Client(cluster) as client:
                t0 = time.perf_counter()
                run_study(study, client=client)
                in_processes = time.perf_counter() - t0

    indices = list(range(n))
    if args.serial_runs:
        indices = indices[:: max(1, n // args.serial_runs)]
    t0 = time.perf_counter()
    per_run = []
    for i in indices:
        t1 = time.perf_counter()
        run = simulate(study.run_scenario(i, channels=run_channels(study, {})))  # as the study records it
        measure(run, study, {})
        per_run.append(time.perf_counter() - t1)
    serial = (time.perf_counter() - t0) * n / len(indices)

    q = np.percentile(per_run, [50, 90, 99, 100])
    report = robustness.report_markdown(ds, wall_time=parallel, serial_time=serial)
    (args.out / "report.md").write_text(report, encoding="utf-8")
    robustness.write_figure(ds, args.out / "robustness.png")
    facts = {
        "runs": n,
        "parallel_wall_s": parallel,
        "parallel_runs_per_s": n / parallel,
        "serial_wall_s": serial,
        "serial_runs_timed": len(indices),
        "serial_runs_per_s": n / serial,
        "speedup": serial / parallel,
        "processes_wall_s": in_processes,
        "serial_run_s_p50_p90_p99_max": q.tolist(),
        "workers": args.workers or os.cpu_count(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
    (args.out / "bench.json").write_text(json.dumps(facts, indent=1) + "\n", encoding="utf-8")
    print(report)
    print(
        f"robustness study: {n} runs, Dask local cluster {parallel:.1f} s ({n / parallel:.2f} runs/s); serially "
        f"{serial:.1f} s ({n / serial:.2f} runs/s, {len(indices)} runs timed); ratio {serial / parallel:.2f}x"
    )
    if in_processes is not None:
        print(f"LocalCluster of {os.cpu_count()} processes: {in_processes:.1f} s ({n / in_processes:.2f} runs/s)")
    print(f"one run serially (simulate + metrics): p50 {q[0]:.3f} s, p90 {q[1]:.3f}, p99 {q[2]:.3f}, max {q[3]:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
