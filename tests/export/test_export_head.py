"""The whole path on the head phantom: `phantom head --res 4`, then `export --res 12` (majority
vote) to openEMS (--boxes) and to NICT raw. Debian's openEMS must see, on every interior edge,
the average of the four voxels around it of the Gabriel 1996 values (computed here from the
table's gabriel names) of the raw export's voxels; the unmapped, voxel-free 'saline' row is air."""
import os
import subprocess

import numpy as np

from exportlib import cole_cole, gabriel_table, norm, openems_dump_errors
from vptest import check, check_near, done, need_program, vp

need_program("openEMS", "openems")
FREQ = 433e6
vp("phantom", "head", "--res", "4", "-o", "head.vdb")
vp("export", "head.vdb", "--to", "nict", "--res", "12", "--freq", "433MHz", "-o", "head12")
vp("export", "head.vdb", "--to", "openems", "--boxes", "--res", "12", "--freq", "433MHz", "-o", "head12.xml")

side = [l.rstrip("\n").split("\t") for l in open("head12.txt")]
meta = {r[0]: r[1:] for r in side if not r[0].startswith("#")}
nx, ny, nz = (int(x) for x in meta["dims"])
check(all(float(x) == 12 for x in meta["spacing_mm"]), f"spacing {meta['spacing_mm']}")
idx = np.fromfile("head12.raw", dtype=np.uint8).reshape(nz, ny, nx)
tissues = {}
for line in open(os.path.join(os.environ["VP_SRC"], "data", "tissues_table51.tsv")):
    f = line.rstrip("\n").split("\t")
    if not line.startswith("#") and f[0] != "id":
        tissues[int(f[0])] = (f[1], f[6])
tab = gabriel_table()
eps_of, sig_of = np.ones(256), np.zeros(256)
for i in range(1, len(tissues) + 1):
    row = meta[str(i)]
    name, gab = tissues[int(row[0])]
    check(row[1] == name, f"index {i} is tissue {name}")
    if norm(gab) in tab:
        eps_of[i], sig_of[i] = cole_cole(tab[norm(gab)], FREQ)
    else:
        check(not (idx == i).any(), f"unmapped tissue {name} has voxels")
        check(float(row[2]) == 1 and float(row[3]) == 0, f"unmapped, unused {name} exported as air")
    check_near(float(row[2]), eps_of[i], 1e-6 * eps_of[i], f"sidecar eps_r of {name}")
check(len(np.unique(idx)) >= 10, f"{len(np.unique(idx))} materials at 12 mm")

for f in os.listdir("."):
    if f.startswith("material_dump"):
        os.remove(f)
r = subprocess.run(["openEMS", "head12.xml", "--debug-material", "--no-simulation"], capture_output=True, text=True,
                   timeout=300)
check("Error" not in r.stdout + r.stderr, f"openEMS: {r.stdout[-1000:]} {r.stderr[-1000:]}")
dims, xs, errs, _ = openems_dump_errors("material_dump.vtr", eps_of[idx], sig_of[idx])
check(dims == (nx + 1, ny + 1, nz + 1), f"dump dims {dims} for {nx} x {ny} x {nz} voxels")
for name, worst in errs.items():
    print(f"head at 12 mm: openEMS {name} worst relative difference over interior edges {worst:.2e}")
    check(worst < 1e-5, f"openEMS {name} differs by {worst:.3g}")
done()
