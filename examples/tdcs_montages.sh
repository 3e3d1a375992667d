#!/usr/bin/env bash
# The three montages of the study's chapter 5 (C3-Fp2, C3 to the contralateral and to the
# ipsilateral shoulder; 5 x 5 cm saline pads, 2 mA) with dry skin, and C3-Fp2 with wet skin, on the
# built-in head phantom. Each output folder has results.json (V0, impedance, Eq. 5.1 averages per
# lobe, voltage responses S of Eq. 5.2), regions.csv, the fields and the cut-plane figures.
# Usage: examples/tdcs_montages.sh [RES_MM] [OUT_DIR]   (voxphantom on PATH, or VP_BIN=...)
set -euo pipefail
res=${1:-2}
out=${2:-tdcs_out}
vp=${VP_BIN:-voxphantom}
mkdir -p "$out"
"$vp" phantom head --res "$res" -o "$out/head.vdb"
"$vp" solve "$out/head.vdb" --anode C3 --cathode Fp2 -o "$out/c3_fp2"
"$vp" solve "$out/head.vdb" --anode C3 --cathode shoulder_right -o "$out/c3_shoulder_contra"
"$vp" solve "$out/head.vdb" --anode C3 --cathode shoulder_left -o "$out/c3_shoulder_ipsi"
"$vp" solve "$out/head.vdb" --anode C3 --cathode Fp2 --sigma skin=0.25 -o "$out/c3_fp2_wet"
for d in c3_fp2 c3_shoulder_contra c3_shoulder_ipsi c3_fp2_wet; do
  python3 - "$out/$d/results.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
S = {t["name"]: t["S"] for t in r["tissues"]}
motor = next((g for g in r["regions"] if g["name"] == "motor"), None)
print(f"{sys.argv[1]}: V0 {r['V0_V']:.2f} V, S skin {S.get('skin', 0):.3f} fat {S.get('fat', 0):.3f} "
      f"muscle {S.get('muscle', 0):.3f}" + (f", motor Jz/Jin {motor['Jz_avg_per_J_in']:.4f}" if motor else ""))
PY
done
