"""OpenVDB's own vdb_print (Debian libopenvdb-tools) lists the grids of a voxphantom .vdb: Int32
trees "labels" and "regions" with the right active voxel counts, and the metadata scheme of
docs/formats.md (dims, tissues, landmarks, exact geometry)."""
import json
import re
import subprocess

import numpy as np

import iotest_data as D
from vptest import check, done, need_program, vp

exe = need_program("vdb_print", "libopenvdb-tools")
lab, doc = D.write_with_meta("in")
vp("convert", "in.nii.gz", "head.vdb")
out = subprocess.run([exe, "-l", "-m", "head.vdb"], capture_output=True, text=True, check=True).stdout

grids = {}
for block in out.split("Name: ")[1:]:
    name = block.split("\n", 1)[0].strip()
    grids[name] = block
check(set(grids) == {"labels", "regions"}, f"grids {sorted(grids)}")


def field(block, key):
    m = re.search(r"^\s*" + re.escape(key) + r":\s*(.*)$", block, re.M)
    return m.group(1).strip() if m else None


for name, data in (("labels", lab), ("regions", D.regions(lab))):
    b = grids.get(name, "")
    check((field(b, "Type") or "").startswith("Tree_int32"), f"{name}: type {field(b, 'Type')}")
    n = int((field(b, "Number of active voxels") or "-1").replace(",", ""))
    check(n == int((data > 0).sum()), f"{name}: {n} active voxels, expected {(data > 0).sum()}")
    check(field(b, "Background value") == "0", f"{name}: background")
b = grids.get("labels", "")
check(field(b, "dims") == "[21, 17, 13]", f"dims metadata {field(b, 'dims')}")
check(field(b, "spacing_mm") == "[1.25, 0.8, 2]", f"spacing_mm {field(b, 'spacing_mm')}")
check(field(b, "origin_mm") == "[-31.3, 17.125, -40.0625]", f"origin_mm {field(b, 'origin_mm')}")
check(field(b, "landmark:nasion") == "[0.5, 31.25, -3.125]", f"landmark {field(b, 'landmark:nasion')}")
tissues = json.loads(field(b, "tissues") or "[]")
check([(t["id"], t["name"], t["gabriel"]) for t in tissues] == [(t[0], t[1], t[4]) for t in D.TISSUES],
      f"tissues metadata {tissues}")
check(field(b, "provenance") == doc["provenance"], "provenance")
check(field(b, "voxel dimensions") == "[1.25, 0.8, 2]", f"transform voxel size {field(b, 'voxel dimensions')}")
done()
