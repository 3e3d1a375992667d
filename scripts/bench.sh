#!/usr/bin/env bash
# Runs every benchmark script in bench/*/run.sh with the build folder as argument (make bench).
set -euo pipefail
build=${1:-build}
for s in bench/*/run.sh; do
  [ -f "$s" ] || continue
  echo "== $s"
  bash "$s" "$build"
done
