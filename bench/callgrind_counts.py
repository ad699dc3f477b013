#!/usr/bin/env python3
"""Instructions per step() under callgrind, for the instruction-count programs of bench/.

Each case runs in its own valgrind process:

    valgrind --tool=callgrind --toggle-collect=*skyreach_measured_steps* [--instr-atstart=no] \\
        <program> --case NAME --steps N

and the collected instruction count (``summary:`` of the callgrind output) divided by N is the
cost of one engaged, adapting step() (see bench/instruction_count.hpp). The count is exact and
repeatable for a given binary and input: no timing noise, so a regression shows as a number.

Usage (stdlib only):

    python3 bench/callgrind_counts.py --exe build/bench/bench/skyreach_instructions \\
        --exe build/bench/bench/skyreach_instructions_mdof --json instructions.json
    python3 bench/callgrind_counts.py --exe ... --record-baseline bench/instruction_baseline.json

tests/test_instruction_gate.py imports this module to check the SDOF counts against
bench/instruction_baseline.json.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
BASELINE = REPO / "bench" / "instruction_baseline.json"
MEASURED_FUNCTION = "*skyreach_measured_steps*"
DEFAULT_STEPS = 20000
TOLERANCE = 1.10  # the gate fails above this ratio to the baseline
VALGRIND_HINT = "valgrind not found: install it (Debian/Ubuntu: apt-get install valgrind)"


class CountError(RuntimeError):
    """A program or valgrind failed; the message has its output."""


def find_valgrind() -> str | None:
    return shutil.which("valgrind")


def valgrind_version(valgrind: str) -> str:
    out = subprocess.run([valgrind, "--version"], capture_output=True, text=True, check=False)
    return out.stdout.strip()


def _run(argv: list[str], timeout: float) -> subprocess.CompletedProcess[str]:
    try:
        return subprocess.run(
            argv, capture_output=True, text=True, timeout=timeout, check=False, stdin=subprocess.DEVNULL
        )
    except subprocess.TimeoutExpired as exc:
        raise CountError(f"timed out after {timeout} s: {' '.join(argv)}") from exc


def program_info(exe: Path) -> dict:
    proc = _run([str(exe), "--info"], timeout=60)
    if proc.returncode != 0:
        raise CountError(f"{exe} --info failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}")
    return json.loads(proc.stdout)


def program_cases(exe: Path) -> list[str]:
    proc = _run([str(exe), "--list"], timeout=60)
    if proc.returncode != 0:
        raise CountError(f"{exe} --list failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}")
    return [line.strip() for line in proc.stdout.splitlines() if line.strip()]


def count_case(exe: Path, case: str, valgrind: str, steps: int = DEFAULT_STEPS, timeout: float = 600) -> dict:
    """Runs one case under callgrind; returns the program's JSON line plus the instruction counts."""
    info = program_info(exe)
    with tempfile.TemporaryDirectory(prefix="skyreach-callgrind-") as tmp:
        out_file = Path(tmp) / "callgrind.out"
        argv = [
            valgrind,
            "--tool=callgrind",
            f"--toggle-collect={MEASURED_FUNCTION}",
            f"--callgrind-out-file={out_file}",
        ]
        if info.get("callgrind_client_requests"):
            argv.append("--instr-atstart=no")  # the program switches instrumentation on itself
        argv += [str(exe), "--case", case, "--steps", str(steps)]
        proc = _run(argv, timeout)
        if proc.returncode != 0:
            raise CountError(
                f"callgrind run of {case} failed ({proc.returncode}):\n  $ {' '.join(argv)}\n"
                f"{proc.stdout}\n{proc.stderr[-4000:]}"
            )
        summary = None
        for line in out_file.read_text(encoding="utf-8", errors="replace").splitlines():
            if line.startswith("summary:") or (summary is None and line.startswith("totals:")):
                summary = int(line.split(":", 1)[1].split()[0])
        if summary is None:
            raise CountError(f"no summary line in the callgrind output of {case}")
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        raise CountError(f"{case}: the program printed no result line:\n{proc.stdout}")
    result = json.loads(lines[-1])
    if result.get("steps") != steps:
        raise CountError(f"{case}: ran {result.get('steps')} steps, asked for {steps}")
    result["instructions"] = summary
    result["instructions_per_step"] = summary / steps
    result["compiler"] = info.get("compiler")
    result["flags"] = info.get("flags")
    return result


def count_all(
    exes: list[Path], valgrind: str, steps: int = DEFAULT_STEPS, only: list[str] | None = None, log=None, jobs: int = 1
) -> list[dict]:
    """Every case of every program (or only the named ones), `jobs` valgrind processes at a time.

    The counts do not depend on what else runs: callgrind counts instructions, not time.
    """
    work = [(exe, case) for exe in exes for case in program_cases(exe) if not only or case in only]

    def one(item: tuple[Path, str]) -> dict:
        exe, case = item
        r = count_case(exe, case, valgrind, steps)
        if log:
            print(f"  {case:28s} {r['instructions_per_step']:10.1f} instructions/step", file=log, flush=True)
        return r

    if jobs <= 1:
        return [one(w) for w in work]
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(one, work))


def load_baseline(path: Path = BASELINE) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def write_baseline(results: list[dict], valgrind: str, path: Path, gated: list[str]) -> None:
    first = results[0]
    doc = {
        "description": (
            "Instructions per engaged step() under callgrind (bench/callgrind_counts.py). "
            "tests/test_instruction_gate.py fails when a gated case exceeds tolerance x its value here. "
            "Re-record with: bash bench/run.sh --record-baseline"
        ),
        "recorded_with": {
            "compiler": first.get("compiler"),
            "flags": first.get("flags"),
            "valgrind": valgrind_version(valgrind),
            "machine": platform.machine(),
            "steps": first.get("steps"),
        },
        "tolerance": TOLERANCE,
        "gated_cases": gated,
        "instructions_per_step": {r["case"]: round(r["instructions_per_step"], 2) for r in results},
    }
    path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--exe", action="append", required=True, type=Path, help="instruction-count program (repeatable)")
    ap.add_argument("--steps", type=int, default=DEFAULT_STEPS)
    ap.add_argument("--case", action="append", help="only these cases (repeatable)")
    ap.add_argument("--jobs", type=int, default=2, help="valgrind processes at a time (default 2)")
    ap.add_argument("--json", type=Path, help="write the results here")
    ap.add_argument("--record-baseline", type=Path, help="write a new baseline file from the results")
    args = ap.parse_args(argv)

    valgrind = find_valgrind()
    if not valgrind:
        print(VALGRIND_HINT, file=sys.stderr)
        return 3
    print(f"callgrind ({valgrind_version(valgrind)}), {args.steps} engaged steps per case:", flush=True)
    try:
        results = count_all(args.exe, valgrind, args.steps, args.case, log=sys.stdout, jobs=args.jobs)
    except CountError as exc:
        print(exc, file=sys.stderr)
        return 1
    if args.json:
        args.json.write_text(
            json.dumps({"valgrind": valgrind_version(valgrind), "cases": results}, indent=2) + "\n", encoding="utf-8"
        )
    if args.record_baseline:
        gated = [r["case"] for r in results if r["case"].startswith("sdof_")]
        write_baseline(results, valgrind, args.record_baseline, gated)
        print(f"baseline written to {os.path.relpath(args.record_baseline)} (gated: {', '.join(gated)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
