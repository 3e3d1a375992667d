#!/usr/bin/env bash
# Solver benchmarks:
#   bench_bandwidth   STREAM triad and the bytes per multigrid level against it (1 mm head)
#   bench_solver      ours vs hypre PFMG-PCG on the 4-shell sphere and the head phantom
#   busy.sh           the 2 mm solve with and without a competing busy process, per wait policy
#   bash bench/solver/run.sh BUILD_DIR [model:res_mm ...]     (bench_solver's cases; default
#                     shell:2 shell:1 head:2 head:1 head:0.75, hypre where its memory fits)
set -euo pipefail
build=${1:-build}
shift || true
# idle OpenMP threads sleep instead of spinning: on a shared machine a spinning thread steals the
# core its partner needs, and every barrier then waits a scheduler slice (busy.sh measures it)
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
"$build/bench/solver/bench_bandwidth" head:1 3
exe="$build/bench/solver/bench_solver"
if [ -x "$exe" ]; then
  # one MPI process, OpenMP on all cores for our solver; Open MPI may warn when run as root
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  "$exe" "$@"
else
  echo "bench/solver: $exe not built (needs libhypre-dev and an MPI -dev package)"
fi
bash bench/solver/busy.sh "$build" 2 3
