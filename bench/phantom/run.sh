#!/usr/bin/env bash
# Head phantom benchmark: bash bench/phantom/run.sh BUILD_DIR [RES_MM...] (default: 1 0.5).
# 1. bench_phantom: generation, .vdb write and read of the dense volume (skipped where the dense
#    volume does not fit in memory). 2. `voxphantom phantom head -o X.vdb`, which writes the head
#    slab by slab as it is made: wall time, peak resident memory against the dense volume it
#    never holds (labels and regions, uint16), and the file's size.
set -euo pipefail
build=${1:-build}
shift || true
res=("$@")
[ ${#res[@]} -eq 0 ] && res=(1 0.5)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$build/bench/phantom/bench_phantom" "$tmp" "${res[@]}"
echo
printf '%-6s %14s %10s %14s %16s %12s\n' res_mm voxels wall_s peak_MB dense_MB vdb_MB
for r in "${res[@]}"; do
  /usr/bin/time -f '%e %M' -o "$tmp/time" "$build/cli/voxphantom" phantom head --res "$r" -o "$tmp/s.vdb" > "$tmp/out"
  read -r wall kb < "$tmp/time"
  voxels=$(sed -n 's/.*(\([0-9]*\) voxels,.*/\1/p' "$tmp/out")
  awk -v r="$r" -v n="$voxels" -v w="$wall" -v kb="$kb" -v b="$(stat -c %s "$tmp/s.vdb")" \
    'BEGIN { printf "%-6s %14s %10s %14.0f %16.0f %12.1f\n", r, n, w, kb / 1000, n * 4 / 1e6, b / 1e6 }'
  rm -f "$tmp/s.vdb"
done
