#!/usr/bin/env bash
# Runs every skyreach benchmark and writes bench-results.json.
#
#   bash bench/run.sh [--quick] [--out FILE] [--record-baseline] [--build-dir DIR]
#
#   1. configure + build (Release, -j${SKYREACH_BENCH_JOBS:-2}) into build/bench, timed
#   2. skyreach_latency_bench   per-call step() latency of every case (1e7 timed calls each; --quick 2e5),
#                               and what publish() of telemetry.hpp adds to step() (SDOF and 6-DOF)
#   3. skyreach_rt_loop         10 kHz loop against the simulated rig (60 s; --quick 5 s)
#   4. skyreach_sim_bench       the simulator's speed: samples/s exact and rk4, the cost split, the
#                               open loop (11 repeats of 25 s of paper-10hz; --quick 3)
#   5. callgrind_counts.py      instructions per step() of every case (needs valgrind)
#   6. python_bench.py          the Python bindings, simulate() (paper-10hz, coupled-3dof), the NumPy
#                               loop, scipy.signal.lsim (+ python-control if installed), if skyreach imports
#   7. embedded/build.sh        Cortex-M sizes, if present and the cross toolchain is installed
#   8. report.py                merges the parts, prints the table, writes bench-results.json
#
# --record-baseline also rewrites bench/instruction_baseline.json from step 5 (the CI gate,
# tests/test_instruction_gate.py, compares against it). Tools: cmake and ninja from PATH (e.g.
# pip install cmake ninja), Eigen from $SKYREACH_EIGEN_PREFIX or the cmeel-eigen package of
# $PYTHON (default python3), else a system Eigen. The parts and logs stay in build/bench/results/.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PY="${PYTHON:-python3}"
QUICK=0
RECORD=0
OUT="$REPO/bench-results.json"
BUILD="$REPO/build/bench"
JOBS="${SKYREACH_BENCH_JOBS:-2}"

while [ $# -gt 0 ]; do
  case "$1" in
    --quick) QUICK=1 ;;
    --record-baseline) RECORD=1 ;;
    --out) OUT="$(realpath -m "$2")"; shift ;;
    --build-dir) BUILD="$(realpath -m "$2")"; shift ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "bench/run.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done

START=$(date +%s)
stamp() { echo "[$(( $(date +%s) - START )) s] $*"; }

# ---------------------------------------------------------------- tools
CMAKE="$(command -v cmake || true)"
if [ -z "$CMAKE" ]; then
  echo "bench/run.sh: cmake not found; pip install cmake ninja (or apt-get install cmake ninja-build)" >&2
  exit 1
fi
GENERATOR=()
if NINJA="$(command -v ninja)"; then GENERATOR=(-G Ninja "-DCMAKE_MAKE_PROGRAM=$NINJA"); fi
EIGEN_ARGS=()
if [ -n "${SKYREACH_EIGEN_PREFIX:-}" ]; then
  EIGEN_ARGS=("-DSKYREACH_EIGEN_PREFIX=$SKYREACH_EIGEN_PREFIX")
elif prefix="$("$PY" - <<'EOF' 2>/dev/null
import importlib.metadata as md
from pathlib import Path
for f in md.distribution("cmeel-eigen").files or []:
    if f.name == "Eigen3Config.cmake":
        p = Path(str(md.distribution("cmeel-eigen").locate_file(f))).resolve()
        print(next(q for q in p.parents if q.name == "cmeel.prefix"))
        break
EOF
)" && [ -n "$prefix" ]; then
  EIGEN_ARGS=("-DSKYREACH_EIGEN_PREFIX=$prefix")
fi

# ---------------------------------------------------------------- build
stamp "configure + build (Release) in $BUILD"
BUILD_START=$(date +%s.%N)
# A build dir configured with another generator cannot be reused.
if [ -f "$BUILD/CMakeCache.txt" ] && [ ${#GENERATOR[@]} -gt 0 ] && ! grep -q "CMAKE_GENERATOR:INTERNAL=Ninja" "$BUILD/CMakeCache.txt"; then
  rm -rf "$BUILD"
fi
"$CMAKE" -S "$REPO" -B "$BUILD" "${GENERATOR[@]}" -DCMAKE_BUILD_TYPE=Release -DSKYREACH_BUILD_BENCH=ON \
  -DSKYREACH_BUILD_TESTS=OFF -DSKYREACH_BUILD_PYTHON=OFF "${EIGEN_ARGS[@]}" >/dev/null
"$CMAKE" --build "$BUILD" -j "$JOBS"
BUILD_SECONDS=$(awk -v a="$BUILD_START" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
stamp "built in ${BUILD_SECONDS} s"
BIN="$BUILD/bench"
PARTS="$BUILD/results"
mkdir -p "$PARTS"
rm -f "$PARTS"/*.json
NOTES=()
QUICK_FLAG=()
[ $QUICK -eq 1 ] && QUICK_FLAG=(--quick)

# ---------------------------------------------------------------- C++ benchmarks
stamp "latency benchmark"
"$BIN/skyreach_latency_bench" "${QUICK_FLAG[@]}" --json "$PARTS/latency.json" | tee "$PARTS/latency.txt"

stamp "real-time loop"
"$BIN/skyreach_rt_loop" "${QUICK_FLAG[@]}" --json "$PARTS/rt.json" | tee "$PARTS/rt.txt"

stamp "simulator speed"
"$BIN/skyreach_sim_bench" "${QUICK_FLAG[@]}" --json "$PARTS/sim.json" | tee "$PARTS/sim.txt"

stamp "instruction counts (callgrind)"
if command -v valgrind >/dev/null 2>&1; then
  BASELINE_ARGS=()
  [ $RECORD -eq 1 ] && BASELINE_ARGS=(--record-baseline "$REPO/bench/instruction_baseline.json")
  "$PY" "$REPO/bench/callgrind_counts.py" --exe "$BIN/skyreach_instructions" --exe "$BIN/skyreach_instructions_mdof" \
    --json "$PARTS/instructions.json" "${BASELINE_ARGS[@]}" | tee "$PARTS/instructions.txt"
else
  NOTES+=(--note "instructions=valgrind not found (apt-get install valgrind)")
  echo "valgrind not found: instruction counts skipped (apt-get install valgrind)"
fi

# ---------------------------------------------------------------- other parts, when present
stamp "Python benchmark"
if [ -f "$REPO/bench/python_bench.py" ]; then
  if "$PY" -c "import skyreach._core" 2>/dev/null; then
    PYQ=()
    if [ $QUICK -eq 1 ] && grep -q -- "--quick" "$REPO/bench/python_bench.py"; then PYQ=(--quick); fi
    if ! "$PY" "$REPO/bench/python_bench.py" "${PYQ[@]}" --json "$PARTS/python.json" | tee "$PARTS/python.txt"; then
      NOTES+=(--note "python=bench/python_bench.py failed (see $PARTS/python.txt)")
    fi
  else
    NOTES+=(--note "python=skyreach is not importable by $PY (pip install . first)")
    echo "skyreach is not importable by $PY: Python benchmark skipped (pip install . first)"
  fi
else
  NOTES+=(--note "python=bench/python_bench.py not present")
fi

stamp "embedded build sizes"
if [ -f "$REPO/bench/embedded/build.sh" ]; then
  set +e
  bash "$REPO/bench/embedded/build.sh" --json "$PARTS/embedded.json" > "$PARTS/embedded.txt" 2>&1
  rc=$?
  set -e
  tail -n 20 "$PARTS/embedded.txt"
  if [ $rc -eq 3 ]; then
    NOTES+=(--note "embedded=cross toolchain missing (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib)")
  elif [ $rc -ne 0 ]; then
    NOTES+=(--note "embedded=bench/embedded/build.sh failed with status $rc (see $PARTS/embedded.txt)")
  fi
else
  NOTES+=(--note "embedded=bench/embedded/build.sh not present")
fi

# ---------------------------------------------------------------- merge
stamp "report"
"$PY" "$REPO/bench/report.py" --mode "$([ $QUICK -eq 1 ] && echo quick || echo full)" \
  --latency "$PARTS/latency.json" --rt "$PARTS/rt.json" --sim "$PARTS/sim.json" \
  --instructions "$PARTS/instructions.json" --build-seconds "$BUILD_SECONDS" \
  --python "$PARTS/python.json" --embedded "$PARTS/embedded.json" "${NOTES[@]}" --out "$OUT"
stamp "done"
