#!/usr/bin/env bash
# Cross-compiles the SDOF controller for a Cortex-M7 (double, fpv5-d16) and a Cortex-M4F (float,
# fpv4-sp-d16), prints text/data/bss, the code reachable from step() and configure(), and whether
# step() calls soft-float double helpers or reaches an allocator. See embedded_build.py.
#
#   bash bench/embedded/build.sh [--json FILE] [--eigen DIR] [--build-dir DIR] [--verbose]
#
# Needs: apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
# and Eigen (cmeel-eigen in this Python's site-packages, $SKYREACH_EIGEN_PREFIX, or --eigen).
# Exit status: 0 ok, 1 build failed, 3 toolchain missing.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="${PYTHON:-python3}"
if ! command -v arm-none-eabi-g++ >/dev/null 2>&1; then
  echo "error: arm-none-eabi-g++ not found. Install the cross toolchain with:" >&2
  echo "  apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib" >&2
  exit 3
fi
exec "$PY" "$HERE/embedded_build.py" "$@"
