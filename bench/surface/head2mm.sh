#!/usr/bin/env bash
# 2 mm head surfaces through gmsh: bash bench/surface/head2mm.sh BUILD_DIR. Runs the surface_head2mm
# test with the lightly decimated set as well (`--target-triangles 20000`, every tissue through
# `gmsh -3`), in a temporary folder, and prints its figures (triangles, enclosed and tetrahedra
# volumes, thin-shell volume change against the raw surfaces, round-trip Dice at 3000 triangles).
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
src=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
OMP_WAIT_POLICY=passive VP_BIN="$build/cli/voxphantom" VP_SRC="$src" VP_DATA_DIR="$src/data" \
  PYTHONPATH="$src/tests" PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 "$src/tests/surface/test_surface_head2mm.py" --light
