#!/usr/bin/env bash
# Surface benchmark: bash bench/surface/run.sh BUILD_DIR [RES_MM] (default 1 mm). Use 2 threads
# (OMP_NUM_THREADS) to compare with the targets: < 30 s for all tissues, < 5 s for the 1 M check.
set -euo pipefail
build=${1:-build}
res=${2:-1}
OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} "$build/bench/surface/bench_surface" "$res"
