#!/usr/bin/env bash
# Convergence table of `voxphantom solve` (--bc current, 10 mm discs, --pad-thickness 0) on the
# 3-shell (85/90/95 mm, 1/0.01/1 S/m) and 4-shell (82/85/90/95 mm, 0.33/1.79/0.01/0.43 S/m)
# spheres: RDM and MAG of E in the brain against the analytic series, at 2, 1.5, 1 and 0.75 mm,
# for both face schemes (--faces harmonic and subvoxel), and the 4-shell sphere with the head
# phantom's layers (4head, docs/validation.md); norm ratio = ||E|| / ||Eref|| over the brain.
# Usage: bench/solve_sphere/run.sh BUILD_DIR [RES...]   (docs/validation.md shows its output)
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR [RES...]}
shift
res=("$@")
[ ${#res[@]} -eq 0 ] && res=(2 1.5 1 0.75)
bin="$build/tests/fd_solver/test_solve_sphere"
[ -x "$bin" ] || { echo "run.sh: $bin not built (build the tests first)" >&2; exit 1; }
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo
echo "load: $(uptime | sed 's/.*load average/load average/')"
echo
echo "| case | h (mm) | faces | RDM | MAG | norm ratio | brain voxels | CG iterations | solve wall (s) |"
echo "|---|---|---|---|---|---|---|---|---|"
for c in 3shell 4shell 4thin 4head; do
  for h in "${res[@]}"; do
    # "3shell 2 mm harmonic: RDM 0.1 MAG 0.1, ||E|| 1.1 x the reference's (N brain voxels, I iterations, T s)",
    # one line per scheme
    "$bin" "$c" "$h" compare | sed -E 's/^([^ ]+) ([^ ]+) mm ([a-z]+): RDM ([^ ]+) MAG ([^ ]+), \|\|E\|\| ([^ ]+) x the reference.s \(([0-9]+) brain voxels, ([0-9]+) iterations, ([^ ]+) s\)$/| \1 | \2 | \3 | \4 | \5 | \6 | \7 | \8 | \9 |/' | grep '^|'
  done
done
