#!/usr/bin/env python3
"""Merges the benchmark parts written by bench/run.sh into one bench-results.json and prints the table.

Inputs (each optional except the latency one; a missing part is recorded with the reason):

  --latency FILE       skyreach_latency_bench --json   per-case step() latency, timer, rig cost,
                                                       what publishing telemetry adds to step()
  --sim FILE           skyreach_sim_bench --json       simulator samples/s, cost split, open loop
  --rt FILE            skyreach_rt_loop --json         10 kHz loop: wake-up latency, deadline misses
  --instructions FILE  callgrind_counts.py --json      instructions per step per case
  --python FILE        bench/python_bench.py --json    python_step_ns, simulate_samples_per_s, ...
  --embedded FILE      bench/embedded/build.sh --json  text/data/bss per target
  --note PART=TEXT     why a part is missing (repeatable)
  --build-seconds S    how long run.sh's configure + build took (wall)

Output (--out): per case name, p50_ns, p99_ns, p999_ns, p9999_ns, max_ns (per call, timer
included), instructions_per_step and more; python_step_ns, simulate_samples_per_s,
numpy_baseline_samples_per_s, numpy_ratio; "telemetry": step() vs step() + publish() per call and
batch, with the ratios; the loop's deadline_misses; the simulator's speed
("simulator": samples/s against the targets, the cost split, the ratios to rk4, to the NumPy loop
and to scipy.signal.lsim / python-control); the machine. Stdlib only.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import platform
import sys
from pathlib import Path

PYTHON_KEYS = (
    "python_step_ns",
    "simulate_samples_per_s",
    "numpy_baseline_samples_per_s",
    "numpy_ratio",
    "coupled_3dof_samples_per_s",
    "lsim_samples_per_s",
    "forced_response_samples_per_s",
)
# Issue 9's targets, control samples/s on one core with every array recorded.
TARGETS = {"paper-10hz": 1e7, "coupled-3dof": 2e6}


def _load(path: Path | None, notes: dict[str, str], part: str) -> dict | None:
    if path is None:
        return None
    if not path.is_file():
        notes.setdefault(part, f"{path} was not written")
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        notes[part] = f"{path} is not valid JSON: {exc}"
        return None


def merge(args: argparse.Namespace) -> dict:
    notes: dict[str, str] = {}
    for n in args.note or []:
        part, _, text = n.partition("=")
        notes[part] = text
    lat = _load(args.latency, notes, "latency")
    rt = _load(args.rt, notes, "rt_loop")
    ins = _load(args.instructions, notes, "instructions")
    py = _load(args.python, notes, "python")
    sim = _load(args.sim, notes, "simulator")
    emb = _load(args.embedded, notes, "embedded")

    instructions = {c["case"]: c for c in (ins or {}).get("cases", [])}
    cases = []
    for c in (lat or {}).get("cases", []):
        i = instructions.get(c["name"], {})
        cases.append(
            {
                "name": c["name"],
                "family": c["family"],
                "scalar": c["scalar"],
                "sizes": c["sizes"],
                "dofs": c["dofs"],
                "parameters": c["parameters"],
                "samples": c["count"],
                "min_ns": c["min_ns"],
                "p50_ns": c["p50_ns"],
                "p90_ns": c["p90_ns"],
                "p99_ns": c["p99_ns"],
                "p999_ns": c["p999_ns"],
                "p9999_ns": c["p9999_ns"],
                "max_ns": c["max_ns"],
                "mean_ns": c["mean_ns"],
                "batch_mean_ns": c["batch_mean_ns"],
                "engage_step_ns": c["engage_step_ns"],
                "statuses": c["statuses"],
                "instructions_per_step": i.get("instructions_per_step"),
                "histogram_ns": c["histogram"],
            }
        )
    # Instruction counts of cases the latency run did not time (e.g. a --cases filter).
    timed = {c["name"] for c in cases}
    for name, i in instructions.items():
        if name not in timed:
            cases.append({"name": name, "instructions_per_step": i["instructions_per_step"]})

    machine = dict((lat or rt or {}).get("machine", {}))
    machine.setdefault("python", platform.python_version())
    doc = {
        "generated": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "mode": args.mode,
        "machine": machine,
        "timer": (lat or {}).get("timer"),
        "latency_process": (lat or {}).get("process"),
        "cases": cases,
        "plant_sensor": (lat or {}).get("plant_sensor"),
        "telemetry": (lat or {}).get("telemetry"),
    }
    for k in PYTHON_KEYS:
        doc[k] = (py or {}).get(k)
    if py:
        doc["python"] = py
    if rt:
        doc["deadline_misses"] = rt.get("deadline_misses")
        doc["rt_loop"] = {k: v for k, v in rt.items() if k != "machine"}
    else:
        doc["deadline_misses"] = None
    if ins:
        doc["instructions"] = {
            "valgrind": ins.get("valgrind"),
            "steps": next(iter(instructions.values()), {}).get("steps"),
            "compiler": next(iter(instructions.values()), {}).get("compiler"),
            "flags": next(iter(instructions.values()), {}).get("flags"),
        }
    if emb:
        doc["embedded"] = emb
    if sim or py:
        doc["simulator"] = simulator(sim, py)
    if args.build_seconds is not None:
        doc["build_seconds"] = args.build_seconds
    if notes:
        doc["missing"] = notes
    return doc


def _ratio(a, b):
    return a / b if a and b else None


def simulator(sim: dict | None, py: dict | None) -> dict:
    """The simulator's speed (skyreach_sim_bench, python_bench.py): figures, targets, ratios. Every
    rate is per second of the thread's CPU time (what a sample costs on one core; equal to the wall
    time on an idle core), the wall-clock rate beside it (wall_*)."""
    sim, py = sim or {}, py or {}
    loop = sim.get("closed_loop", {})
    exact, rk4 = loop.get("exact", {}), loop.get("rk4", {})
    details = py.get("details", {})
    numpy_loop = details.get("numpy_baseline", {})
    open_py = details.get("open_loop", {})
    open_cpp = sim.get("open_loop", {}).get("exact", {})
    lsim, fr = open_py.get("lsim") or {}, open_py.get("forced_response") or {}
    coupled = details.get("coupled_3dof", {})
    c_exact, c_rk4 = coupled.get("default") or {}, coupled.get("rk4") or {}
    out = {
        "basis": "control samples per second of thread CPU time (median over repeats); wall_*: of wall time",
        "paper_10hz": {
            "exact_samples_per_s": exact.get("samples_per_s"),
            "exact_wall_samples_per_s": exact.get("wall_samples_per_s"),
            "exact_ns_per_sample": exact.get("ns_per_sample"),
            "exact_samples_per_s_min_max": [exact.get("samples_per_s_min"), exact.get("samples_per_s_max")],
            "rk4_samples_per_s": rk4.get("samples_per_s"),
            "rk4_wall_samples_per_s": rk4.get("wall_samples_per_s"),
            "samples": sim.get("samples"),
            "repeats": sim.get("repeats"),
            "run_setup_cpu_s": (loop.get("exact_100_samples") or {}).get("ns_per_sample", 0) * 100 / 1e9 or None,
            "source": "bench/sim_bench.cpp: sim::run into a SimulationResult, every channel of every sample",
        },
        "coupled_3dof": {
            "exact_samples_per_s": c_exact.get("samples_per_cpu_s"),
            "exact_wall_samples_per_s": c_exact.get("samples_per_s"),
            "rk4_samples_per_s": c_rk4.get("samples_per_cpu_s"),
            "rk4_wall_samples_per_s": c_rk4.get("samples_per_s"),
            "samples": c_exact.get("samples"),
            "call_setup_cpu_s": (coupled.get("setup") or {}).get("cpu_s"),
            "exact_samples_per_s_without_setup": coupled.get("steady_samples_per_cpu_s"),
            "source": "bench/python_bench.py: skyreach.simulate('coupled-3dof'), every array; CPU time of the "
            "whole call (scenario and arrays included), wall time of the C++ run (Run.wall_time)",
        },
        "split_ns_per_sample": sim.get("split_ns_per_sample"),
        "rig_without": {k: v.get("ns_per_sample") for k, v in (sim.get("rig_without") or {}).items()},
        "rig_calls": sim.get("rig_calls"),
        "reproduces_record_max_abs_diff": sim.get("reproduces_record_max_abs_diff"),
        "open_loop": {
            "rig_exact_samples_per_s": open_cpp.get("samples_per_s"),
            "lsim_samples_per_s": lsim.get("samples_per_cpu_s"),
            "lsim_wall_samples_per_s": lsim.get("samples_per_s"),
            "lsim_relative_rms_error": lsim.get("relative_rms_error_vs_simulator"),
            "forced_response_samples_per_s": fr.get("samples_per_cpu_s"),
            "forced_response_relative_rms_error": fr.get("relative_rms_error_vs_simulator"),
            "forced_response_note": open_py.get("forced_response_note"),
        },
        "ratios": {
            "exact_over_rk4": _ratio(exact.get("samples_per_s"), rk4.get("samples_per_s")),
            "coupled_3dof_exact_over_rk4": _ratio(c_exact.get("samples_per_cpu_s"), c_rk4.get("samples_per_cpu_s")),
            "exact_over_numpy_loop": _ratio(exact.get("samples_per_s"), numpy_loop.get("samples_per_cpu_s")),
            "rk4_over_numpy_loop": _ratio(rk4.get("samples_per_s"), numpy_loop.get("samples_per_cpu_s")),
            "open_loop_exact_over_lsim": _ratio(open_cpp.get("samples_per_s"), lsim.get("samples_per_cpu_s")),
            "open_loop_exact_over_forced_response": _ratio(open_cpp.get("samples_per_s"), fr.get("samples_per_cpu_s")),
            "wall_exact_over_numpy_loop": _ratio(exact.get("wall_samples_per_s"), numpy_loop.get("samples_per_s")),
            "wall_open_loop_exact_over_lsim": _ratio(open_cpp.get("wall_samples_per_s"), lsim.get("samples_per_s")),
        },
        "targets": {},
    }
    for name, key in (("paper-10hz", "paper_10hz"), ("coupled-3dof", "coupled_3dof")):
        got = out[key]["exact_samples_per_s"]
        out["targets"][name] = {
            "target_samples_per_s": TARGETS[name],
            "measured": got,
            "met": None if got is None else got >= TARGETS[name],
            "short_by_factor": None if not got or got >= TARGETS[name] else TARGETS[name] / got,
        }
    return out


def _f(v, fmt="{:.0f}") -> str:
    return "-" if v is None else fmt.format(v)


def print_table(doc: dict, out=sys.stdout) -> None:
    m = doc.get("machine", {})
    print(f"\nmachine   {m.get('cpu')}, {m.get('cpus')} CPUs, governor: {m.get('governor')}", file=out)
    print(f"          {m.get('kernel')}; {m.get('compiler')} {m.get('flags')}; Python {m.get('python')}", file=out)
    t = doc.get("timer") or {}
    if t:
        o = t.get("overhead", {})
        print(
            f"timer     {t.get('source')}; empty pair p50 {_f(o.get('p50_ns'), '{:.1f}')} ns "
            "(included in every per-call figure)",
            file=out,
        )
    head = f"\n{'case':<26} {'p50':>6} {'p99':>6} {'p99.9':>7} {'p99.99':>7} {'max':>8} {'batch':>7} {'instr/step':>10}"
    print(head, file=out)
    print(f"{'':<26} {'ns per step() call, timer included':^44} {'mean ns':>7}", file=out)
    print("-" * (len(head) - 1), file=out)
    for c in doc["cases"]:
        print(
            f"{c['name']:<26} {_f(c.get('p50_ns')):>6} {_f(c.get('p99_ns')):>6} {_f(c.get('p999_ns')):>7} "
            f"{_f(c.get('p9999_ns')):>7} {_f(c.get('max_ns')):>8} {_f(c.get('batch_mean_ns'), '{:.1f}'):>7} "
            f"{_f(c.get('instructions_per_step'), '{:.1f}'):>10}",
            file=out,
        )
    for t in doc.get("telemetry") or []:
        a, b = t["step"], t["step_publish"]
        print(
            f"\ntelemetry {t['name']}: step() alone vs step() + publish() ({t['words_per_frame']} words per frame), "
            "same run, interleaved; ns per call, timer included",
            file=out,
        )
        rows = [("step()", a, None), ("step() + publish()", b, t.get("ratio"))]
        if t.get("step_publish_reader"):
            rows.append(("  with a reader hammering", t["step_publish_reader"], t.get("ratio_with_reader")))
        for name, s, r in rows:
            ratio = (
                (
                    f"   ratio p50 {_f(r.get('p50'), '{:.2f}')} p99.99 {_f(r.get('p9999'), '{:.2f}')} "
                    f"max {_f(r.get('max'), '{:.2f}')}"
                )
                if r
                else ""
            )
            print(
                f"  {name:<26} p50 {_f(s.get('p50_ns')):>5} p99.99 {_f(s.get('p9999_ns')):>7} "
                f"max {_f(s.get('max_ns')):>8}{ratio}",
                file=out,
            )
        sb, pb = t.get("batch_step_ns"), t.get("batch_step_publish_ns")
        if sb and pb:
            print(
                f"  batch mean: step() {sb:.1f} ns, + publish() {pb:.1f} ns (+{pb - sb:.1f} ns, x{pb / sb:.2f})",
                file=out,
            )
    ps = doc.get("plant_sensor")
    if ps:
        print(
            f"\nrig per control sample ({ps.get('integrator', '?')} integrator, per call, timer included): p50 "
            f"{_f(ps.get('per_sample_p50_ns'))} ns (sense {_f(ps.get('sense_p50_ns'))} + actuate "
            f"{_f(ps.get('actuate_p50_ns'))} + advance {_f(ps.get('advance_p50_ns'))}); "
            f"sim::run whole loop {_f(ps.get('sim_run_ns_per_sample'))} ns/sample = "
            f"{_f(ps.get('sim_run_samples_per_s'), '{:.3g}')} samples/s",
            file=out,
        )
    rt = doc.get("rt_loop")
    if rt:
        w, s = rt["wakeup_latency"], rt["step"]
        print(
            f"\nRT loop   {rt['cycles']} cycles at {1e9 / rt['period_ns']:.0f} Hz, {rt['setup']['scheduler']}, "
            f"{rt['setup']['memory_lock']}",
            file=out,
        )
        print(
            f"          wake-up latency us: min {w['min_ns'] / 1e3:.2f} p50 {w['p50_ns'] / 1e3:.2f} "
            f"p99 {w['p99_ns'] / 1e3:.2f} p99.9 {w['p999_ns'] / 1e3:.2f} max {w['max_ns'] / 1e3:.2f}",
            file=out,
        )
        print(
            f"          step() ns: p50 {s['p50_ns']:.0f} p99 {s['p99_ns']:.0f} max {s['max_ns']:.0f}; "
            f"deadline misses {rt['deadline_misses']}, overruns {rt['overruns']}; hypervisor steal "
            f"{_f(rt.get('steal_ms'))} ms",
            file=out,
        )
    print(
        f"\nPython    step() through the bindings {_f(doc.get('python_step_ns'))} ns; skyreach.simulate "
        f"{_f(doc.get('simulate_samples_per_s'), '{:.3g}')} samples/s; NumPy baseline "
        f"{_f(doc.get('numpy_baseline_samples_per_s'), '{:.3g}')} samples/s "
        f"(ratio {_f(doc.get('numpy_ratio'), '{:.1f}')})",
        file=out,
    )
    sim = doc.get("simulator")
    if sim:
        p, c, r, o = sim["paper_10hz"], sim["coupled_3dof"], sim["ratios"], sim["open_loop"]
        print(
            "\nsimulator control samples/s on one core, every array recorded (CPU time; wall time in brackets)",
            file=out,
        )
        print(
            f"  paper-10hz    exact {_f(p['exact_samples_per_s'], '{:.3g}')} "
            f"({_f(p['exact_wall_samples_per_s'], '{:.3g}')})  rk4 {_f(p['rk4_samples_per_s'], '{:.3g}')} "
            f"({_f(p['rk4_wall_samples_per_s'], '{:.3g}')})  exact/rk4 {_f(r['exact_over_rk4'], '{:.1f}')}x",
            file=out,
        )
        print(
            f"  coupled-3dof  exact {_f(c['exact_samples_per_s'], '{:.3g}')} "
            f"({_f(c['exact_wall_samples_per_s'], '{:.3g}')})  rk4 {_f(c['rk4_samples_per_s'], '{:.3g}')} "
            f"({_f(c['rk4_wall_samples_per_s'], '{:.3g}')})  exact/rk4 "
            f"{_f(r['coupled_3dof_exact_over_rk4'], '{:.1f}')}x; a call's fixed cost "
            f"{_f((c['call_setup_cpu_s'] or 0) * 1e3, '{:.0f}')} ms, without it "
            f"{_f(c['exact_samples_per_s_without_setup'], '{:.3g}')}",
            file=out,
        )
        print(
            f"  vs the NumPy loop: exact {_f(r['exact_over_numpy_loop'], '{:.0f}')}x "
            f"(wall {_f(r['wall_exact_over_numpy_loop'], '{:.0f}')}x), rk4 {_f(r['rk4_over_numpy_loop'], '{:.0f}')}x",
            file=out,
        )
        fr = (
            f"{_f(r['open_loop_exact_over_forced_response'], '{:.0f}')}x python-control forced_response"
            if o["forced_response_samples_per_s"]
            else (o.get("forced_response_note") or "forced_response: -")
        )
        print(
            f"  open loop (linear): rig {_f(o['rig_exact_samples_per_s'], '{:.3g}')} samples/s = "
            f"{_f(r['open_loop_exact_over_lsim'], '{:.0f}')}x scipy.signal.lsim "
            f"(wall {_f(r['wall_open_loop_exact_over_lsim'], '{:.0f}')}x), {fr}",
            file=out,
        )
        split = sim.get("split_ns_per_sample") or {}
        if split:
            parts = sorted(((k, v) for k, v in split.items() if k != "closed_loop"), key=lambda kv: -kv[1])
            print(
                "  cost split ns/sample (paper-10hz, exact): "
                + ", ".join(f"{k} {v:.0f}" for k, v in parts)
                + f"; closed loop {split['closed_loop']:.0f}",
                file=out,
            )
            rig = split.get("rig")
            without = {k: v for k, v in sim["rig_without"].items() if v is not None}
            if rig and without:
                print(
                    "  the rig's cost by feature ns/sample: "
                    + ", ".join(f"{k} {rig - v:.0f}" for k, v in sorted(without.items(), key=lambda kv: kv[1])),
                    file=out,
                )
        for name, t in sim["targets"].items():
            if t["met"] is None:
                print(f"  target {name} >= {t['target_samples_per_s']:.0e}: not measured", file=out)
            elif t["met"]:
                print(f"  target {name} >= {t['target_samples_per_s']:.0e}: met ({t['measured']:.3g})", file=out)
            else:
                print(
                    f"  target {name} >= {t['target_samples_per_s']:.0e}: MISSED, {t['measured']:.3g} is "
                    f"{t['short_by_factor']:.1f}x short",
                    file=out,
                )
    if doc.get("build_seconds") is not None:
        print(f"\nbuild     configure + build of the benchmarks: {doc['build_seconds']:.0f} s wall", file=out)
    emb = doc.get("embedded")
    if emb:
        for tg in emb.get("targets", []):
            print(
                f"embedded  {tg.get('name')}: text {tg.get('text')} data {tg.get('data')} bss {tg.get('bss')} bytes; "
                f"step() code {tg.get('step_bytes')} bytes",
                file=out,
            )
    for part, why in (doc.get("missing") or {}).items():
        print(f"missing   {part}: {why}", file=out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--latency", type=Path)
    ap.add_argument("--rt", type=Path)
    ap.add_argument("--instructions", type=Path)
    ap.add_argument("--python", type=Path)
    ap.add_argument("--embedded", type=Path)
    ap.add_argument("--sim", type=Path)
    ap.add_argument("--build-seconds", type=float)
    ap.add_argument("--note", action="append", metavar="PART=TEXT")
    ap.add_argument("--mode", default="full")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    doc = merge(args)
    args.out.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    print_table(doc)
    print(f"\nwritten   {args.out}")
    return 0 if doc["cases"] else 1


if __name__ == "__main__":
    sys.exit(main())
