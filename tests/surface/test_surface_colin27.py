"""Colin27 (skipped without ../shared/data): each of the four FreeSurfer surfaces reads and passes
check (closed, outward, no self-intersections) and voxelized alone at 1 mm keeps its enclosed
volume (within 1 %). Voxelized together on the atlas grid with --mesh-frame tkr-radiological
(FreeSurfer surface RAS, x mirrored as FreeSurfer/SPM read this Analyze file): the frame fits the
atlas head better than the unmirrored one; brain.asc vs CSF+grey+white+glial Dice >= 0.9; the
inner skull and the brain surface enclose >= 99 % of the brain labels they should, with the Dice
within 1 % of the cap that the enclosed volumes allow (the shipped inner_skull.asc encloses 2444 mL
vs 1956 mL of CSF+grey+white+glial and brain.asc 2197 mL vs 1584 mL of grey+white+glial, so 0.9
is out of reach for those two pairs: docs/surface.md, "Colin27")."""
import json
import os

import nibabel as nib
import numpy as np

from vptest import check, done, need_data, vp

names = ["outer_skin", "outer_skull", "inner_skull", "brain"]
files = [need_data(f"colin27/{n}.asc") for n in names]
atlas = need_data("colin27/atlas.hdr")
vols = {}
for f in files:
    r = vp("check", f, "--json", ok=False)
    rep = json.loads(r.stdout)
    check(r.returncode == 0 and rep["defects"] == 0, f"{f} passes check")
    vols[f] = rep["meshes"][0]["volume_mm3"]
for n, f in zip(names, files):
    vp("voxelize", "--mesh", f"{f}:{n}", "--res", "1", "-o", f"{n}.nii.gz")
    v = float((np.asarray(nib.load(f"{n}.nii.gz").dataobj) > 0).sum())
    check(abs(v - vols[f]) <= 0.01 * vols[f], f"{n}: {v:.0f} voxels of 1 mm^3 vs enclosed {vols[f]:.0f} mm^3")

vp("convert", atlas, "atlas.nii.gz", "--tissues", f"{os.environ['VP_DATA_DIR']}/tissues_colin27.tsv")
a = np.asarray(nib.load("atlas.nii.gz").dataobj).squeeze()
dice = lambda x, y: 2 * (x & y).sum() / (x.sum() + y.sum())
cap = lambda x, y: 2 * min(x.sum(), y.sum()) / (x.sum() + y.sum())  # Dice if perfectly nested
args = []
for n, f in zip(names, files):
    args += ["--mesh", f"{f}:{n}"]
inside = {}
for frame in ["tkr", "tkr-radiological"]:
    vp("voxelize", *args, "--like", atlas, "--mesh-frame", frame, "-o", f"colin_{frame}.nii.gz")
    b = np.asarray(nib.load(f"colin_{frame}.nii.gz").dataobj).squeeze()
    check(b.shape == a.shape, f"{frame}: voxelized on the atlas grid {a.shape}")
    # ids 1..4 in --mesh order; nested: each voxel takes the innermost surface around it
    inside[frame] = {n: (b >= i + 1) for i, n in enumerate(names)}
head = a > 0
d_plain, d_rad = (dice(inside[f]["outer_skin"], head) for f in ["tkr", "tkr-radiological"])
check(d_rad > d_plain and d_rad >= 0.98,
      f"skin vs atlas head: Dice {d_rad:.4f} mirrored (tkr-radiological) > {d_plain:.4f} unmirrored")
ins = inside["tkr-radiological"]
brain_csf = np.isin(a, [1, 2, 3, 8])  # CSF, grey, white, glial matter
brain_gw = np.isin(a, [2, 3, 8])
for surf, lab, what in [("brain", brain_csf, "CSF+grey+white+glial")]:
    d = dice(ins[surf], lab)
    check(d >= 0.9, f"inside {surf} vs {what}: Dice {d:.3f} >= 0.9")
for surf, lab, what in [("inner_skull", brain_csf, "CSF+grey+white+glial"), ("brain", brain_gw, "grey+white+glial")]:
    x = ins[surf]
    d, c, cov = dice(x, lab), cap(x, lab), (x & lab).sum() / lab.sum()
    check(cov >= 0.99, f"inside {surf} holds {100 * cov:.2f} % of {what}")
    check(d >= 0.99 * c, f"inside {surf} vs {what}: Dice {d:.4f} (cap {c:.4f} from {x.sum() / 1e3:.0f} vs "
          f"{lab.sum() / 1e3:.0f} mL)")
done()
