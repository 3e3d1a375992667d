#!/usr/bin/env bash
# The main job on the built-in head phantom (make demo). Outputs go to out/demo/.
set -euo pipefail
build=${1:-build}
vp="$build/cli/voxphantom"
out=out/demo
mkdir -p "$out"
"$vp" phantom head --res 1 -o "$out/head.vdb"
"$vp" info "$out/head.vdb"
"$vp" convert "$out/head.vdb" "$out/head.nii.gz"
echo "demo: wrote $out/head.vdb and $out/head.nii.gz"
