"""Colin27 (skipped without ../shared/data): each of the four FreeSurfer surfaces reads and passes
check (closed, outward, no self-intersections) and voxelized alone at 1 mm keeps its enclosed
volume (within 1 %). Voxelized together on the atlas grid with --mesh-frame tkr (FreeSurfer
surface RAS of the atlas read as SPM and nibabel read Analyze, x = -i): the skin fits the atlas head
(Dice >= 0.98) better than the same skin mirrored left-right, which checks the handedness; brain.asc vs CSF+grey+white+glial Dice >= 0.9; the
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


def mirrored_asc(src, dst):
    """The surface mirrored in x (tkr x -> -x), faces re-ordered to stay outward."""
    lines = open(src).read().splitlines()
    nv, nf = map(int, lines[1].split()[:2])
    out = lines[:2]
    for ln in lines[2:2 + nv]:
        x, y, z, w = ln.split()
        out.append(f"{-float(x)} {y} {z} {w}")
    for ln in lines[2 + nv:2 + nv + nf]:
        a, b, c, w = ln.split()
        out.append(f"{a} {c} {b} {w}")
    open(dst, "w").write("\n".join(out) + "\n")


vp("voxelize", *args, "--like", atlas, "--mesh-frame", "tkr", "-o", "colin_tkr.nii.gz")
b = np.asarray(nib.load("colin_tkr.nii.gz").dataobj).squeeze()
check(b.shape == a.shape, f"voxelized on the atlas grid {a.shape}")
# ids 1..4 in --mesh order; nested: each voxel takes the innermost surface around it
ins = {n: (b >= i + 1) for i, n in enumerate(names)}
mirrored_asc(files[0], "skin_mirrored.asc")
vp("voxelize", "--mesh", "skin_mirrored.asc:outer_skin", "--like", atlas, "--mesh-frame", "tkr", "-o", "mirror.nii.gz")
m = np.asarray(nib.load("mirror.nii.gz").dataobj).squeeze() > 0
head = a > 0
d_tkr, d_mir = dice(ins["outer_skin"], head), dice(m, head)
check(d_tkr > d_mir and d_tkr >= 0.98, f"skin vs atlas head: Dice {d_tkr:.4f} > {d_mir:.4f} mirrored")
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
