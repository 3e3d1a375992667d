#!/usr/bin/env bash
# Head phantom benchmark: bash bench/phantom/run.sh BUILD_DIR [RES_MM...] (default: 1 0.5).
set -euo pipefail
build=${1:-build}
shift || true
res=("$@")
[ ${#res[@]} -eq 0 ] && res=(1 0.5)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$build/bench/phantom/bench_phantom" "$tmp" "${res[@]}"
