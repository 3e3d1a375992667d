"""The whole path on the head phantom at 4 mm, in the openEMS form docs/formats.md tells users of
Debian 12's openEMS 0.0.35 to use (OUT_boxes.xml of the default export, or --boxes: its CSXCAD
cannot read a DiscMaterial file). The real
`openEMS --debug-material --no-simulation` must read it without "Unknown Property" or any read
error, and its material dump (material_dump.vtr, read with VTK) must hold, on every interior edge,
the average of the four voxels around it of the Gabriel 1996 values (computed here from the
table's gabriel names) of the labels, voxel by voxel; the voxels come from the NICT raw export
of the same volume. The unmapped, voxel-free 'saline' row is air. Also a 12 mm majority-vote
export (--res) the same way."""
import os
import subprocess

import numpy as np

from exportlib import cole_cole, gabriel_table, norm, openems_dump_errors
from vptest import check, check_near, done, need_program, vp

need_program("openEMS", "openems")
FREQ = 433e6
vp("phantom", "head", "--res", "4", "-o", "head.vdb")
tissues = {}
for line in open(os.path.join(os.environ["VP_SRC"], "data", "tissues_table51.tsv")):
    f = line.rstrip("\n").split("\t")
    if not line.startswith("#") and f[0] != "id":
        tissues[int(f[0])] = (f[1], f[6])
tab = gabriel_table()


def check_export(tag, res_args, boxes_only):
    """boxes_only: --boxes (OUT.xml alone), else the default export's OUT_boxes.xml."""
    vp("export", "head.vdb", "--to", "nict", *res_args, "--freq", "433MHz", "-o", tag)
    if boxes_only:
        vp("export", "head.vdb", "--to", "openems", "--boxes", *res_args, "--freq", "433MHz", "-o", f"{tag}.xml")
        model = f"{tag}.xml"
    else:
        vp("export", "head.vdb", "--to", "openems", *res_args, "--freq", "433MHz", "-o", f"{tag}_default")
        check(os.path.exists(f"{tag}_default.h5") and os.path.exists(f"{tag}_default.xml"), "DiscMaterial model too")
        model = f"{tag}_default_boxes.xml"
    side = [l.rstrip("\n").split("\t") for l in open(f"{tag}.txt")]
    meta = {r[0]: r[1:] for r in side if not r[0].startswith("#")}
    nx, ny, nz = (int(x) for x in meta["dims"])
    idx = np.fromfile(f"{tag}.raw", dtype=np.uint8).reshape(nz, ny, nx)
    eps_of, sig_of = np.ones(256), np.zeros(256)
    for i in range(1, len(tissues) + 1):
        row = meta[str(i)]
        name, gab = tissues[int(row[0])]
        check(row[1] == name, f"{tag}: index {i} is tissue {name}")
        if norm(gab) in tab:
            eps_of[i], sig_of[i] = cole_cole(tab[norm(gab)], FREQ)
        else:
            check(not (idx == i).any(), f"{tag}: unmapped tissue {name} has voxels")
            check(float(row[2]) == 1 and float(row[3]) == 0, f"{tag}: unmapped, unused {name} exported as air")
        check_near(float(row[2]), eps_of[i], 1e-6 * eps_of[i], f"{tag}: sidecar eps_r of {name}")
    check(len(np.unique(idx)) >= 10, f"{tag}: {len(np.unique(idx))} materials")
    for f in os.listdir("."):
        if f.startswith("material_dump"):
            os.remove(f)
    r = subprocess.run(["openEMS", model, "--debug-material", "--no-simulation"], capture_output=True,
                       text=True, timeout=1800)
    log = r.stdout + r.stderr
    # (openEMS 0.0.35 exits 1 after --no-simulation, whatever it read: the log is what tells)
    for bad in ("Unknown Property", "Error", "error", "failed"):
        check(bad not in log, f"{tag}: openEMS log says {bad!r}: {log[-1500:]}")
    dims, xs, errs, _ = openems_dump_errors("material_dump.vtr", eps_of[idx], sig_of[idx])
    check(dims == (nx + 1, ny + 1, nz + 1), f"{tag}: dump dims {dims} for {nx} x {ny} x {nz} voxels")
    for name, worst in errs.items():
        print(f"{tag}: openEMS {name} worst relative difference over the interior edges of {nx} x {ny} x {nz} "
              f"voxels {worst:.2e}")
        check(worst < 1e-5, f"{tag}: openEMS {name} differs by {worst:.3g}")


check_export("head4", [], False)
check_export("head12", ["--res", "12"], True)
done()
