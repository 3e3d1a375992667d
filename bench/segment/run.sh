#!/usr/bin/env bash
# Segmentation benchmark: frames per second and peak RSS for 50 and 200 synthetic VHP-size frames.
# Usage: bench/segment/run.sh BUILD_DIR
set -euo pipefail
B=${1:-build}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$B/bench/segment/bench_segment" "$B/cli/voxphantom" "$work" 50 200
