"""`voxphantom phantom`: the sphere written as NIfTI read back by nibabel (affine, shell volumes
against the exact ones), the head written as .vdb listed by OpenVDB's own vdb_print, the
summary, and bad arguments that must fail with one line and no output."""
import json
import math
import os
import shutil
import subprocess

import nibabel
import numpy as np

from vptest import check, check_near, done, fails_cleanly, vp

# Sphere at 1 mm through NIfTI and nibabel.
r = vp("phantom", "sphere", "--radii", "40,45,50", "--sigma", "1,0.01,1", "--names", "in,mid,out",
       "--res", "1", "-o", "s.nii.gz")
check("sphere phantom" in r.stdout and "mid" in r.stdout, f"summary names the shells: {r.stdout!r}")
img = nibabel.load("s.nii.gz")
lab = np.asarray(img.dataobj).astype(np.int64)
aff = img.affine
check(np.allclose(np.diag(aff)[:3], [1, 1, 1]), f"spacing 1 mm: {aff}")
n = lab.shape[0]
check(lab.shape == (n, n, n) and n % 2 == 0, f"cubic even grid: {lab.shape}")
check_near(aff[0, 3], -(n - 1) / 2, 1e-6, "grid symmetric about the origin (x)")
counts = np.bincount(lab.ravel(), minlength=4)
r_in = 0
for i, ro in enumerate([40, 45, 50]):
    exact = 4 / 3 * math.pi * (ro ** 3 - r_in ** 3)
    check(abs(counts[i + 1] - exact) <= 0.01 * exact, f"shell {i + 1}: {counts[i + 1]} mm^3 vs {exact:.0f}")
    r_in = ro
# The centre voxels are the inner shell, the corners outside.
c = n // 2
check(lab[c, c, c] == 1 and lab[0, 0, 0] == 0, "centre inner shell, corner outside")

# Head at 4 mm as .vdb: OpenVDB's own reader lists the label and region grids.
r = vp("phantom", "head", "--res", "4", "-o", "head.vdb")
for t in ["skin", "grey_matter", "vena_cava", "sinus"]:
    check(t in r.stdout, f"summary lists {t}")
check(os.path.getsize("head.vdb") > 0, "head.vdb written")
if shutil.which("vdb_print"):
    p = subprocess.run(["vdb_print", "-l", "head.vdb"], capture_output=True, text=True)
    check(p.returncode == 0, f"vdb_print reads head.vdb: {p.stderr}")
    check("labels" in p.stdout and "regions" in p.stdout, f"grids labels and regions: {p.stdout}")
info = vp("info", "head.vdb", "--json")
try:
    j = json.loads(info.stdout)
    text = json.dumps(j)
    for name in ["nasion", "inion", "preauricular_left", "preauricular_right", "vertex", "shoulder_left",
                 "shoulder_right", "motor", "somatosensory", "temporal", "white_matter"]:
        check(name in text, f"info --json of head.vdb mentions {name}")
except json.JSONDecodeError:
    check(False, f"info --json output is JSON: {info.stdout[:200]!r}")

# The head written into .vdb slab by slab as it is made (slabs of 3 slices, so that the four
# shell-closing passes cross slab boundaries: at 4 mm they relabel about 14,000 voxels) against
# the dense volume written as NIfTI: the same labels and regions voxel for voxel (nibabel reads
# both, the .vdb through `convert`), and OpenVDB's vdb_print counts the streamed file's active
# voxels and their bounding box as the tissue voxels of the dense one.
vp("phantom", "head", "--res", "4", "-o", "dense.nii.gz")
vp("phantom", "head", "--res", "4", "-o", "slabs.vdb", env={"VP_PHANTOM_SLAB": "3"})
vp("convert", "slabs.vdb", "slabs.nii.gz")
for suffix in ["", "_regions"]:
    a = np.asarray(nibabel.load(f"dense{suffix}.nii.gz").dataobj)
    b = np.asarray(nibabel.load(f"slabs{suffix}.nii.gz").dataobj)
    check(a.shape == b.shape and np.array_equal(a, b),
          f"slab-written{suffix or ' labels'} equal the dense ones ({int((a != b).sum()) if a.shape == b.shape else a.shape} differ)")
dense = np.asarray(nibabel.load("dense.nii.gz").dataobj)
if shutil.which("vdb_print"):
    p = subprocess.run(["vdb_print", "-l", "slabs.vdb"], capture_output=True, text=True)
    grid = p.stdout.split("Name: labels", 1)[-1].split("Name:", 1)[0]
    line = [x for x in grid.splitlines() if "Number of active voxels" in x]
    count = int(line[0].split(":")[1].replace(",", "")) if line else -1
    check(count == np.count_nonzero(dense), f"vdb_print: {count} active voxels, {np.count_nonzero(dense)} tissue voxels")
    nz = np.argwhere(dense)
    want = f"[{', '.join(map(str, nz.min(0)))}] -> [{', '.join(map(str, nz.max(0)))}]"
    check(want in grid, f"vdb_print's bounding box of active voxels is {want}")

# Bad arguments: one line, non-zero exit, nothing written.
# --res outside the bound every command shares (cli/vp_opts.c: 0.05..50 mm)
fails_cleanly(["phantom", "head", "--res", "0", "-o", "bad.vdb"], ["bad.vdb"], "--res 0 mm is outside 0.05..50 mm")
fails_cleanly(["phantom", "head", "--res", "-2", "-o", "bad.vdb"], ["bad.vdb"], "outside 0.05..50 mm")
fails_cleanly(["phantom", "head", "--res", "1e30", "-o", "bad.vdb"], ["bad.vdb"], "outside 0.05..50 mm")
fails_cleanly(["phantom", "head", "--res", "0.005", "-o", "bad.vdb"], ["bad.vdb"], "outside 0.05..50 mm")
# the finest --res into .vdb (streamed): refused before any work for the memory its level sets
# would need (about 140 GB at 0.05 mm), not killed by the system hours later
fails_cleanly(["phantom", "head", "--res", "0.05", "-o", "big.vdb"], ["big.vdb"], "use a coarser --res")
fails_cleanly(["phantom", "head", "--res", "abc", "-o", "bad.vdb"], ["bad.vdb"])
# in range, but a 0.05 mm head does not fit this machine's memory
fails_cleanly(["phantom", "head", "--res", "0.05", "-o", "bad.vdb"], ["bad.vdb"], "memory")
fails_cleanly(["phantom", "sphere", "--radii", "90,85,95", "--sigma", "1,1,1", "-o", "bad.vdb"], ["bad.vdb"])
fails_cleanly(["phantom", "sphere", "--radii", "85,90", "--sigma", "1,1,1", "-o", "bad.vdb"], ["bad.vdb"])
fails_cleanly(["phantom", "sphere", "--names", "a,b", "-o", "bad.vdb"], ["bad.vdb"])
fails_cleanly(["phantom", "cube", "-o", "bad.vdb"], ["bad.vdb"])
fails_cleanly(["phantom", "head", "--res", "4", "-o", "bad.xyz"], ["bad.xyz"])
fails_cleanly(["phantom", "head", "--res", "4"], [])
done()
