#!/usr/bin/env bash
# The solve's CPU seconds, which a loaded machine inflates far less than its wall time: this build
# and a peer (main's, say) alternating, `voxphantom solve HEAD --anode C3 --cathode Fp2 --fields
# none --no-png [EXTRA...]`, REPS rounds. Per run: build, load, CG iterations, solve wall s, solve
# CPU s (results.json solver.cpu_s.solver_solve, all threads), assembly CPU s, V0; at the end the
# median solve CPU of each build and ours / peer.
#   bash bench/solver/solve_cpu.sh BUILD PEER_BUILD HEAD.vdb [REPS] [EXTRA...]   (default 3)
set -euo pipefail
build=$(cd "$1" && pwd)
peer=$(cd "$2" && pwd)
head=$3
reps=${4:-3}
shift $(($# < 4 ? $# : 4))
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "# $(nproc) cores; $head; extra options: ${*:-none}"
echo "build load it solve_s solve_cpu_s asm_cpu_s V0_V"
for ((k = 1; k <= reps; k++)); do
  for name in ours peer; do
    b=$build
    [ $name = peer ] && b=$peer
    rm -rf "$work/out"
    load=$(cut -d' ' -f1 /proc/loadavg)
    "$b/cli/voxphantom" solve "$head" --anode C3 --cathode Fp2 --fields none --no-png "$@" -o "$work/out" >/dev/null
    python3 -c 'import json, sys
j = json.load(open(sys.argv[1])); s = j["solver"]
print(sys.argv[2], sys.argv[3], s["iterations"], round(s["time_s"]["solver_solve"], 3), round(s["cpu_s"]["solver_solve"], 3),
      round(s["cpu_s"]["assembly"], 3), repr(j["V0_V"]))' "$work/out/results.json" $name "$load" | tee -a "$work/rows"
  done
done
python3 - "$work/rows" <<'PY'
import statistics, sys
c = {}
for line in open(sys.argv[1]):
    f = line.split()
    c.setdefault(f[0], []).append(float(f[4]))
o, p = statistics.median(c["ours"]), statistics.median(c["peer"])
print(f"# median solve CPU s: ours {o:.3f}, peer {p:.3f}, ours/peer {o / p:.3f}; load average at the end "
      + open("/proc/loadavg").read().split()[0])
PY
