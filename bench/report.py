#!/usr/bin/env python3
"""Merges the benchmark parts written by bench/run.sh into one bench-results.json and prints the table.

Inputs (each optional except the latency one; a missing part is recorded with the reason):

  --latency FILE       skyreach_latency_bench --json   per-case step() latency, timer, plant cost
  --rt FILE            skyreach_rt_loop --json         10 kHz loop: wake-up latency, deadline misses
  --instructions FILE  callgrind_counts.py --json      instructions per step per case
  --python FILE        bench/python_bench.py --json    python_step_ns, simulate_samples_per_s, ...
  --embedded FILE      bench/embedded/build.sh --json  text/data/bss per target
  --note PART=TEXT     why a part is missing (repeatable)

Output (--out): per case name, p50_ns, p99_ns, p999_ns, p9999_ns, max_ns (per call, timer
included), instructions_per_step and more; python_step_ns, simulate_samples_per_s,
numpy_baseline_samples_per_s, numpy_ratio; the loop's deadline_misses; the machine. Stdlib only.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import platform
import sys
from pathlib import Path

PYTHON_KEYS = ("python_step_ns", "simulate_samples_per_s", "numpy_baseline_samples_per_s", "numpy_ratio")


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
    emb = _load(args.embedded, notes, "embedded")

    instructions = {c["case"]: c for c in (ins or {}).get("cases", [])}
    cases = []
    for c in (lat or {}).get("cases", []):
        i = instructions.get(c["name"], {})
        cases.append({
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
        })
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
        doc["instructions"] = {"valgrind": ins.get("valgrind"),
                               "steps": next(iter(instructions.values()), {}).get("steps"),
                               "compiler": next(iter(instructions.values()), {}).get("compiler"),
                               "flags": next(iter(instructions.values()), {}).get("flags")}
    if emb:
        doc["embedded"] = emb
    if notes:
        doc["missing"] = notes
    return doc


def _f(v, fmt="{:.0f}") -> str:
    return "-" if v is None else fmt.format(v)


def print_table(doc: dict, out=sys.stdout) -> None:
    m = doc.get("machine", {})
    print(f"\nmachine   {m.get('cpu')}, {m.get('cpus')} CPUs, governor: {m.get('governor')}", file=out)
    print(f"          {m.get('kernel')}; {m.get('compiler')} {m.get('flags')}; Python {m.get('python')}", file=out)
    t = doc.get("timer") or {}
    if t:
        o = t.get("overhead", {})
        print(f"timer     {t.get('source')}; empty pair p50 {_f(o.get('p50_ns'), '{:.1f}')} ns "
              "(included in every per-call figure)", file=out)
    head = (f"\n{'case':<26} {'p50':>6} {'p99':>6} {'p99.9':>7} {'p99.99':>7} {'max':>8} {'batch':>7} "
            f"{'instr/step':>10}")
    print(head, file=out)
    print(f"{'':<26} {'ns per step() call, timer included':^44} {'mean ns':>7}", file=out)
    print("-" * (len(head) - 1), file=out)
    for c in doc["cases"]:
        print(f"{c['name']:<26} {_f(c.get('p50_ns')):>6} {_f(c.get('p99_ns')):>6} {_f(c.get('p999_ns')):>7} "
              f"{_f(c.get('p9999_ns')):>7} {_f(c.get('max_ns')):>8} {_f(c.get('batch_mean_ns'), '{:.1f}'):>7} "
              f"{_f(c.get('instructions_per_step'), '{:.1f}'):>10}", file=out)
    ps = doc.get("plant_sensor")
    if ps:
        print(f"\nplant + sensors per control sample (10 RK4 substeps): p50 {_f(ps.get('per_sample_p50_ns'))} ns "
              f"(sense {_f(ps.get('sense_p50_ns'))} + physics {_f(ps.get('actuate_p50_ns'))}); "
              f"sim::run whole loop {_f(ps.get('sim_run_ns_per_sample'))} ns/sample = "
              f"{_f(ps.get('sim_run_samples_per_s'), '{:.3g}')} samples/s", file=out)
    rt = doc.get("rt_loop")
    if rt:
        w, s = rt["wakeup_latency"], rt["step"]
        print(f"\nRT loop   {rt['cycles']} cycles at {1e9 / rt['period_ns']:.0f} Hz, {rt['setup']['scheduler']}, "
              f"{rt['setup']['memory_lock']}", file=out)
        print(f"          wake-up latency us: min {w['min_ns'] / 1e3:.2f} p50 {w['p50_ns'] / 1e3:.2f} "
              f"p99 {w['p99_ns'] / 1e3:.2f} p99.9 {w['p999_ns'] / 1e3:.2f} max {w['max_ns'] / 1e3:.2f}", file=out)
        print(f"          step() ns: p50 {s['p50_ns']:.0f} p99 {s['p99_ns']:.0f} max {s['max_ns']:.0f}; "
              f"deadline misses {rt['deadline_misses']}, overruns {rt['overruns']}; hypervisor steal "
              f"{_f(rt.get('steal_ms'))} ms", file=out)
    print(f"\nPython    step() through the bindings {_f(doc.get('python_step_ns'))} ns; skyreach.simulate "
          f"{_f(doc.get('simulate_samples_per_s'), '{:.3g}')} samples/s; NumPy baseline "
          f"{_f(doc.get('numpy_baseline_samples_per_s'), '{:.3g}')} samples/s "
          f"(ratio {_f(doc.get('numpy_ratio'), '{:.1f}')})", file=out)
    emb = doc.get("embedded")
    if emb:
        for tg in emb.get("targets", []):
            print(f"embedded  {tg.get('name')}: text {tg.get('text')} data {tg.get('data')} bss {tg.get('bss')} bytes; "
                  f"step() code {tg.get('step_bytes')} bytes", file=out)
    for part, why in (doc.get("missing") or {}).items():
        print(f"missing   {part}: {why}", file=out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--latency", type=Path)
    ap.add_argument("--rt", type=Path)
    ap.add_argument("--instructions", type=Path)
    ap.add_argument("--python", type=Path)
    ap.add_argument("--embedded", type=Path)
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
