#!/usr/bin/env bash
# The solve under a competing busy process: `voxphantom solve` on the head phantom (C3-Fp2,
# --fields none) with the machine as it is ("quiet") and with one extra process spinning on a
# core ("busy"), for three OpenMP wait policies:
#   default   nothing set: voxphantom's getenv gives libgomp OMP_WAIT_POLICY=passive (core/vp_openmp.h)
#   spin3ms   GOMP_SPINCOUNT=300000: what libgomp does when nothing is set (spin about 3 ms, then sleep)
#   active    OMP_WAIT_POLICY=active: spin (about 5 minutes) before sleeping
# Prints the median solver wall seconds (results.json solver.time_s.solver_solve) and the whole
# computation (total_without_output) per policy and state, busy/quiet per policy (the fair share
# of one core out of two is 2.0), and each policy's solve time over the default's in the same
# state (on a machine that other jobs load already, "quiet" is contended too).
#   bash bench/solver/busy.sh BUILD_DIR [res_mm] [repeats]     (default 2 mm, 3 repeats)
set -euo pipefail
build=${1:-build}
res=${2:-2}
reps=${3:-3}
exe="$build/cli/voxphantom"
[ -x "$exe" ] || { echo "bench/solver/busy.sh: $exe not built"; exit 1; }
tmp=$(mktemp -d)
busy_pid=
cleanup() { [ -n "$busy_pid" ] && kill "$busy_pid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT "$exe" phantom head --res "$res" -o "$tmp/head.vdb" >/dev/null

policies=(default spin3ms active)
run_one() { # policy -> "solve_s total_s" on stdout
  local envs=(-u OMP_WAIT_POLICY -u GOMP_SPINCOUNT)
  case $1 in
    spin3ms) envs+=(GOMP_SPINCOUNT=300000) ;;
    active) envs+=(OMP_WAIT_POLICY=active) ;;
  esac
  rm -rf "$tmp/out"
  env "${envs[@]}" "$exe" solve "$tmp/head.vdb" --anode C3 --cathode Fp2 --fields none --no-png \
    -o "$tmp/out" >/dev/null 2>&1
  python3 -c 'import json,sys; t=json.load(open(sys.argv[1]))["solver"]["time_s"]; print(t["solver_solve"], t["total_without_output"])' \
    "$tmp/out/results.json"
}
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }

declare -A solve total
for state in quiet busy; do
  if [ $state = busy ]; then
    bash -c 'while :; do :; done' &
    busy_pid=$!
  fi
  for ((r = 0; r < reps; r++)); do
    for p in "${policies[@]}"; do # interleaved, so that a change of the machine's load hits every policy
      read -r s t < <(run_one "$p")
      solve[$state,$p]+="$s "
      total[$state,$p]+="$t "
    done
  done
  if [ $state = busy ]; then kill "$busy_pid"; wait "$busy_pid" 2>/dev/null || true; busy_pid=; fi
done

echo "# voxphantom solve, head phantom ${res} mm, C3-Fp2, --fields none, $(nproc) cores, OpenMP threads: default"
echo "# quiet: the machine as it is; busy: plus one process spinning on a core. Medians of $reps runs, wall s."
echo "# load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
printf "%-8s | %8s %8s %10s | %8s %8s %10s | %9s %9s\n" policy solve_q solve_b busy/quiet total_q total_b busy/quiet \
  q/default b/default
sq0= sb0=
for p in "${policies[@]}"; do
  sq=$(tr ' ' '\n' <<<"${solve[quiet,$p]}" | grep . | median)
  sb=$(tr ' ' '\n' <<<"${solve[busy,$p]}" | grep . | median)
  tq=$(tr ' ' '\n' <<<"${total[quiet,$p]}" | grep . | median)
  tb=$(tr ' ' '\n' <<<"${total[busy,$p]}" | grep . | median)
  [ -z "$sq0" ] && sq0=$sq sb0=$sb
  awk -v p="$p" -v sq="$sq" -v sb="$sb" -v tq="$tq" -v tb="$tb" -v sq0="$sq0" -v sb0="$sb0" \
    'BEGIN {printf "%-8s | %8.2f %8.2f %10.2f | %8.2f %8.2f %10.2f | %9.2f %9.2f\n", p, sq, sb, sb / sq, tq, tb, tb / tq,
            sq / sq0, sb / sb0}'
done
