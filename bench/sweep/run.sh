#!/usr/bin/env bash
# Sweep and leadfield figures on the 2 mm head phantom (docs/sweep.md), each beside its peer
# measured in the same run: the 78-case sweep (3 montages x 2 skins x 13 conductivity variants,
# metrics only) against the same cases' per-case cost with `solve` (3 cases timed, scaled to 78);
# the per-case time shares and, for a few cases solved both ways, the iterations with and without
# the warm start; the 21-electrode 10-20 leadfield; leadfield-eval of one montage with and without
# the process start, against a direct solve.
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
# iterations with and without the warm start: one montage's first variants solved both ways
python3 - <<'PY'
import json
s = json.load(open("spec.json"))
s["axes"][0]["montages"] = s["axes"][0]["montages"][:1]
s["axes"][2]["conductivities"][1]["tissues"] = ["skull", "csf", "grey_matter"]
s["measure_cold"] = True
json.dump(s, open("cold.json", "w"))
PY
"$vp" sweep h.vdb --spec cold.json -o cold >/dev/null
python3 - "$sweep_s" "$solve3" sw/sweep.json cold/sweep.json <<'PY'
import json, sys
sw, s3 = float(sys.argv[1]), float(sys.argv[2])
j = json.load(open(sys.argv[3]))
n = j["cases_total"]
ok = [c for c in j["cases"] if c["ok"]]
keys = ["prepare", "assembly", "setup", "solve", "metrics", "output"]
tot = {k: sum(c["solver"]["time_s"][k] for c in ok) for k in keys}
print(f"sweep: {n} cases ({j['cases_ok']} ok) in {sw:.1f} s, {sw / n:.2f} s per case; "
      f"solve one by one: {s3 / 3:.2f} s per case -> {n * s3 / 3:.1f} s for {n}; ratio {n * s3 / 3 / sw:.2f}x")
print("  time shares: " + ", ".join(f"{k} {tot[k] / sw:.0%}" for k in keys) +
      f", rest (process start, labels read, sweep.json/csv) {1 - sum(tot.values()) / sw:.0%}")
print("  per case (s): " + ", ".join(f"{k} {tot[k] / n:.3f}" for k in keys))
first = {}
for c in ok:
    first.setdefault(c["axes"]["montage"], c["solver"]["iterations"])
its = [c["solver"]["iterations"] for c in ok]
print(f"  iterations: first case of each montage {list(first.values())}, mean over all cases {sum(its) / len(its):.1f}")
k = json.load(open(sys.argv[4]))
print("  per case, warm start against a cold start (measure_cold):")
print(f"    {'case':34s} {'iter':>5s} {'cold':>5s} " + " ".join(f"{x:>8s}" for x in keys))
for c in k["cases"]:
    if not c["ok"]:
        continue
    v, t = c["solver"], c["solver"]["time_s"]
    cold = v.get("iterations_cold", v["iterations"])
    print(f"    {c['case']:34s} {v['iterations']:5d} {cold:5d} " + " ".join(f"{t[x]:8.3f}" for x in keys))
PY
t0=$(now); "$vp" leadfield h.vdb --electrodes 10-20 --reference Cz -o lf.h5 >/dev/null 2>&1; t1=$(now)
echo "leadfield: 21 electrodes (20 solves) at ${res} mm in $(echo "$t1 - $t0" | bc -l | cut -c1-6) s, $(du -m lf.h5 | cut -f1) MB"
cat > m.json <<'JSON'
{"bc": "current", "electrodes": [{"name": "a", "position": "C3", "current": "2mA"}, {"name": "c", "position": "Fp2", "current": "-2mA"}]}
JSON
t0=$(now); "$vp" leadfield-eval lf.h5 --montage m.json >ev.txt; t1=$(now)
ev=$(echo "$t1 - $t0" | bc -l)
t0=$(now); "$vp" leadfield-eval lf.h5 --montage m.json -o ev >/dev/null; t1=$(now)
evo=$(echo "$t1 - $t0" | bc -l)
# the peer: the process start alone (loading the shared libraries), the same command's --help
t0=$(now); "$vp" leadfield-eval --help >/dev/null; t1=$(now)
start=$(echo "$t1 - $t0" | bc -l)
inproc=$(python3 -c "import re,sys; t=re.search(r'read ([0-9.]+) s, superposition ([0-9.]+) s, output ([0-9.]+) s', open('ev.txt').read()); print(sum(map(float, t.groups())))")
t0=$(now); "$vp" solve h.vdb --anode C3 --cathode Fp2 --bc current --pad-shape disc --pad-size 12 --fields none --no-png -o d >/dev/null 2>&1; t1=$(now)
echo "leadfield-eval: one montage in $(echo "$ev" | cut -c1-6) s with the process start ($(echo "$evo" | cut -c1-6) s with -o: results.json, magE.nii.gz), $(echo "$inproc" | cut -c1-6) s without it (read, superposition, metrics); the process start alone (--help) $(echo "$start" | cut -c1-6) s; a direct current solve $(echo "$t1 - $t0" | bc -l | cut -c1-6) s"
