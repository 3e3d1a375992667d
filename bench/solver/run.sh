#!/usr/bin/env bash
# Solver benchmarks:
#   bench_bandwidth   STREAM triad and the bytes per multigrid level against it (1 mm head)
#   bench_sweep_layout  the smoother's sweep in the solver's row layout against split colours
#   bench_solver      ours vs hypre PFMG-PCG and BoomerAMG-PCG on the head phantom, hypre on 1
#                     and on NRANKS MPI ranks, ours on as many threads (and on 1)
#   busy.sh           the 2 mm solve with and without a competing busy process, per wait policy
#   bash bench/solver/run.sh BUILD_DIR [model:res_mm ...]     (bench_solver's cases; default
#                     head:2 head:1 head:0.75, hypre where its memory fits in VP_BENCH_MEM_MB)
#   NRANKS (default: the cores) sets the ranks and threads
set -euo pipefail
build=${1:-build}
shift || true
# idle OpenMP threads sleep instead of spinning: on a shared machine a spinning thread steals the
# core its partner needs, and every barrier then waits a scheduler slice (busy.sh measures it)
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
"$build/bench/solver/bench_bandwidth" head:1 3
"$build/bench/solver/bench_sweep_layout"
exe="$build/bench/solver/bench_solver"
if [ -x "$exe" ]; then
  # NRANKS processes; rank 0 runs ours on NRANKS OpenMP threads while the others sleep, so no
  # binding of a rank to a core (--bind-to none); Open MPI may refuse root without the two variables
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  np=${NRANKS:-$(nproc)}
  OMP_NUM_THREADS=$np mpirun -n "$np" --bind-to none --oversubscribe "$exe" "$@"
else
  echo "bench/solver: $exe not built (needs libhypre-dev and an MPI -dev package)"
fi
bash bench/solver/busy.sh "$build" 2 3
