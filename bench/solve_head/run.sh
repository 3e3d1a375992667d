#!/usr/bin/env bash
# Convergence of the head phantom's solve with resolution (docs/validation.md): C3 -> Fp2, 2 mA,
# dry skin, 5x5 cm voltage pads, at 4, 2, 1 and 0.5 mm; V0 and every region's Jz_avg and Jxy_avg
# against the finest run, with each run's seconds and peak memory. With --store the finest run's
# figures become the reference that test_solve_head_reference checks 4 and 2 mm against
# (tests/fd_solver/head_reference.json); a list without 0.5 mm (e.g. `4 2 1`) is compared with that
# stored reference. The 0.5 mm run needs about 15 GB and minutes.
#   bash bench/solve_head/run.sh [BUILD] [--store] [RES_MM ...]
set -euo pipefail
build=${1:-build}
shift || true
store=0
if [ "${1:-}" = "--store" ]; then store=1; shift; fi
res=("$@")
[ ${#res[@]} -gt 0 ] || res=(4 2 1 0.5)
vp="$(cd "$build" && pwd)/cli/voxphantom"
src="$(cd "$(dirname "$0")/../.." && pwd)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
for r in "${res[@]}"; do
  "$vp" phantom head --res "$r" -o "h$r.vdb" >/dev/null
  /usr/bin/time -f "%e %M" -o "t$r.txt" "$vp" solve "h$r.vdb" --anode C3 --cathode Fp2 --fields none --no-png \
    -o "s$r" >/dev/null
  rm -f "h$r.vdb"
done
python3 - "$store" "$src/tests/fd_solver/head_reference.json" "${res[@]}" <<'PY'
import json, sys
store, ref_path, res = sys.argv[1] == "1", sys.argv[2], sys.argv[3:]
runs = {}
for r in res:
    j = json.load(open(f"s{r}/results.json"))
    wall, kb = open(f"t{r}.txt").read().split()
    runs[r] = {"V0_V": j["V0_V"], "active_voxels": j["solver"]["active_voxels"],
               "iterations": j["solver"]["iterations"], "wall_s": float(wall), "peak_MB": int(kb) / 1024,
               "regions": {g["name"]: {"Jz_avg_A_per_m2": g["Jz_avg_A_per_m2"], "Jxy_avg_A_per_m2": g["Jxy_avg_A_per_m2"]}
                           for g in j["regions"]}}
fine = res[-1]
f = runs[fine]
if not store and float(fine) > 0.5:
    # without the finest run, against the stored reference (what test_solve_head_reference checks)
    ref = json.load(open(ref_path))
    fine, f = f"{ref['res_mm']:g} (stored)", ref
names = list(f["regions"])
print(f"relative differences against the {fine} mm run (C3-Fp2, dry skin, 2 mA):")
print("| res mm | active voxels | iterations | wall s | peak MB | V0 V | dV0 | " +
      " | ".join(f"{n} Jz / Jxy" for n in names) + " |")
print("|---" * (7 + len(names)) + "|")
for r in res:
    x = runs[r]
    cells = []
    for n in names:
        a, b = x["regions"][n], f["regions"][n]
        cells.append(f"{a['Jz_avg_A_per_m2'] / b['Jz_avg_A_per_m2'] - 1:+.1%} / "
                     f"{a['Jxy_avg_A_per_m2'] / b['Jxy_avg_A_per_m2'] - 1:+.1%}")
    print(f"| {r} | {x['active_voxels']:,} | {x['iterations']} | {x['wall_s']:.1f} | {x['peak_MB']:.0f} | "
          f"{x['V0_V']:.3f} | {x['V0_V'] / f['V0_V'] - 1:+.1%} | " + " | ".join(cells) + " |")
if store:
    ref = {"what": "head phantom, voxphantom solve --anode C3 --cathode Fp2 (2 mA, dry skin, 5x5 cm voltage pads)",
           "regenerate_with": "bash bench/solve_head/run.sh build --store", "res_mm": float(fine),
           "V0_V": f["V0_V"], "regions": f["regions"]}
    with open(ref_path, "w") as out:
        json.dump(ref, out, indent=1)
        out.write("\n")
    print(f"stored the {fine} mm figures in {ref_path}")
PY
