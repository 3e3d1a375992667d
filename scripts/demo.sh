#!/usr/bin/env bash
# The main job on the built-in head phantom (make demo): the phantom as a label volume (.vdb and
# .nii.gz), the study's C3-Fp2 tDCS simulation (2 mA, dry skin, 5x5 cm saline pads), closed tissue
# surfaces for CAD/FEM tools, and a voxel phantom for openEMS at 900 MHz. Outputs go to out/demo/.
set -euo pipefail
build=${1:-build}
vp="$build/cli/voxphantom"
out=out/demo
rm -rf "$out"
mkdir -p "$out"
# The solver spins no idle threads, so it does not slow down a shared machine.
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}

echo "== 1. head phantom at 1 mm"
"$vp" phantom head --res 1 -o "$out/head.vdb"
"$vp" info "$out/head.vdb"
"$vp" convert "$out/head.vdb" "$out/head.nii.gz"

echo "== 2. tDCS, C3-Fp2, 2 mA (study, chapter 5)"
"$vp" solve "$out/head.vdb" --anode C3 --cathode Fp2 --current 2mA -o "$out/tdcs_c3_fp2"
/usr/bin/python3 - "$out/tdcs_c3_fp2/results.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
s = r["solver"]
print(f"V0 = {r['V0_V']:.3f} V, impedance = {r['impedance_ohm']:.0f} ohm, power = {1e3 * r['power_W']:.3f} mW")
print(f"solver: {s['active_voxels']} active voxels, {s['iterations']} CG iterations, "
      f"{s['bytes_per_active_voxel']:.1f} bytes/voxel, {s['time_s']['total_without_output']:.1f} s")
print("voltage response S (Eq. 5.2):", ", ".join(f"{t['name']} {t['S']:.3f}" for t in r["tissues"] if t.get("S", 0) > 0.005))
PY

# Raw conformal surfaces: touching tissues share faces, so no two surfaces cross. (Decimation and
# smoothing work per tissue and can make neighbours cross; `surface` reports that, see docs/surface.md.)
echo "== 3. closed tissue surfaces (2 mm)"
"$vp" resample "$out/head.vdb" --res 2 -o "$out/head_2mm.vdb"
"$vp" surface "$out/head_2mm.vdb" -o "$out/surfaces" --only skin,skull,csf,grey_matter,white_matter \
    --format stl,nas
"$vp" check "$out"/surfaces/*.stl

echo "== 4. voxel phantom for openEMS at 900 MHz (2 mm)"
mkdir -p "$out/openems"
"$vp" export "$out/head.vdb" --to openems --res 2 --freq 900MHz -o "$out/openems/head"

echo "demo: results in $out/ (head.vdb, head.nii.gz, tdcs_c3_fp2/, surfaces/, openems/)"
