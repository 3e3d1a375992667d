#!/usr/bin/env bash
# `voxphantom solve --backend petsc` against the native solver in the same run, on the head
# phantom (C3 -> Fp2, voltage BC, --tol 1e-8), one thread per rank:
#  1. preconditioners at 1 and 2 ranks (strong scaling, RES_MM): CG + GAMG (air eliminated and
#     as identity rows), CG + BoomerAMG (hypre), CG + PETSc's geometric multigrid on the DMDA
#     (Galerkin coarse operators; identity rows): iterations, set-up and solve wall and CPU
#     seconds, peak resident memory of the largest rank, halo values per matrix product;
#  2. weak scaling: the default solver with about the same cells per rank, 1 rank at
#     RES_MM * 2^(1/3), 2 ranks at RES_MM.
# Wall seconds are the slowest rank's; CPU seconds are rank 0's process CPU (the robust figure
# on a shared machine). Waiting ranks yield their core (mpi_yield_when_idle) instead of spinning.
#  3. memory per rank (`memory` as the third argument: this part only): every rank's peak
#     resident set at 1 and 3 ranks, with GAMG and with Jacobi (whose memory is the matrix's),
#     and the baseline of a run stopped after the labels, domain and pads (electrode off the body).
# Memory: during the solves each PETSc rank holds its box of the labels (read by box; rank 0 also
# the whole volume, from which it placed the electrodes), its sub-box system and its share of
# PETSc's matrix and preconditioner; after the solves every rank builds the whole native system
# (fields and metrics); check `free -g` first.
# Usage: bench/solve_petsc/run.sh BUILD_DIR [RES_MM [memory]]   (docs/solver.md, "PETSc backend",
# and docs/scaling.md show its output)
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR [RES_MM]}
res=${2:-2}
part=${3:-all}
vp="$(cd "$build" && pwd)/cli/voxphantom"
[ -x "$vp" ] || { echo "run.sh: $vp not built" >&2; exit 1; }
if ! ldd "$vp" | grep libpetsc >/dev/null || ! command -v mpirun >/dev/null; then
  echo "run.sh: no PETSc backend in this build (or no mpirun): skipped"; exit 0
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_WAIT_POLICY=passive OMPI_MCA_mpi_yield_when_idle=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
weak=$(python3 -c "print(f'{$res * 2 ** (1 / 3):.3f}')")
"$vp" phantom head --res "$res" -o head.vdb >/dev/null
"$vp" phantom head --res "$weak" -o weak.vdb >/dev/null
args=(--anode C3 --cathode Fp2 --no-png --fields none --tol 1e-8 --max-iter 300 -v)
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "load before: $(uptime | sed 's/.*load average/load average/')"
echo
row() { # label ranks results.json rss-file log
  python3 - "$@" <<'PY'
import json, re, sys
label, n, path, rss, log = sys.argv[1:6]
try:
    r = json.load(open(path))["solver"]
except OSError:
    err = [l.split(": ", 1)[-1] for l in open(log) if l.startswith("voxphantom solve:")][:1]
    print(f"| {label} | {n} | - | failed: {err[0].strip() if err else 'no results.json'} |||||||")
    sys.exit(0)
t, c = r["time_s"], r["cpu_s"]
mb = max(int(l.split()[-1]) for l in open(rss) if l.startswith("rss")) / 1024
m = re.search(r"halo (\d+) values", open(log).read())
halo = f"{int(m.group(1)):,}" if m else "-"
print(f"| {label} | {n} | {r['active_voxels']:,} | {r['iterations']} | {t['solver_setup']:.2f} | {t['solver_solve']:.2f} "
      f"| {c['solver_setup']:.2f} | {c['solver_solve']:.2f} | {mb:.0f} | {halo} |")
PY
}
header() {
  echo "| solver | ranks | unknowns | iterations | set-up wall (s) | solve wall (s) | set-up CPU (s) | solve CPU (s) | peak memory per rank (MB) | halo values per product |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
}
native() { # volume tag
  OMP_NUM_THREADS=1 /usr/bin/time -f "rss %M" -o "$2.rss" "$vp" solve "$1" "${args[@]}" -o "$2" >/dev/null 2>"$2.log"
  row "native (multigrid CG)" 1 "$2/results.json" "$2.rss" "$2.log"
}
petsc() { # label ranks volume tag petsc-options
  mpirun --oversubscribe -n "$2" -x OMP_NUM_THREADS=1 /usr/bin/time -f "rss %M" -a -o "$4.rss" \
    "$vp" solve "$3" "${args[@]}" --backend petsc --petsc-options "$5" -o "$4" >/dev/null 2>"$4.log" || true
  row "$1" "$2" "$4/results.json" "$4.rss" "$4.log"
}
ranks_rss() { # label ranks tag petsc-options [electrode]: every rank's peak memory (MB), rank order
  rm -f "$3".rss.*
  mpirun --oversubscribe -n "$2" -x OMP_NUM_THREADS=1 sh -c '/usr/bin/time -f "rss %M" -o "$0.rss.$OMPI_COMM_WORLD_RANK" "$@"' \
    "$3" "$vp" solve head.vdb --anode C3 --cathode "${5:-Fp2}" --no-png --fields none --tol 1e-4 --max-iter 3000 \
    --backend petsc --petsc-options "$4" -v -o "$3" >/dev/null 2>"$3.log" || true
  echo "| $1 | $2 | $(for f in $(ls "$3".rss.* | sort -t. -k3 -n); do awk '/^rss/ {printf "%.0f ", $2 / 1024}' "$f"; done)|"
  # the label file read by box (several ranks): each rank's box, its read time and its peak
  # during the solves, printed after the table
  grep -h "solve: rank [0-9]* \(read\|took\)" "$3.log" | sed "s/^debug: solve: /  $1, $2 ranks: /" >>reads.txt || true
}
if [ "$part" = memory ]; then
  echo "head phantom, ${res} mm, C3 -> Fp2: peak memory of every rank (MB), --tol 1e-4"
  echo
  echo "| run | ranks | peak memory of rank 0, 1, ... (MB) |"
  echo "|---|---|---|"
  ranks_rss "baseline: stopped after the domain (electrode off the body)" 1 base "-pc_type gamg" 0,0,300
  for n in 1 3; do ranks_rss "CG + GAMG (default)" "$n" "mg$n" "-pc_type gamg"; done
  for n in 1 3; do ranks_rss "CG + Jacobi" "$n" "jac$n" "-pc_type jacobi"; done
  echo
  if [ -s reads.txt ]; then echo "the labels read by box:"; cat reads.txt; echo; fi
  echo "load after: $(uptime | sed 's/.*load average/load average/')"
  exit 0
fi
echo "head phantom, ${res} mm, C3 -> Fp2: preconditioners, 1 and 2 ranks"
echo
header
native head.vdb native
for n in 1 2; do
  petsc "PETSc CG + GAMG (default)" "$n" head.vdb "gamg$n" "-pc_type gamg"
  petsc "PETSc CG + GAMG, identity rows" "$n" head.vdb "gamgid$n" "-pc_type gamg -vp_air identity"
  petsc "PETSc CG + BoomerAMG" "$n" head.vdb "hypre$n" "-pc_type hypre -pc_hypre_type boomeramg"
  petsc "PETSc CG + DMDA multigrid" "$n" head.vdb "mg$n" "-pc_type mg -pc_mg_levels 5 -pc_mg_galerkin pmat"
done
echo
echo "weak scaling: head phantom at ${weak} mm on 1 rank, ${res} mm on 2 ranks (default solver)"
echo
header
native weak.vdb wnative
petsc "PETSc CG + GAMG, ${weak} mm" 1 weak.vdb weak1 "-pc_type gamg"
row "PETSc CG + GAMG, ${res} mm" 2 gamg2/results.json gamg2.rss gamg2.log
echo
echo "load after: $(uptime | sed 's/.*load average/load average/')"
