#!/usr/bin/env bash
# Segmentation benchmark: frames per second and peak RSS for 50 and 200 synthetic VHP-size frames;
# then the keyframe interpolations (per-tissue, nested, guided) compared on the Colin27 cryosim
# stacks, the Dice table of docs/segmentation.md, and the registration on jittered Colin27 stacks
# (two palettes, 12 seeds; skipped when ../shared/data is absent).
# Usage: bench/segment/run.sh BUILD_DIR
set -euo pipefail
B=$(realpath "${1:-build}")
src=$(realpath "$(dirname "$0")/../..")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$B/bench/segment/bench_segment" "$B/cli/voxphantom" "$work" 50 200
mkdir "$work/methods"
(cd "$work/methods" && OMP_WAIT_POLICY=passive VP_BIN="$B/cli/voxphantom" VP_DATA="$src/../shared/data" VP_SRC="$src" \
  VP_DATA_DIR="$src/data" PYTHONPATH="$src/tests" PYTHONDONTWRITEBYTECODE=1 \
  /usr/bin/python3 "$src/tests/segment/test_segment_colin27.py" methods) || [ $? = 77 ]
(cd "$work/methods" && OMP_WAIT_POLICY=passive VP_BIN="$B/cli/voxphantom" VP_DATA="$src/../shared/data" VP_SRC="$src" \
  VP_DATA_DIR="$src/data" PYTHONPATH="$src/tests" PYTHONDONTWRITEBYTECODE=1 \
  /usr/bin/python3 "$src/tests/segment/test_segment_colin27.py" registration) || [ $? = 77 ]
