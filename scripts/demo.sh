#!/usr/bin/env bash
# The whole pipeline on the built-in head phantom (make demo), into out/demo/report.html:
# head phantom -> synthetic cryosections (cryosim) -> segment (trained on 5 slices) -> label grid
# and its Dice against the truth -> closed surfaces (STL, NASTRAN) of the segmented labels ->
# voxel phantom at 2 mm (landmarks and cortex regions of the phantom, openEMS export) -> the study's six tDCS cases
# (examples/tdcs_montages/study.json) as one sweep -> one self-contained HTML report.
# Usage: scripts/demo.sh [BUILD_DIR] [OUT_DIR] [RES_MM]   (defaults build, out/demo, 2)
set -euo pipefail
build=${1:-build}
out=${2:-out/demo}
res=${3:-2}
vp="$build/cli/voxphantom"
src=$(cd "$(dirname "$0")/.." && pwd)
[ -x "$vp" ] || { echo "demo: $vp not found (build first: make build)" >&2; exit 1; }
rm -rf "$out"
mkdir -p "$out"
# The solver spins no idle threads, so it does not slow down a shared machine.
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
timings="$out/timings.tsv"
: >"$timings.tmp"

# stage NAME COMMAND...: runs it, prints and records its wall and CPU time and the command (as a user
# would type it in the output folder; $show instead when set, for the stages that are functions)
stage() {
  local name=$1
  shift
  echo "== $name"
  local t0 t1 dt cmd c0 c1
  t0=$(date +%s.%N)
  cpu_now
  c0=$cpu
  "$@"
  t1=$(date +%s.%N)
  cpu_now
  c1=$cpu
  dt=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
  cmd=${show:-$*}
  cmd=${cmd//$vp/voxphantom}
  cmd=${cmd//$out\//}
  cmd=${cmd//$src\//}
  printf '%s\t%s\t%s\t%s\n' "$name" "$dt" "$(awk -v a="$c0" -v b="$c1" 'BEGIN { printf "%.2f", b - a }')" "$cmd" >>"$timings.tmp"
  echo "   $name: $dt s"
}

# cpu=user + system CPU seconds of this shell's finished children (bash's `times`, second line;
# in the shell itself, not a subshell, which would count only its own)
cpu_now() {
  times >"$out/.times"
  cpu=$(awk 'NR == 2 { n = split($0, f, " "); s = 0
    for (i = 1; i <= n; i++) { split(f[i], p, "m"); s += p[1] * 60 + p[2] } printf "%.2f", s }' "$out/.times")
}

stage phantom "$vp" phantom head --res "$res" -o "$out/head.vdb"
# The truth's cortex regions (frontal ... somatosensory) as a region map for the sweep's metrics.
stage regions "$vp" convert "$out/head.vdb" "$out/head.nii"
stage cryosim "$vp" cryosim "$out/head.vdb" -o "$out/cryo" --noise 6 --seed 7

# Training slices an annotator would pick: the 1 mm phantom's slices 64, 282, 340, 386, 364
# (docs/segmentation.md) at this resolution, so every tissue of at least 1 mL is shown once.
nz=$(ls "$out/cryo" | grep -c '^slice_')
train=()
for k1 in 64 282 340 386 364; do
  k=$(awk -v k="$k1" -v r="$res" -v n="$nz" 'BEGIN { k = int(k / r + 0.5); if (k > n - 1) k = n - 1; printf "%04d", k }')
  train+=(--train "$out/cryo/slice_$k.png=$out/cryo/truth_$k.png")
done
stage segment "$vp" segment --images "$out/cryo/slice_*.png" "${train[@]}" --tissues "$out/cryo/tissues.tsv" \
  --like "$out/head.vdb" -o "$out/segmented.vdb" -q
dice() {
  "$vp" segment-eval "$out/segmented.vdb" "$out/cryo/truth.vdb" --json --group skin_fat=skin+fat \
    --group bone=skull+jaw+spine+scapula+humerus --group brain=grey_matter+white_matter >"$out/dice.json.tmp"
  mv "$out/dice.json.tmp" "$out/dice.json"
}
show="voxphantom segment-eval segmented.vdb cryo/truth.vdb --json --group ... > dice.json" stage dice dice

# Raw conformal surfaces of the segmented labels: touching tissues share faces, none cross.
stage surfaces "$vp" surface "$out/segmented.vdb" -o "$out/surfaces" \
  --only skin,skull,csf,grey_matter,white_matter --format stl,nas -q

# The voxel phantom: the segmented labels at RES_MM with the head's fiducials and shoulder points
# (as digitised on the subject; here taken from the phantom), and its openEMS export (900 MHz).
"$vp" info "$out/head.vdb" | awk '/^landmarks/ { f = 1; next } f && NF == 4 { print $1 "," $2 "," $3 "," $4 } f && NF == 0 { f = 0 }' \
  >"$out/landmarks.csv"
voxel_phantom() {
  "$vp" resample "$out/segmented.vdb" --res "$res" -o "$out/segmented_res.vdb" -q
  "$vp" landmarks set "$out/segmented_res.vdb" "$out/landmarks.csv" -o "$out/phantom.vdb" -q
  rm "$out/segmented_res.vdb"
  mkdir -p "$out/openems"
  "$vp" export "$out/phantom.vdb" --to openems --res "$res" --freq 900MHz -o "$out/openems/head" -q
}
show="voxphantom resample segmented.vdb --res $res; voxphantom landmarks set ... -o phantom.vdb; voxphantom export phantom.vdb --to openems --res $res --freq 900MHz -o openems/head" \
  stage voxel_phantom voxel_phantom

stage sweep "$vp" sweep "$out/phantom.vdb" --spec "$src/examples/tdcs_montages/study.json" \
  --regions "$out/head_regions.nii" --region-table "$out/head_regions.label.txt" -o "$out/sweep"

mv "$timings.tmp" "$timings"
rm -f "$out/.times"
t0=$(date +%s.%N)
"$vp" report "$out" -o "$out/report.html" >/dev/null
echo "== report: $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }') s"
echo "demo: open $out/report.html"
