#!/usr/bin/env bash
# Solver benchmark: ours vs hypre PFMG-PCG on the 4-shell sphere and the head phantom.
#   bash bench/solver/run.sh BUILD_DIR [model:res_mm ...]     (default: shell:2 shell:1 head:2 head:1 head:0.75)
set -euo pipefail
build=${1:-build}
shift || true
exe="$build/bench/solver/bench_solver"
if [ ! -x "$exe" ]; then
  echo "bench/solver: $exe not built (needs libhypre-dev and an MPI -dev package)"
  exit 0
fi
# one MPI process, OpenMP on all cores for our solver; Open MPI may warn when run as root
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# idle OpenMP threads sleep instead of spinning: on a shared machine a spinning thread steals the
# core its partner needs, and every barrier then waits a scheduler slice (10x slower under load)
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
"$exe" "$@"
