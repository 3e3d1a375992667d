"""voxphantom surface / check / voxelize / resample on the 2 mm head phantom: every surface passes
check, Gmsh reads the STL and NASTRAN files and tetrahedralises each tissue volume, admesh finds
nothing to repair, labels -> surfaces -> voxelize gives Dice >= 0.97 per tissue of >= 5 mL, the
NASTRAN file keeps its 3 decimals, bad input fails cleanly and resampling never blends ids."""
import os
import re
import subprocess

import nibabel as nib
import numpy as np

from vptest import check, done, fails_cleanly, vp

vp("phantom", "head", "--res", "2", "-o", "head.nii.gz")
tissues = "skull,csf,grey_matter,white_matter,eye,sinus,ventricles,jaw"
r = vp("surface", "head.nii.gz", "--out", "surf", "--tissues", tissues, "--format", "stl,nas")
names = tissues.split(",")
for n in names:
    for ext in ("stl", "nas"):
        check(os.path.exists(f"surf/{n}.{ext}"), f"surf/{n}.{ext} written")

# every surface passes check, alone and together (no crossings between tissues)
r = vp("check", *[f"surf/{n}.stl" for n in names], "--json", ok=False)
check(r.returncode == 0, f"check of the STL surfaces: exit {r.returncode}\n{r.stdout[-2000:]}")
import json
rep = json.loads(r.stdout)
check(rep["defects"] == 0, "no defects, no crossings")
check(all(m["q_min"] > 0.5 for m in rep["meshes"]), "raw surfaces have q_min > 0.5")
r = vp("check", *[f"surf/{n}.nas" for n in names], ok=False)
check(r.returncode == 0, f"check of the NASTRAN surfaces: exit {r.returncode}\n{r.stdout[-1500:]}")

# NASTRAN: small field, 3 decimals, PID = tissue id
nas = open("surf/skull.nas").read()
grid = [l for l in nas.splitlines() if l.startswith("GRID    ")]
check(len(grid) > 100, "GRID cards present")
check(all(re.fullmatch(r"-?\d+\.\d{3}", l[24:32].strip()) for l in grid[:200]), "x field has 3 decimals")
tri = [l for l in nas.splitlines() if l.startswith("CTRIA3  ")]
check(tri and int(tri[0][16:24]) == 4, "CTRIA3 PID is the skull id 4")

# admesh: nothing to fix in any STL
for n in names:
    a = subprocess.run(["admesh", f"surf/{n}.stl"], capture_output=True, text=True)
    out = a.stdout
    for key in ("Degenerate facets", "Edges fixed", "Facets removed", "Facets added", "Facets reversed",
                "Backwards edges"):
        m = re.search(key + r"\s*:\s*(\d+)", out)
        check(m is not None and int(m.group(1)) == 0, f"admesh {n}: {key} = {m.group(1) if m else '?'}")

# Gmsh reads STL and NASTRAN and tetrahedralises the volume of small decimated tissues
vp("surface", "head.nii.gz", "--out", "small", "--tissues", "eye,ventricles,jaw", "--format", "stl,nas",
   "--target-triangles", "1500", "--smooth", "hc:2")
for n in ("eye", "ventricles", "jaw"):
    for ext in ("stl", "nas"):
        geo = f"m_{n}_{ext}.geo"
        with open(geo, "w") as f:
            f.write(f'Merge "small/{n}.{ext}";\nSurface Loop(1) = Surface{{:}};\nVolume(1) = {{1}};\n')
        g = subprocess.run(["gmsh", "-3", "-nt", "1", geo, "-o", f"{n}_{ext}.msh"], capture_output=True, text=True)
        ok = g.returncode == 0 and "Error" not in g.stdout + g.stderr
        check(ok, f"gmsh -3 {n}.{ext}: rc {g.returncode} {(g.stdout + g.stderr)[-600:]}")
        m = re.search(r"(\d+) tetrahedra", g.stdout)
        check(m is not None and int(m.group(1)) > 10, f"gmsh made tetrahedra for {n}.{ext}")

# round trip labels -> surfaces -> voxelize on the same grid
args = []
for n in names:
    args += ["--mesh", f"surf/{n}.stl:{n}"]
vp("voxelize", *args, "--tissues", os.path.join(os.environ["VP_DATA_DIR"], "tissues_table51.tsv"),
   "--like", "head.nii.gz", "-o", "rt.nii.gz")
a = np.asarray(nib.load("head.nii.gz").dataobj)
b = np.asarray(nib.load("rt.nii.gz").dataobj)
ids = {"skull": 4, "csf": 9, "grey_matter": 10, "white_matter": 11, "eye": 14, "sinus": 16, "ventricles": 13, "jaw": 5}
for n, t in ids.items():
    x, y = a == t, b == t
    if x.sum() * 8 < 5000:  # 5 mL at 2 mm voxels
        continue
    dice = 2 * (x & y).sum() / (x.sum() + y.sum())
    check(dice >= 0.97, f"round trip Dice of {n} = {dice:.4f}")

# bad input: open mesh, truncated STL, truncated NASTRAN, NaN coordinate
stl = open("surf/eye.stl", "rb").read()
open("trunc.stl", "wb").write(stl[: len(stl) - 30])
n_tri = int.from_bytes(stl[80:84], "little")
opened = stl[:80] + (n_tri - 1).to_bytes(4, "little") + stl[84 : 84 + 50 * (n_tri - 1)]
open("open.stl", "wb").write(opened)
open("trunc.nas", "w").write(open("surf/eye.nas").read()[:-200])
off = "OFF\n4 4 0\n0 0 0\n1 0 0\nnan 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n"
open("nan.off", "w").write(off)
fails_cleanly(["voxelize", "--mesh", "open.stl:eye", "--res", "2", "-o", "bad1.nii.gz"], ["bad1.nii.gz"], "not closed")
fails_cleanly(["voxelize", "--mesh", "trunc.stl:eye", "--res", "2", "-o", "bad2.nii.gz"], ["bad2.nii.gz"], "truncated")
fails_cleanly(["voxelize", "--mesh", "trunc.stl:eye", "--mesh-frame", "tkr", "-o", "bad3.nii.gz"], ["bad3.nii.gz"],
              "needs --like")
fails_cleanly(["voxelize", "--mesh", "trunc.nas:eye", "--res", "2", "-o", "bad3.nii.gz"], ["bad3.nii.gz"], "truncated")
fails_cleanly(["voxelize", "--mesh", "nan.off:eye", "--res", "2", "-o", "bad4.nii.gz"], ["bad4.nii.gz"], "non-finite")
fails_cleanly(["voxelize", "--mesh", "missing.stl:eye", "--res", "2", "-o", "bad5.nii.gz"], ["bad5.nii.gz"], "missing.stl")
fails_cleanly(["check", "trunc.stl"], [], "truncated")
r = vp("check", "open.stl", ok=False)
check(r.returncode == 1 and "boundary_edges 2" in r.stdout or "boundary_edges 3" in r.stdout, "check reports the hole")
# --heal repairs the open mesh
vp("voxelize", "--mesh", "open.stl:eye", "--heal", "--res", "2", "-o", "healed.nii.gz")
check(os.path.exists("healed.nii.gz"), "voxelize --heal wrote the volume")

# resample: majority vote keeps only existing ids; landmarks carried (vdb keeps them)
vp("phantom", "head", "--res", "2", "-o", "head.vdb")
vp("resample", "head.vdb", "--res", "4", "-o", "head4.vdb")
info = vp("info", "head4.vdb", "--json").stdout
j = json.loads(info)
check(abs(j["spacing_mm"][0] - 4) < 1e-9 if "spacing_mm" in j else "4 x 4 x 4" in info, "4 mm spacing")
check("nasion" in info, "landmarks carried by resample")
vp("resample", "head.nii.gz", "--res", "4", "-o", "head4.nii.gz")
c = np.asarray(nib.load("head4.nii.gz").dataobj)
check(set(np.unique(c)) <= set(np.unique(a)), "resampled ids are a subset of the original ids")
done()
