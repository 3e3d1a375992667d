#!/usr/bin/env bash
# openEMS set-up time of the head phantom in each form Debian 12's openEMS 0.0.35 can be given:
#   boxes       voxphantom export --boxes: one <Material> per tissue of merged voxel boxes
#   polyhedron  one <PolyhedronReader> per tissue: its closed surface (voxphantom surface, STL)
#   disc        the DiscMaterial HDF5 (CSXCAD 0.6.2 rejects it: reported, not timed)
# Each runs `openEMS MODEL.xml --debug-material --no-simulation` (material set-up and dump only)
# and prints wall and CPU seconds (user + sys; on a shared machine CPU time is the steadier
# figure) and the size of the model. docs/formats.md, "openEMS", quotes these figures.
#   usage: bash bench/export/openems_setup.sh [BUILD_DIR [RES_MM [FORMS]]]   (default build 4 "boxes polyhedron disc")
set -euo pipefail
build=$(realpath "${1:-build}")
res=${2:-4}
forms=${3:-boxes polyhedron disc}
vp="$build/cli/voxphantom"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
"$vp" phantom head --res "$res" -o head.vdb -q > /dev/null
"$vp" export head.vdb --to openems --boxes --freq 900MHz -o boxes.xml -q
timed() { # name xml: set-up time of openEMS on xml, in its own folder
    mkdir -p "run_$1"
    ( cd "run_$1" && /usr/bin/time -f "%e %U %S" -o time.txt openEMS "../$2" --debug-material --no-simulation \
        > log.txt 2>&1 ) || true
    read -r wall user sys < "run_$1/time.txt"
    local bad=""
    grep -q -E "Unknown Property|Error" "run_$1/log.txt" && bad="  (openEMS reported: $(grep -m1 -E 'Unknown Property|Error' "run_$1/log.txt"))"
    printf '%-11s %9.1f s wall %9.1f s CPU  %s%s\n' "$1" "$wall" "$(echo "$user + $sys" | bc)" "$3" "$bad"
}
echo "head phantom at $res mm, $(sed -n 's/.*<!-- voxphantom phantom for openEMS: \([0-9 x]*\) voxels.*/\1/p' boxes.xml) voxels, load average $(cut -d' ' -f1-3 /proc/loadavg)"
for f in $forms; do
    case $f in
    boxes) timed boxes boxes.xml "$(grep -c '<Box' boxes.xml) boxes, $(du -k boxes.xml | cut -f1) KB of XML" ;;
    polyhedron)
        "$vp" surface head.vdb -o surf --format stl -q > /dev/null
        /usr/bin/python3 - <<'PY'
import os, re
x = open("boxes.xml").read()
mats = re.findall(r'<Material ID="(\d+)" Name="([^"]+)">\s*<Property ([^/]*)/>', x)
body = "".join(f'\n      <Material ID="{i}" Name="{n}">\n        <Property {p}/>\n        <Primitives>\n'
               f'          <PolyhedronReader Priority="10" FileName="../surf/{n}.stl" FileType="STL"/>\n'
               f'        </Primitives>\n      </Material>' for i, n, p in mats if os.path.exists(f"surf/{n}.stl"))
a, b = x.index("<Properties>") + len("<Properties>"), x.index("</Properties>")
open("poly.xml", "w").write(x[:a] + body + "\n    " + x[b:])
PY
        timed polyhedron poly.xml "$(ls surf/*.stl | wc -l) STL surfaces, $(du -ck surf/*.stl | tail -1 | cut -f1) KB" ;;
    disc)
        "$vp" export head.vdb --to openems --freq 900MHz -o disc -q
        timed disc disc.xml "$(du -k disc.h5 | cut -f1) KB of HDF5" ;;
    esac
done
