#!/usr/bin/env bash
# `voxphantom solve --backend petsc` against the native solver in the same run, on the head
# phantom (C3 -> Fp2, voltage BC, --tol 1e-8), one thread per rank:
#  1. preconditioners at 1 and 2 ranks (strong scaling, RES_MM): CG + BoomerAMG with 3-D settings
#     (the default) and with hypre's own, CG + GAMG, CG + PETSc's geometric multigrid on the DMDA
#     (Galerkin coarse operators; identity rows; 50 iterations, it does not converge here):
#     iterations, set-up and solve wall and CPU seconds, peak resident memory of the largest
#     rank, halo values per matrix product;
#  2. weak scaling: the default solver with about the same cells per rank, 1 rank at
#     RES_MM * 2^(1/3), 2 ranks at RES_MM.
# Wall seconds are the slowest rank's; CPU seconds are rank 0's process CPU (the robust figure
# on a shared machine). Waiting ranks yield their core (mpi_yield_when_idle) instead of spinning.
#  3. memory per rank (`memory` as the third argument: this part only): every rank's peak
#     resident set at 1 and 3 ranks, with the default, GAMG and Jacobi (whose memory is the matrix's),
#     and the baseline of a run stopped after the labels, domain and pads (electrode off the body)
#     at 1 and 3 ranks (rank 0's placement).
# Memory: several ranks read a .vdb by box: rank 0 places the electrodes from a streamed pass
# over the file and a box of it per pad, and the ranks count the planes of the DMDA's split on
# slabs of the domain, without the whole volume (1 rank reads it whole); during the solves each PETSc rank holds its one box of the labels (read by
# box: its sub-box and its own box with the output halo), its sub-box system and its share of
# PETSc's matrix and preconditioner; after the solves each rank builds its own box's system and
# potential from the box it holds (rank 0 also the whole grid's for NIfTI, .vdb and figures: not
# asked for here); check `free -g` first.
#  4. `strong` as the third argument: the default solver at 1 and 2 ranks and the native one only.
#  5. `placement` as the third argument: the baseline at 1 and 3 ranks, a 3-rank run through the
#     placement (stopped at its first iteration: -ksp_max_it 1 with Jacobi; no solve: fits the
#     1 mm head here), with every rank's placement reads and peak and rank 0's memory before and
#     after it (-v), and the placement's summaries from one streamed pass over the file
#     (bench_labels_scan) against a whole read (`voxphantom info`), peak memory and seconds.
# Usage: bench/solve_petsc/run.sh BUILD_DIR [RES_MM [memory|strong|placement]]   (docs/solver.md,
# "PETSc backend", and docs/scaling.md show its output)
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR [RES_MM]}
res=${2:-2}
part=${3:-all}
vp="$(cd "$build" && pwd)/cli/voxphantom"
scan="$(cd "$build" && pwd)/bench/solve_petsc/bench_labels_scan"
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
[ "$part" = all ] && "$vp" phantom head --res "$weak" -o weak.vdb >/dev/null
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
    # not converged (or failed): the iterations, wall seconds and residual of PETSc's log line,
    # the largest rank's memory and process CPU seconds (set-up and solve together)
    txt = open(log).read()
    m = re.search(r"(\d+) iterations to relative residual (\S+) .*setup ([\d.]+) s, solve ([\d.]+) s", txt)
    rows = [l.split() for l in open(rss) if l.startswith("rss")]
    mb = max(int(r[1]) for r in rows) / 1024 if rows else 0
    cpu = max(float(r[3]) + float(r[4]) for r in rows if len(r) > 4) if rows else 0
    if not m:
        err = [l.split(": ", 1)[-1] for l in txt.splitlines() if l.startswith("voxphantom solve:")][:1]
        print(f"| {label} | {n} | - | failed: {err[0].strip() if err else 'no results.json'} |||||||")
        sys.exit(0)
    print(f"| {label} | {n} | - | {m.group(1)}, not converged (relative residual {m.group(2)}) | {m.group(3)} | {m.group(4)} "
          f"| {cpu:.2f} (set-up + solve, whole process) || {mb:.0f} | - |")
    sys.exit(0)
t, c = r["time_s"], r["cpu_s"]
mb = max(int(l.split()[1]) for l in open(rss) if l.startswith("rss")) / 1024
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
  mpirun --oversubscribe -n "$2" -x OMP_NUM_THREADS=1 /usr/bin/time -f "rss %M cpu %U %S" -a -o "$4.rss" \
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
  # during the solves, and the box of the domain it holds after them, printed after the table
  grep -h "solve: rank [0-9]* \(read\|took\|holds\|placed\)\|solve: memory after \(reading the volume\|the domain\):" "$3.log" |
    sed "s/^debug: solve: /  $1, $2 ranks: /" >>reads.txt || true
}
# BoomerAMG's 3-D settings (HMIS coarsening, ext+i interpolation of at most 4 entries, strength
# 0.5, one level of aggressive coarsening): the default (fd_solver/petsc_dmda.c)
h3d="-pc_hypre_boomeramg_coarsen_type HMIS -pc_hypre_boomeramg_interp_type ext+i -pc_hypre_boomeramg_P_max 4"
h3d="$h3d -pc_hypre_boomeramg_strong_threshold 0.5 -pc_hypre_boomeramg_agg_nl 1"
if [ "$part" = memory ]; then
  echo "head phantom, ${res} mm, C3 -> Fp2: peak memory of every rank (MB), --tol 1e-4"
  echo
  echo "| run | ranks | peak memory of rank 0, 1, ... (MB) |"
  echo "|---|---|---|"
  for n in 1 3; do ranks_rss "baseline: stopped after the domain (electrode off the body)" "$n" "base$n" "-pc_type gamg" 0,0,300; done
  for n in 1 3; do ranks_rss "CG + BoomerAMG 3-D (default)" "$n" "h3d$n" "-pc_type hypre $h3d"; done
  for n in 1 3; do ranks_rss "CG + GAMG" "$n" "mg$n" "-pc_type gamg"; done
  for n in 1 3; do ranks_rss "CG + Jacobi" "$n" "jac$n" "-pc_type jacobi"; done
  echo
  if [ -s reads.txt ]; then echo "the labels read by box:"; cat reads.txt; echo; fi
  echo "load after: $(uptime | sed 's/.*load average/load average/')"
  exit 0
fi
if [ "$part" = placement ]; then
  echo "head phantom, ${res} mm: the placement (a run stopped after the domain: electrode off the body), peak memory (MB)"
  echo
  echo "| run | ranks | peak memory of rank 0, 1, ... (MB) |"
  echo "|---|---|---|"
  for n in 1 3; do ranks_rss "baseline: stopped after the domain (electrode off the body)" "$n" "base$n" "-pc_type gamg" 0,0,300; done
  ranks_rss "through the placement, stopped at the first iteration" 3 place3 "-pc_type jacobi -ksp_max_it 1"
  echo
  if [ -s reads.txt ]; then echo "the placement (-v):"; grep "placed\|memory after" reads.txt; echo; fi
  if [ -x "$scan" ]; then
    /usr/bin/time -f "  peak %M kB, %e s wall, %U s user, %S s system" "$scan" head.vdb 2>&1
    /usr/bin/time -f "  whole read (voxphantom info): peak %M kB, %e s wall, %U s user, %S s system" "$vp" info head.vdb 2>&1 >/dev/null
  fi
  echo "load after: $(uptime | sed 's/.*load average/load average/')"
  exit 0
fi
if [ "$part" = strong ]; then
  # strong scaling of the default solver against the native one, 1 and 2 ranks (RES_MM 1: the
  # 1 mm head, about 9 GB per rank with the default: check `free -g` first)
  echo "head phantom, ${res} mm, C3 -> Fp2: the default solver at 1 and 2 ranks"
  echo
  header
  native head.vdb native
  for n in 1 2; do petsc "PETSc CG + BoomerAMG 3-D (default)" "$n" head.vdb "h3d$n" "-pc_type hypre $h3d"; done
  echo
  echo "load after: $(uptime | sed 's/.*load average/load average/')"
  exit 0
fi
echo "head phantom, ${res} mm, C3 -> Fp2: preconditioners, 1 and 2 ranks"
echo
header
native head.vdb native
for n in 1 2; do
  petsc "PETSc CG + BoomerAMG 3-D (default)" "$n" head.vdb "h3d$n" "-pc_type hypre $h3d"
  petsc "PETSc CG + BoomerAMG, hypre's defaults" "$n" head.vdb "hypre$n" \
    "-pc_type hypre -pc_hypre_type boomeramg -pc_hypre_boomeramg_coarsen_type Falgout \
     -pc_hypre_boomeramg_interp_type classical -pc_hypre_boomeramg_P_max 0 -pc_hypre_boomeramg_strong_threshold 0.25 \
     -pc_hypre_boomeramg_agg_nl 0"
  petsc "PETSc CG + GAMG" "$n" head.vdb "gamg$n" "-pc_type gamg"
  # DMDA multigrid does not converge on the head: 50 iterations give its memory and cost per iteration
  petsc "PETSc CG + DMDA multigrid (50 iterations)" "$n" head.vdb "mg$n" \
    "-pc_type mg -pc_mg_levels 5 -pc_mg_galerkin pmat -ksp_max_it 50"
done
echo
echo "weak scaling: head phantom at ${weak} mm on 1 rank, ${res} mm on 2 ranks (default solver)"
echo
header
native weak.vdb wnative
petsc "PETSc CG + BoomerAMG 3-D, ${weak} mm" 1 weak.vdb weak1 "-pc_type hypre $h3d"
row "PETSc CG + BoomerAMG 3-D, ${res} mm" 2 h3d2/results.json h3d2.rss h3d2.log
echo
echo "load after: $(uptime | sed 's/.*load average/load average/')"
