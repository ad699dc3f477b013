"""Python-side performance: Controller.step() through the bindings, the batch Controller.process(),
the batch simulate() on paper-10hz and coupled-3dof, a pure-NumPy closed loop
(bench/numpy_baseline.py), and scipy.signal.lsim (and python-control's forced_response, where it is
installed) on the linear open loop, as the baselines.

    python bench/python_bench.py [--quick] [--json FILE]

What is measured (every number on the same machine, in one run):

- step(): a Controller built from the paper-10hz configuration is fed the sensor stream recorded
  from a paper-10hz run (measured_relative_displacement and measured_velocity, after the ADCs),
  disengaged for 5 s, then engaged. Every call is timed on its own with time.perf_counter_ns();
  the median and p99 are over the engaged calls that adapted (status OK). Two argument types:
  Python floats (the scalar overload) and 1-element float64 numpy arrays (the Eigen::Ref overload,
  no copy). The cost of a perf_counter_ns() pair is measured and reported, not subtracted; the
  mean per call of an untimed loop is reported beside it.
- process(): the same stream in one call; the per-sample cost of the engaged part.
- simulate(): skyreach.simulate("paper-10hz") (25 s, 250 000 control samples) and
  skyreach.simulate("coupled-3dof") (20 s; target >= 2e6 samples/s), every array recorded, with the
  default (exact) integrator and with simulation.integrator = "rk4"; samples per second of the C++
  call (Run.wall_time), median of several runs, and the realtime factor.
- NumPy baseline: bench/numpy_baseline.py on paper-10hz shortened (2 s, engaged at 1 s; --quick:
  0.5 s), with the C++ run's base motion; numpy_ratio = simulate samples/s / baseline samples/s.
  The same ratio against C++ on the identical shortened scenario is reported beside it.
- lsim: paper-10hz's plant and sensors with OPEN_LOOP_OVERRIDES (no friction, noise or
  quantisation, never engaged: a linear system from the base motion and the command to the two
  readings) as a scipy.signal.StateSpace, driven by the simulator's base motion and a zero command
  over 25 s (--quick 5 s); its readings are checked against the simulator's on the same overrides.
  bench/sim_bench.cpp times the simulator's rig stepping the same open loop (open_loop_rig_config()
  in bench_simulation.hpp); bench/report.py prints the ratio. python-control's forced_response is
  timed on the same model if `control` is installed (optional: pip install control).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import skyreach
from skyreach import _core

HERE = Path(__file__).resolve().parent


def load_numpy_baseline() -> Any:
    spec = importlib.util.spec_from_file_location("numpy_baseline", HERE / "numpy_baseline.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "numpy": np.__version__,
        "skyreach": str(_core.__version__),
        "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
    }


def percentile(values: np.ndarray, q: float) -> float:
    return float(np.percentile(values, q))


def timer_overhead_ns(samples: int = 200_000) -> float:
    """Median of t1 - t0 for back-to-back perf_counter_ns() calls."""
    pc = time.perf_counter_ns
    out = np.empty(samples, dtype=np.int64)
    for i in range(samples):
        t0 = pc()
        t1 = pc()
        out[i] = t1 - t0
    return float(np.median(out))


def time_steps(cfg: Any, d_in: list[Any], g_in: list[Any], k_engage: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-call times (ns) and statuses of step() over the whole stream, engaging at k_engage."""
    ctl = _core.Controller(cfg)
    step = ctl.step
    pc = time.perf_counter_ns
    n = len(d_in)
    times = [0] * n
    status = [0] * n
    for k in range(n):
        if k == k_engage:
            ctl.engage()
        d, g = d_in[k], g_in[k]
        t0 = pc()
        st = step(d, g)
        t1 = pc()
        times[k] = t1 - t0
        status[k] = st
    return np.array(times, dtype=np.int64), np.array([int(s) for s in status], dtype=np.uint8)


def loop_mean_ns(cfg: Any, d_in: list[Any], g_in: list[Any], k_engage: int) -> float:
    """Mean ns per call of an untimed loop over the engaged part (loop overhead included)."""
    ctl = _core.Controller(cfg)
    step = ctl.step
    for d, g in zip(d_in[:k_engage], g_in[:k_engage], strict=True):
        step(d, g)
    ctl.engage()
    d_eng, g_eng = d_in[k_engage:], g_in[k_engage:]
    t0 = time.perf_counter_ns()
    for d, g in zip(d_eng, g_eng, strict=True):
        step(d, g)
    return (time.perf_counter_ns() - t0) / len(d_eng)


def bench_step(cfg: Any, d_in: list[Any], g_in: list[Any], k_engage: int, passes: int) -> dict[str, Any]:
    times, adapting = [], []
    statuses = np.zeros(0, dtype=np.uint8)
    for _ in range(passes):
        t, st = time_steps(cfg, d_in, g_in, k_engage)
        engaged_st = st[k_engage:]
        times.append(t[k_engage:][engaged_st == int(_core.StepStatus.OK)])
        statuses = np.concatenate([statuses, engaged_st])
        adapting.append(int(np.count_nonzero(engaged_st == int(_core.StepStatus.OK))))
    all_t = np.concatenate(times)
    return {
        "median_ns": float(np.median(all_t)),
        "p99_ns": percentile(all_t, 99),
        "p999_ns": percentile(all_t, 99.9),
        "mean_ns": float(np.mean(all_t)),
        "calls": int(all_t.size),
        "engaged_calls": int(statuses.size),
        "saturated_calls": int(np.count_nonzero(statuses == int(_core.StepStatus.SATURATED))),
        "loop_mean_ns": loop_mean_ns(cfg, d_in, g_in, k_engage),
    }


def bench_process(cfg: Any, D: np.ndarray, G: np.ndarray, k_engage: int, reps: int) -> dict[str, Any]:
    per_sample, per_sample_cpu = [], []
    for _ in range(reps):
        ctl = _core.Controller(cfg)
        ctl.process(D[:k_engage], G[:k_engage])
        ctl.engage()
        De, Ge = D[k_engage:], G[k_engage:]
        c0, t0 = time.thread_time_ns(), time.perf_counter_ns()
        ctl.process(De, Ge, engage_at=0)
        per_sample.append((time.perf_counter_ns() - t0) / len(De))
        per_sample_cpu.append((time.thread_time_ns() - c0) / len(De))
    return {
        "ns_per_sample": statistics.median(per_sample),
        "cpu_ns_per_sample": statistics.median(per_sample_cpu),
        "runs": per_sample,
        "samples": int(len(D) - k_engage),
    }


def bench_simulate(scenario: str, overrides: dict[str, Any] | None, reps: int) -> dict[str, Any]:
    walls, totals, cpus = [], [], []
    run = None
    for _ in range(reps):
        c0, t0 = time.thread_time(), time.perf_counter()
        run = skyreach.simulate(scenario, overrides)  # the C++ loop runs in this thread (GIL released)
        totals.append(time.perf_counter() - t0)
        cpus.append(time.thread_time() - c0)
        walls.append(run.wall_time)
    assert run is not None
    wall = statistics.median(walls)
    return {
        "samples": run.samples,
        "duration_s": run.duration,
        "wall_s": wall,
        "wall_runs_s": walls,
        "python_total_s": statistics.median(totals),
        "python_total_cpu_s": statistics.median(cpus),
        "samples_per_s": run.samples / wall,
        "samples_per_cpu_s": run.samples / statistics.median(cpus),
        "realtime_factor": run.duration / wall,
        "run": run,
    }


def bench_numpy(nb: Any, duration: float, reps: int) -> dict[str, Any]:
    overrides = {"simulation.duration": duration, "simulation.engage_at": duration / 2}
    ref = bench_simulate("paper-10hz", overrides, 5)
    run = ref.pop("run")
    walls, cpus = [], []
    out: dict[str, np.ndarray] = {}
    for _ in range(reps):
        c0 = time.thread_time()
        out = nb.simulate_numpy(
            "paper-10hz", overrides, base_displacement=run["base_displacement"], base_velocity=run["base_velocity"]
        )
        cpus.append(time.thread_time() - c0)
        walls.append(float(out["wall_time"]))
    wall = statistics.median(walls)
    n = len(out["t"])
    # Sanity: the same loop with independent sensor-noise draws has the same rms platform velocity.
    sel = np.asarray(out["t"]) >= duration / 2
    rms_ratio = float(
        np.sqrt(np.mean(out["platform_velocity"][sel] ** 2)) / np.sqrt(np.mean(run["platform_velocity"][sel] ** 2))
    )
    return {
        "duration_s": duration,
        "engage_at_s": duration / 2,
        "samples": n,
        "wall_s": wall,
        "wall_runs_s": walls,
        "samples_per_s": n / wall,
        "samples_per_cpu_s": n / statistics.median(cpus),
        "cpp_same_scenario_samples_per_s": ref["samples_per_s"],
        "cpp_same_scenario_samples_per_cpu_s": ref["samples_per_cpu_s"],
        "engaged_platform_velocity_rms_ratio_numpy_over_cpp": rms_ratio,
    }


# paper-10hz's open loop as a linear system: what bench_simulation.hpp's open_loop_rig_config() sets.
OPEN_LOOP_OVERRIDES: dict[str, Any] = {
    "plant.friction": 0.0,
    "sensors.gap_noise_density": 0.0,
    "sensors.geophone_noise_density": 0.0,
    "sensors.quantise": False,
    "simulation.engage_at": -1.0,
}


def open_loop_statespace(cfg: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C, D of the SDOF plant (eq. 1, no friction), the geophone (eq. 15) and the two
    anti-aliasing filters, as the rig models them (rig.hpp). States [x, x', geophone core p, p',
    anti-aliasing of the gap p, p', of the geophone reading p, p']; inputs [x0, x0', u (applied,
    V)]; outputs [gap, geophone] after the filters."""
    plant, sens = cfg.plant, cfg.sensors
    if plant.dofs != 1 or not sens.anti_aliasing:
        raise NotImplementedError("the open-loop model is SDOF with anti-aliasing filters")
    m, k, c = float(plant.M[0, 0]), float(plant.K[0, 0]), float(plant.C[0, 0])
    wg, zg = 2.0 * np.pi * sens.geophone_frequency_hz, sens.geophone_damping
    wa, za = 2.0 * np.pi * sens.anti_aliasing_hz, sens.anti_aliasing_damping
    A, B = np.zeros((8, 8)), np.zeros((8, 3))
    A[0, 1] = 1.0
    A[1, 0], A[1, 1], B[1, 0], B[1, 1], B[1, 2] = -k / m, -c / m, k / m, c / m, float(plant.B[0, 0]) / m
    A[2, 3] = 1.0  # geophone core: p'' = wg^2 (x' - p) - 2 zg wg p'; reading x' - p - (2 zg / wg) p'
    A[3, 1], A[3, 2], A[3, 3] = wg * wg, -wg * wg, -2.0 * zg * wg
    reading = np.array([0.0, 1.0, -1.0, -2.0 * zg / wg, 0, 0, 0, 0])
    A[4, 5] = A[6, 7] = 1.0  # wa^2 / (s^2 + 2 za wa s + wa^2) on the gap x - x0 and on the reading
    A[5, 0], A[5, 4], A[5, 5], B[5, 0] = wa * wa, -wa * wa, -2.0 * za * wa, -wa * wa
    A[7] = wa * wa * reading
    A[7, 6], A[7, 7] = -wa * wa, -2.0 * za * wa
    C = np.zeros((2, 8))
    C[0, 4] = C[1, 6] = 1.0
    return A, B, C, np.zeros((2, 3))


def bench_open_loop(duration: float, reps: int) -> dict[str, Any]:
    """scipy.signal.lsim (and python-control's forced_response) on the linear open loop."""
    import scipy.signal

    overrides = {**OPEN_LOOP_OVERRIDES, "simulation.duration": duration}
    ref = skyreach.simulate("paper-10hz", overrides)
    A, B, C, D = open_loop_statespace(skyreach.load_scenario("paper-10hz", overrides).to_config())
    t = np.asarray(ref["t"])
    x0, v0 = np.asarray(ref["base_displacement"])[:, 0], np.asarray(ref["base_velocity"])[:, 0]
    U = np.column_stack([x0, v0, np.zeros_like(x0)])  # the command is 0 (never engaged)
    X0 = np.array([x0[0], v0[0], v0[0], 0, 0, 0, 0, 0])  # moving with the base, as the rig starts
    want = np.column_stack(
        [np.asarray(ref["measured_relative_displacement"])[:, 0], np.asarray(ref["measured_velocity"])[:, 0]]
    )

    def timed(f: Any) -> tuple[list[float], list[float], np.ndarray]:
        walls, cpus, y = [], [], np.zeros(0)
        for _ in range(reps):
            c0, t0 = time.thread_time(), time.perf_counter()
            y = f()
            walls.append(time.perf_counter() - t0)
            cpus.append(time.thread_time() - c0)
        return walls, cpus, y

    def summary(walls: list[float], cpus: list[float], y: np.ndarray) -> dict[str, Any]:
        err = np.sqrt(np.mean((y - want) ** 2, axis=0)) / np.sqrt(np.mean(want**2, axis=0))
        return {
            "samples": len(t),
            "wall_s": statistics.median(walls),
            "wall_runs_s": walls,
            "samples_per_s": len(t) / statistics.median(walls),
            "samples_per_cpu_s": len(t) / statistics.median(cpus),
            "relative_rms_error_vs_simulator": {"gap": float(err[0]), "geophone": float(err[1])},
        }

    sys_ss = scipy.signal.StateSpace(A, B, C, D)
    out: dict[str, Any] = {
        "duration_s": duration,
        "samples": len(t),
        "overrides": overrides,
        "simulate_open_loop_samples_per_s": len(t) / ref.wall_time,
    }
    out["lsim"] = summary(*timed(lambda: scipy.signal.lsim(sys_ss, U, t, X0=X0)[1]))
    try:
        import control
    except ImportError:
        out["forced_response"] = None
        out["forced_response_note"] = "python-control is not installed (optional: pip install control)"
    else:
        sys_ct = control.ss(A, B, C, D)
        out["forced_response"] = summary(
            *timed(lambda: np.asarray(control.forced_response(sys_ct, T=t, U=U.T, X0=X0).outputs).T)
        )
        out["forced_response"]["control_version"] = control.__version__
    return out


def bench_setup(scenario: str, reps: int) -> dict[str, Any]:
    """What a simulate() call costs besides its samples: a run of 100 samples (scenario, validation,
    the controller's design, the rig's exponentials, the arrays), CPU and wall, medians."""
    cpus, walls = [], []
    for _ in range(reps):
        c0 = time.thread_time()
        run = skyreach.simulate(scenario, {"simulation.duration": 0.01})
        cpus.append(time.thread_time() - c0)
        walls.append(run.wall_time)
    return {"samples": run.samples, "cpu_s": statistics.median(cpus), "cpp_wall_s": statistics.median(walls)}


def bench_rk4(scenario: str, reps: int) -> tuple[dict[str, Any] | None, str]:
    """simulate(scenario) with simulation.integrator = "rk4", or None and why not."""
    try:
        r = bench_simulate(scenario, {"simulation.integrator": "rk4"}, reps)
    except (skyreach.ScenarioError, KeyError, ValueError) as exc:
        return None, f"simulation.integrator = 'rk4' refused: {exc}"
    r.pop("run")
    return r, ""


def _rate(r: dict[str, Any] | None) -> str:
    if not r:
        return "-"
    return f"{r['samples_per_s']:,.0f} samples/s ({r['samples_per_cpu_s']:,.0f} per CPU-s)"


def _errors(r: dict[str, Any]) -> str:
    e = r["relative_rms_error_vs_simulator"]
    return f"gap {e['gap']:.1e}, geophone {e['geophone']:.1e}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions and a shorter NumPy run (< 30 s)")
    ap.add_argument("--json", metavar="FILE", help="write the results as JSON")
    args = ap.parse_args(argv)
    quick = args.quick
    started = time.perf_counter()
    load_before = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")

    sc = skyreach.load_scenario("paper-10hz")
    cfg = sc.to_config().controller
    sim = bench_simulate("paper-10hz", None, 3 if quick else 5)
    run = sim.pop("run")
    k_engage = run.engage_index
    assert k_engage is not None
    D = np.ascontiguousarray(run["measured_relative_displacement"])  # (N, 1) float64
    G = np.ascontiguousarray(run["measured_velocity"])
    d_float, g_float = D[:, 0].tolist(), G[:, 0].tolist()
    d_array, g_array = list(D), list(G)  # (1,) float64 views: no conversion in the binding

    overhead = timer_overhead_ns(50_000 if quick else 200_000)
    passes = 1 if quick else 3
    step_f = bench_step(cfg, d_float, g_float, k_engage, passes)
    step_a = bench_step(cfg, d_array, g_array, k_engage, passes)
    proc = bench_process(cfg, D, G, k_engage, 3 if quick else 7)
    nb = load_numpy_baseline()
    base = bench_numpy(nb, 0.5 if quick else 2.0, 1 if quick else 3)
    coupled = {"default": bench_simulate("coupled-3dof", None, 3 if quick else 5)}
    coupled["default"].pop("run")
    coupled["setup"] = bench_setup("coupled-3dof", 3 if quick else 5)
    coupled["steady_samples_per_cpu_s"] = coupled["default"]["samples"] / (
        coupled["default"]["python_total_cpu_s"] - coupled["setup"]["cpu_s"]
    )
    coupled["rk4"], coupled["rk4_note"] = bench_rk4("coupled-3dof", 1 if quick else 2)
    paper_rk4, paper_rk4_note = bench_rk4("paper-10hz", 1 if quick else 2)
    open_loop = bench_open_loop(5.0 if quick else 25.0, 2 if quick else 5)
    fr = open_loop["forced_response"]

    result: dict[str, Any] = {
        "python_step_ns": step_f["median_ns"],
        "python_step_p99_ns": step_f["p99_ns"],
        "python_process_ns_per_sample": proc["ns_per_sample"],
        "simulate_samples_per_s": sim["samples_per_s"],
        "simulate_realtime_factor": sim["realtime_factor"],
        "numpy_baseline_samples_per_s": base["samples_per_s"],
        "numpy_ratio": sim["samples_per_s"] / base["samples_per_s"],
        "numpy_ratio_same_scenario": base["cpp_same_scenario_samples_per_s"] / base["samples_per_s"],
        "numpy_ratio_cpu_time": sim["samples_per_cpu_s"] / base["samples_per_cpu_s"],
        "simulate_samples_per_cpu_s": sim["samples_per_cpu_s"],
        "numpy_baseline_samples_per_cpu_s": base["samples_per_cpu_s"],
        "python_process_cpu_ns_per_sample": proc["cpu_ns_per_sample"],
        "python_step_args": "float, float (scalar overload); python_step_array_* : 1-element float64 numpy arrays",
        "python_step_array_ns": step_a["median_ns"],
        "python_step_array_p99_ns": step_a["p99_ns"],
        "python_step_loop_mean_ns": step_f["loop_mean_ns"],
        "python_step_array_loop_mean_ns": step_a["loop_mean_ns"],
        "coupled_3dof_samples_per_s": coupled["default"]["samples_per_s"],
        "coupled_3dof_rk4_samples_per_s": (coupled["rk4"] or {}).get("samples_per_s"),
        "simulate_rk4_samples_per_s": (paper_rk4 or {}).get("samples_per_s"),
        "lsim_samples_per_s": open_loop["lsim"]["samples_per_s"],
        "forced_response_samples_per_s": fr["samples_per_s"] if fr else None,
        "timer_overhead_ns": overhead,
        "details": {
            "step_float": step_f,
            "step_array": step_a,
            "process": proc,
            "simulate": sim,
            "numpy_baseline": base,
            "coupled_3dof": coupled,
            "simulate_rk4": paper_rk4,
            "open_loop": open_loop,
        },
        "scenario": "paper-10hz",
        "quick": quick,
        "machine": machine(),
    }
    result["machine"]["load_average_1min_at_start"] = load_before
    result["bench_wall_s"] = time.perf_counter() - started

    m = result["machine"]
    print(f"skyreach {m['skyreach']} Python benchmarks on paper-10hz ({'quick' if quick else 'full'})")
    print(
        f"machine: {m['cpu']}, {m['cpu_count']} cores, Python {m['python']}, numpy {m['numpy']}; "
        f"load average {load_before:.2f} at start, {m['load_average_1min']:.2f} at end"
    )
    rows = [
        ("Controller.step(float, float), engaged, median", f"{step_f['median_ns']:.0f} ns/call"),
        ("  p99 / p99.9", f"{step_f['p99_ns']:.0f} / {step_f['p999_ns']:.0f} ns"),
        ("  untimed loop, mean per call", f"{step_f['loop_mean_ns']:.0f} ns"),
        ("Controller.step(array(1), array(1)), median", f"{step_a['median_ns']:.0f} ns/call"),
        ("  p99 / p99.9", f"{step_a['p99_ns']:.0f} / {step_a['p999_ns']:.0f} ns"),
        ("  untimed loop, mean per call", f"{step_a['loop_mean_ns']:.0f} ns"),
        ("  (perf_counter_ns pair, included above)", f"{overhead:.0f} ns"),
        (
            "  timed calls / engaged / saturated",
            f"{step_f['calls']} / {step_f['engaged_calls']} / {step_f['saturated_calls']}",
        ),
        (
            "Controller.process(), engaged, per sample",
            (f"{proc['ns_per_sample']:.1f} ns ({proc['cpu_ns_per_sample']:.1f} ns CPU)"),
        ),
        ("simulate('paper-10hz'), 25 s, median C++ wall", f"{sim['wall_s']:.3f} s"),
        ("  throughput", f"{sim['samples_per_s']:,.0f} samples/s"),
        ("  realtime factor", f"{sim['realtime_factor']:.1f}x"),
        (f"NumPy baseline (bench/numpy_baseline.py), {base['duration_s']:g} s", f"{base['wall_s']:.2f} s"),
        ("  throughput", f"{base['samples_per_s']:,.0f} samples/s ({base['samples_per_s'] / 1e4:.3f}x real time)"),
        ("C++ simulate / NumPy baseline", f"{result['numpy_ratio']:.0f}x"),
        (
            "  by thread CPU time (excludes preemption)",
            (
                f"{result['numpy_ratio_cpu_time']:.0f}x (C++ {sim['samples_per_cpu_s']:,.0f}, "
                f"NumPy {base['samples_per_cpu_s']:,.0f} samples/CPU-s)"
            ),
        ),
        (
            "  same shortened scenario",
            f"{result['numpy_ratio_same_scenario']:.0f}x "
            f"(C++ {base['cpp_same_scenario_samples_per_s']:,.0f} samples/s)",
        ),
        (
            "  rms platform velocity NumPy / C++ (engaged)",
            f"{base['engaged_platform_velocity_rms_ratio_numpy_over_cpp']:.4f}",
        ),
        ("simulate('paper-10hz'), integrator = 'rk4'", _rate(paper_rk4) if paper_rk4 else paper_rk4_note),
        ("simulate('coupled-3dof'), 20 s, default integrator", _rate(coupled["default"])),
        (
            "  fixed cost of a call (a 100-sample run)",
            f"{1e3 * coupled['setup']['cpu_s']:.1f} ms CPU ({1e3 * coupled['setup']['cpp_wall_s']:.1f} ms C++ wall); "
            f"without it {coupled['steady_samples_per_cpu_s']:,.0f} samples per CPU-s",
        ),
        ("  integrator = 'rk4'", _rate(coupled["rk4"]) if coupled["rk4"] else coupled["rk4_note"]),
        (
            f"open loop, {open_loop['duration_s']:g} s: scipy.signal.lsim",
            _rate(open_loop["lsim"]) + f", rms error vs simulator {_errors(open_loop['lsim'])}",
        ),
        (
            "  python-control forced_response",
            _rate(fr) + f", rms error vs simulator {_errors(fr)}" if fr else open_loop["forced_response_note"],
        ),
        (
            "  simulate() on the same open loop (all arrays)",
            f"{open_loop['simulate_open_loop_samples_per_s']:,.0f} samples/s",
        ),
    ]
    width = max(len(r[0]) for r in rows)
    for label, value in rows:
        print(f"  {label:<{width}}  {value}")
    print(f"(benchmark wall time {result['bench_wall_s']:.1f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
        print(f"written {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
