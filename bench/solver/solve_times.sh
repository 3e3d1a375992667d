#!/usr/bin/env bash
# The whole `voxphantom solve` command on the head phantom, C3 -> Fp2, as a user runs it: wall
# seconds, CPU seconds (user + system, all threads), peak RSS, the stages of results.json
# (solver.time_s; the assembly's CPU seconds too), CG iterations and the size of the output folder,
# with default outputs (|E| and phi as .nii.gz, PNGs) and with `--fields none`. Given a second
# build (a peer: main's, say), both run interleaved in the same run and the table ends with each
# one's best wall time and median CPU seconds and their ratios: on a shared machine only those
# ratios are robust (CPU seconds the more so: the load inflates them far less than wall time).
#   bash bench/solver/solve_times.sh BUILD [PEER_BUILD] [REPS] [RES_MM ...]   (default 3; 2 1)
#   VP_HEAD_DIR=DIR: use DIR/hRES.vdb (made by `voxphantom phantom head`) instead of making them
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
peer=${2:-}
[ -n "$peer" ] && [ "$peer" != "-" ] && peer=$(cd "$peer" && pwd) || peer=""
reps=${3:-3}
shift $(($# < 3 ? $# : 3))
res=("$@")
[ ${#res[@]} -gt 0 ] || res=(2 1)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# as a user runs it: no wait policy in the environment (voxphantom sets passive itself, core/vp_openmp.h)
unset OMP_WAIT_POLICY GOMP_SPINCOUNT
names=(ours)
bins=("$build/cli/voxphantom")
[ -n "$peer" ] && names+=(peer) && bins+=("$peer/cli/voxphantom")
echo "# $(nproc) cores, load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
printf "%-4s %-4s %-8s %3s %6s %6s %6s %6s %5s %3s | %6s %6s %6s %6s %6s %6s %6s %6s %6s %6s %14s\n" res mode build rep load wall \
  cpu "RSS_GB" out_MB it domain asm asmcpu setup solve fields metr writef png untimed V0_V
for r in "${res[@]}"; do
  if [ -n "${VP_HEAD_DIR:-}" ] && [ -f "$VP_HEAD_DIR/h$r.vdb" ]; then # phantoms made before (hR.vdb)
    ln -s "$VP_HEAD_DIR/h$r.vdb" "$work/h$r.vdb"
  else
    "${bins[0]}" phantom head --res "$r" -o "$work/h$r.vdb" >/dev/null
  fi
  for mode in default none; do
    extra=()
    [ "$mode" = none ] && extra=(--fields none)
    for ((k = 1; k <= reps; k++)); do
      for b in "${!bins[@]}"; do
        out="$work/s_${names[$b]}"
        load=$(cut -d' ' -f1 /proc/loadavg)
        /usr/bin/time -f "%e %M %U %S" -o "$work/t.txt" "${bins[$b]}" solve "$work/h$r.vdb" --anode C3 --cathode Fp2 \
          "${extra[@]}" -o "$out" >/dev/null
        python3 - "$r" "$mode" "${names[$b]}" "$k" "$load" "$work/t.txt" "$out" >>"$work/rows.txt" <<'PY'
import json, os, sys
r, mode, name, k, load, tf, out = sys.argv[1:]
wall, kb, usr, sys_ = open(tf).read().split()[-4:]
cpu = float(usr) + float(sys_)
j = json.load(open(os.path.join(out, "results.json")))
t = j["solver"]["time_s"]
size = sum(os.path.getsize(os.path.join(out, f)) for f in os.listdir(out)) / 1e6
timed = t["total_without_output"] + t["write_fields"] + t["write_png"]
c = j["solver"]["cpu_s"]
print(f"{r:4s} {mode:4s} {name:8s} {k:3s} {float(load):6.2f} {float(wall):6.2f} {cpu:6.2f} {int(kb) / 1e6:6.3f} {size:5.0f} "
      f"{j['solver']['iterations']:3d} | {t['domain']:6.2f} {t['assembly']:6.2f} {c['assembly']:6.2f} {t['solver_setup']:6.2f} "
      f"{t['solver_solve']:6.2f} {t['fields']:6.2f} {t['metrics']:6.2f} {t['write_fields']:6.2f} {t['write_png']:6.2f} "
      f"{float(wall) - timed:6.2f} {j['V0_V']:14.10f}")
PY
        tail -1 "$work/rows.txt"
      done
    done
  done
  rm -f "$work/h$r.vdb"
done
# best wall and median CPU per resolution, mode and build, and ours / peer; V0 of ours against the peer's
python3 - "$work/rows.txt" <<'PY'
import statistics, sys
best, cpu, v0 = {}, {}, {}
for line in open(sys.argv[1]):
    f = line.split()
    key = (f[0], f[1], f[2])
    best[key] = min(best.get(key, 1e30), float(f[5]))
    cpu.setdefault(key, []).append(float(f[6]))
    v0[key] = float(f[-1])
print("# best wall s and median CPU s (of the runs above):")
for (r, mode, name), w in sorted(best.items(), key=lambda x: (-float(x[0][0]), x[0][1], x[0][2])):
    c = statistics.median(cpu[(r, mode, name)])
    line = f"#   {r} mm {mode:7s} {name:5s} wall {w:6.2f}  CPU {c:6.2f}"
    if name == "ours" and (r, mode, "peer") in best:
        p = (r, mode, "peer")
        line += (f"   ours/peer wall {w / best[p]:.3f} CPU {c / statistics.median(cpu[p]):.3f}"
                 f"   V0 relative difference {abs(v0[(r, mode, name)] / v0[p] - 1):.1e}")
    print(line)
PY
