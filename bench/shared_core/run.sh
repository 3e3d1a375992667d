#!/usr/bin/env bash
# The parallel stages on a shared machine: solve, surface and segment, each run as a user runs it
# (OMP_WAIT_POLICY and GOMP_SPINCOUNT removed from the environment, so the programs' own default
# applies), with the machine as it is ("quiet") and with one extra process spinning on a core
# ("busy"), quiet and busy alternating in every round so that a change of the other jobs' load
# hits both. Prints per stage the median wall seconds of each state and busy/quiet (the target is
# at most 2.2: the fair share of one core out of two is 2.0), and first checks, from what libgomp
# prints as each executable starts (OMP_DISPLAY_ENV=verbose), that it runs the passive policy.
#   solve    voxphantom solve HEAD --anode C3 --cathode Fp2 --fields none --no-png (head phantom
#            SOLVE_RES mm): results.json solver_solve and total_without_output, and the wall time
#   surface  bench_surface SURFACE_RES (every tissue of the head phantom): decimation and all
#   segment  bench_segment (SEG_FRAMES synthetic VHP-size frames through `voxphantom segment`;
#            it runs SEG_FRAMES / 2 first, whose time is not counted)
#   bash bench/shared_core/run.sh BUILD_DIR [ROUNDS] [SOLVE_RES] [SURFACE_RES] [SEG_FRAMES]
#                                 (default 3 rounds, 2 mm, 2 mm, 20 frames)
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
rounds=${2:-3}
solve_res=${3:-2}
surf_res=${4:-2}
frames=${5:-20}
vox="$build/cli/voxphantom"
surf="$build/bench/surface/bench_surface"
seg="$build/bench/segment/bench_segment"
for e in "$vox" "$surf" "$seg"; do [ -x "$e" ] || { echo "bench/shared_core: $e not built"; exit 1; }; done
tmp=$(mktemp -d)
busy_pid=
cleanup() { [ -n "$busy_pid" ] && kill "$busy_pid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
clean_env=(env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT)
"${clean_env[@]}" "$vox" phantom head --res "$solve_res" -o "$tmp/head.vdb" >/dev/null

# the wait policy an executable runs with, as libgomp prints it when it starts (OMP_DISPLAY_ENV=verbose):
# the policy and its spin count (0: an idle thread sleeps at once)
policy_of() {
  "${clean_env[@]}" OMP_DISPLAY_ENV=verbose timeout 5 "$@" 2>&1 >/dev/null | tr -d "'" |
    awk '/OMP_WAIT_POLICY =/ {p = $3} /GOMP_SPINCOUNT =/ {s = $3} END {print (p ? p : "unknown") ", spin count " (s != "" ? s : "unknown")}' || true
}
echo "# OpenMP wait policy each executable runs with when the user sets none (libgomp's OMP_DISPLAY_ENV):"
echo "#   voxphantom solve: $(policy_of "$vox" solve "$tmp/head.vdb" --anode C3 --cathode Fp2 --fields none --no-png -o "$tmp/p")"
echo "#   bench_surface:    $(policy_of "$surf" "$surf_res")"
echo "#   voxphantom segment (bench_segment's child): $(policy_of "$vox" segment --help)"
rm -rf "$tmp/p"

run_solve() {
  rm -rf "$tmp/out"
  local t0 t1
  t0=$(date +%s.%N)
  "${clean_env[@]}" "$vox" solve "$tmp/head.vdb" --anode C3 --cathode Fp2 --fields none --no-png -o "$tmp/out" \
    >/dev/null 2>&1
  t1=$(date +%s.%N)
  python3 -c 'import json,sys; t=json.load(open(sys.argv[1]))["solver"]["time_s"]; print("solve_mg", t["solver_solve"]); print("solve_computation", t["total_without_output"]); print("solve_wall", float(sys.argv[3]) - float(sys.argv[2]))' \
    "$tmp/out/results.json" "$t0" "$t1"
}
run_surface() {
  "${clean_env[@]}" "$surf" "$surf_res" >"$tmp/surf.txt" 2>&1
  sed -n 's/.*decimation \([0-9.]*\) s.*/surface_decimation \1/p; s/^all tissues:.* wall \([0-9.]*\) s.*/surface_all \1/p' \
    "$tmp/surf.txt"
}
run_segment() {
  rm -rf "$tmp/seg" && mkdir "$tmp/seg"
  # two stacks (bench_segment needs two lengths): the shorter one warms the page cache
  "${clean_env[@]}" "$seg" "$vox" "$tmp/seg" "$((frames / 2))" "$frames" >"$tmp/seg.txt" 2>&1
  sed -n "s/^ *$frames frames: *\([0-9.]*\) s.*/segment_wall \1/p" "$tmp/seg.txt"
}

: >"$tmp/rows"
for ((r = 1; r <= rounds; r++)); do
  for state in quiet busy; do
    if [ $state = busy ]; then
      bash -c 'while :; do :; done' &
      busy_pid=$!
    fi
    for stage in solve surface segment; do
      if ! "run_$stage" >"$tmp/one" || [ ! -s "$tmp/one" ]; then
        echo "bench/shared_core: $stage failed ($state, round $r)" >&2
        exit 1
      fi
      sed "s/^/$state $r /" "$tmp/one" >>"$tmp/rows"
    done
    if [ $state = busy ]; then kill "$busy_pid"; wait "$busy_pid" 2>/dev/null || true; busy_pid=; fi
    echo "# round $r $state done, load average $(cut -d' ' -f1-3 /proc/loadavg)" >&2
  done
done

echo "# $(nproc) cores; quiet: the machine as it is; busy: plus one process spinning on a core"
echo "# $rounds rounds, quiet and busy alternating; medians, wall s; load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$tmp/rows" <<'PY'
import statistics, sys
v = {}
order = []
for line in open(sys.argv[1]):
    state, r, key, x = line.split()
    if key not in order: order.append(key)
    v.setdefault((state, key), []).append(float(x))
print(f"{'stage':20s} {'quiet_s':>8s} {'busy_s':>8s} {'busy/quiet':>10s}  {'(target <= 2.2)':s}")
for k in order:
    q, b = statistics.median(v.get(("quiet", k), [float("nan")])), statistics.median(v.get(("busy", k), [float("nan")]))
    print(f"{k:20s} {q:8.2f} {b:8.2f} {b / q:10.2f}  {'over' if b / q > 2.2 else 'ok'}")
PY
