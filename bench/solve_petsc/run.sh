#!/usr/bin/env bash
# `voxphantom solve --backend petsc` against the native solver on the head phantom (C3 -> Fp2,
# voltage BC, --tol 1e-8): CG iterations, solver set-up (PETSc: matrix fill and preconditioner
# set-up) and solve wall seconds, and the peak resident memory of the largest rank (whole process:
# labels, native system, PETSc), for CG + GAMG and CG + BoomerAMG (hypre) at 1 and 2 ranks. Wall
# seconds are the slowest rank's; CPU seconds are rank 0's process CPU (the robust figure on a
# shared machine). Waiting ranks yield their core (mpi_yield_when_idle) instead of spinning.
# Usage: bench/solve_petsc/run.sh BUILD_DIR [RES_MM]   (docs/solver.md, "PETSc backend", shows its output)
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR [RES_MM]}
res=${2:-2}
vp="$(cd "$build" && pwd)/cli/voxphantom"
[ -x "$vp" ] || { echo "run.sh: $vp not built" >&2; exit 1; }
if ! ldd "$vp" | grep -q libpetsc || ! command -v mpirun >/dev/null; then
  echo "run.sh: no PETSc backend in this build (or no mpirun): skipped"; exit 0
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_WAIT_POLICY=passive OMPI_MCA_mpi_yield_when_idle=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$vp" phantom head --res "$res" -o head.vdb >/dev/null
args=(solve head.vdb --anode C3 --cathode Fp2 --no-png --fields none --tol 1e-8 --max-iter 1000)
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "load: $(uptime | sed 's/.*load average/load average/')"
echo
echo "head phantom, ${res} mm, C3 -> Fp2, one thread per rank"
echo
echo "| solver | ranks | unknowns | iterations | set-up wall (s) | solve wall (s) | set-up CPU (s) | solve CPU (s) | peak memory per rank (MB) |"
echo "|---|---|---|---|---|---|---|---|---|"
row() { # label ranks results.json rss-file
  python3 - "$@" <<'PY'
import json, sys
label, n, path, rss = sys.argv[1:5]
r = json.load(open(path))["solver"]
t, c = r["time_s"], r["cpu_s"]
mb = max(int(l.split()[-1]) for l in open(rss) if l.startswith("rss")) / 1024
print(f"| {label} | {n} | {r['active_voxels']:,} | {r['iterations']} | {t['solver_setup']:.2f} | {t['solver_solve']:.2f} "
      f"| {c['solver_setup']:.2f} | {c['solver_solve']:.2f} | {mb:.0f} |")
PY
}
OMP_NUM_THREADS=1 /usr/bin/time -f "rss %M" -o native.rss "$vp" "${args[@]}" -o native >/dev/null
row "native (multigrid CG)" 1 native/results.json native.rss
for pc in gamg hypre; do
  for n in 1 2; do
    mpirun --oversubscribe -n "$n" -x OMP_NUM_THREADS=1 /usr/bin/time -f "rss %M" -a -o "$pc$n.rss" \
      "$vp" "${args[@]}" --backend petsc --petsc-options "-pc_type $pc" -o "$pc$n" >/dev/null
    row "PETSc CG + $pc" "$n" "$pc$n/results.json" "$pc$n.rss"
  done
done
