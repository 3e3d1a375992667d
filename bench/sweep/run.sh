#!/usr/bin/env bash
# Sweep and leadfield figures on the 2 mm head phantom (docs/sweep.md), each beside its peer
# measured in the same run: the 78-case sweep (3 montages x 2 skins x 13 conductivity variants,
# metrics only) against the same cases' per-case cost with `solve` (3 cases timed, scaled to 78);
# the 21-electrode 10-20 leadfield; leadfield-eval of one montage against a direct solve.
#   bash bench/sweep/run.sh [BUILD] [RES_MM]
set -euo pipefail
build=${1:-build}
res=${2:-2}
vp="$(cd "$build" && pwd)/cli/voxphantom"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
now() { date +%s.%N; }
"$vp" phantom head --res "$res" -o h.vdb >/dev/null
cat > spec.json <<'JSON'
{"current": "2mA", "bc": "voltage", "pad": {"shape": "rect", "size": "50x50", "thickness": 3},
 "axes": [
  {"name": "montage", "montages": [{"name": "C3-Fp2", "anode": "C3", "cathode": "Fp2"},
                                   {"name": "C3-shR", "anode": "C3", "cathode": "shoulder_right"},
                                   {"name": "C3-shL", "anode": "C3", "cathode": "shoulder_left"}]},
  {"name": "skin", "conductivities": [{"name": "dry", "set": {"skin": 0.0002}}, {"name": "wet", "set": {"skin": 0.25}}]},
  {"name": "variant", "conductivities": [{"name": "table"},
     {"each_tissue": "+20%", "tissues": ["skin", "fat", "muscle", "skull", "csf", "grey_matter", "white_matter",
                                         "cerebellum", "eye", "tongue", "lung", "spine"]}]}],
 "fields": "none", "png": false, "measure_cold": false}
JSON
t0=$(now); "$vp" sweep h.vdb --spec spec.json -o sw >/dev/null; t1=$(now)
sweep_s=$(echo "$t1 - $t0" | bc -l)
# the peer: solve, one process per case, for three cases (each a different montage)
t0=$(now)
for c in Fp2 shoulder_right shoulder_left; do
  "$vp" solve h.vdb --anode C3 --cathode "$c" --fields none --no-png -o "s_$c" >/dev/null
done
t1=$(now)
solve3=$(echo "$t1 - $t0" | bc -l)
python3 - "$sweep_s" "$solve3" sw/sweep.json <<'PY'
import json, sys
sw, s3 = float(sys.argv[1]), float(sys.argv[2])
j = json.load(open(sys.argv[3]))
n = j["cases_total"]
its = [c["solver"]["iterations"] for c in j["cases"] if c["ok"]]
asm = sum(c["solver"]["time_s"]["assembly"] for c in j["cases"] if c["ok"])
sol = sum(c["solver"]["time_s"]["solve"] for c in j["cases"] if c["ok"])
met = sum(c["solver"]["time_s"]["metrics"] + c["solver"]["time_s"]["output"] for c in j["cases"] if c["ok"])
print(f"sweep: {n} cases ({j['cases_ok']} ok) in {sw:.1f} s, {sw / n:.2f} s per case; "
      f"solve one by one: {s3 / 3:.2f} s per case -> {n * s3 / 3:.1f} s for {n}; ratio {n * s3 / 3 / sw:.2f}x")
print(f"  iterations per case: first {its[0]}, mean {sum(its) / len(its):.1f}; time shares: assembly {asm / sw:.0%}, "
      f"solve {sol / sw:.0%}, metrics and output {met / sw:.0%}")
PY
t0=$(now); "$vp" leadfield h.vdb --electrodes 10-20 --reference Cz -o lf.h5 >/dev/null 2>&1; t1=$(now)
echo "leadfield: 21 electrodes (20 solves) at ${res} mm in $(echo "$t1 - $t0" | bc -l | cut -c1-6) s, $(du -m lf.h5 | cut -f1) MB"
cat > m.json <<'JSON'
{"bc": "current", "electrodes": [{"name": "a", "position": "C3", "current": "2mA"}, {"name": "c", "position": "Fp2", "current": "-2mA"}]}
JSON
t0=$(now); "$vp" leadfield-eval lf.h5 --montage m.json >/dev/null; t1=$(now)
ev=$(echo "$t1 - $t0" | bc -l)
t0=$(now); "$vp" solve h.vdb --anode C3 --cathode Fp2 --bc current --pad-shape disc --pad-size 12 --fields none --no-png -o d >/dev/null 2>&1; t1=$(now)
echo "leadfield-eval: one montage in $(echo "$ev" | cut -c1-6) s (process included); a direct current solve $(echo "$t1 - $t0" | bc -l | cut -c1-6) s"
