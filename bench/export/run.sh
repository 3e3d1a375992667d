#!/usr/bin/env bash
# Export benchmark: bash bench/export/run.sh BUILD_DIR [SOURCE_RES_MM [EXPORT_RES_MM]] (default 1 2).
# Prints seconds per format (target: under 5 s each on 2 cores) and the ratio to a raw write.
set -euo pipefail
build=${1:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$build/bench/export/bench_export" "$tmp" "${2:-1}" "${3:-2}"
