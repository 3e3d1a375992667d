#!/usr/bin/env bash
# The study's chapter 5 reproduced on the built-in head phantom (docs/study.md): C3-Fp2, C3 to the
# contralateral (right) and to the ipsilateral (left) shoulder; 5 x 5 cm saline pads, 2 mA; dry and
# wet skin (study.json, six cases, fields of the three dry cases), then Table 5.3 (table53.json:
# V0 and V for +20% of each tissue group, 21 cases, metrics only), and the cephalic montage on the
# real Colin27 head when ../shared/data/colin27 is there (colin27_c3fp2.json). Prints the tables
# beside the study's numbers (tdcs_montages/tables.py).
# Usage: examples/tdcs_montages.sh [RES_MM] [OUT_DIR]   (voxphantom on PATH, or VP_BIN=...)
# CPU time (docs/study.md): study.json 136 s at 1 mm (the default), 18 s at 2 mm; table53.json
# 56 s at 2 mm (21 cases at tolerance 1e-9; at 1 mm expect about eight times that); Colin27 21 s.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
res=${1:-1}
out=${2:-tdcs_out}
vp=${VP_BIN:-voxphantom}
colin=${COLIN27:-$here/../../shared/data/colin27/atlas.hdr}
mkdir -p "$out"
"$vp" phantom head --res "$res" -o "$out/head.vdb"
"$vp" sweep "$out/head.vdb" --spec "$here/tdcs_montages/study.json" -o "$out/study"
"$vp" sweep "$out/head.vdb" --spec "$here/tdcs_montages/table53.json" -o "$out/table53"
python3 "$here/tdcs_montages/tables.py" "$out/study" "$out/table53"
if [ -f "$colin" ]; then
  "$vp" convert "$colin" "$out/colin27.vdb" --tissues colin27
  "$vp" sweep "$out/colin27.vdb" --landmarks auto --spec "$here/tdcs_montages/colin27_c3fp2.json" -o "$out/colin27"
  python3 - "$out/colin27/sweep.csv" <<'PY'
import csv, sys
print("\nColin27, C3-Fp2 (Table 5.1 conductivities): V0, S skin, mean |J| in grey and white matter (A/m^2)")
for r in csv.DictReader(open(sys.argv[1])):
    print(f"{r['case']:14s} V0 {float(r['V0_V']):7.3f} V  S skin {1e3 * float(r['tissue_skin_S']):4.0f}e-3  "
          f"GM {float(r['region_grey_matter_J_mean_A_per_m2']):.5f}  WM {float(r['region_white_matter_J_mean_A_per_m2']):.5f}")
PY
else
  echo "Colin27 not found at $colin (set COLIN27=.../atlas.hdr): its part is skipped"
fi
