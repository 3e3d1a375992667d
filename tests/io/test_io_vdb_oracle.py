"""Label values in .vdb files read by an independent reader: vdb_labels_dump (built on the OpenVDB
library alone, tests/io/vdb_labels_dump_bridge.cpp) gives every voxel of the "labels" (and
"regions") grid, and each is compared, at the same RAS position, with the voxel that nibabel
reads from a NIfTI / Analyze file:
1. a NIfTI written by nibabel (mirrored x and z axes, anisotropic spacing, random ids), converted
   by voxphantom to .vdb: the .vdb must hold the nibabel array, voxel by voxel;
2. the built-in head (tissues and regions) written as .vdb and as .nii by voxphantom;
3. Colin27's Analyze atlas (../shared/data), converted to .vdb.
Background (0) voxels must be inactive and every labelled voxel active."""
import gzip
import json
import os
import subprocess
import sys

import nibabel as nib
import numpy as np

import iotest_data as D
from vptest import VP_DATA, VP_SRC, check, done, vp

DUMP = sys.argv[1]


def vdb_volume(path, prefix):
    """(labels, regions or None, 4x4 index-to-RAS affine, header) from vdb_labels_dump."""
    r = subprocess.run([DUMP, path, prefix], capture_output=True, text=True)
    check(r.returncode == 0, f"vdb_labels_dump {path}: {r.stderr}")
    h = json.load(open(prefix + ".json"))
    lo, hi = np.array(h["box_min"]), np.array(h["box_max"])
    shape = tuple(hi - lo + 1)
    def load(name):
        a = np.fromfile(f"{prefix}.{name}.i32", dtype="<i4")
        return a.reshape(shape[::-1]).transpose(2, 1, 0)  # x fastest in the file -> [i, j, k]
    aff = np.eye(4)
    aff[:3, :3] = np.array(h["axes_world"]).T
    aff[:3, 3] = np.array(h["index0_world"]) + aff[:3, :3] @ lo  # affine of box index 0
    return load("labels"), load("regions") if h["regions"] else None, aff, h


def compare(what, nii_data, nii_affine, vdb_data, vdb_affine):
    """Every NIfTI voxel against the .vdb voxel at the same RAS position (both grids whole)."""
    check(nii_data.size == vdb_data.size, f"{what}: {nii_data.size} NIfTI voxels, {vdb_data.size} in the .vdb box")
    ijk = np.indices(nii_data.shape).reshape(3, -1)
    world = nii_affine[:3, :3] @ ijk + nii_affine[:3, 3:4]
    v = np.linalg.solve(vdb_affine[:3, :3], world - vdb_affine[:3, 3:4])
    vi = np.rint(v).astype(int)
    check(np.abs(v - vi).max() < 1e-4, f"{what}: voxel centres of the two grids differ by "
                                       f"{np.abs(v - vi).max():.3g} voxels")
    inside = ((vi >= 0) & (vi < np.array(vdb_data.shape)[:, None])).all(axis=0)
    check(inside.all(), f"{what}: {int((~inside).sum())} NIfTI voxels fall outside the .vdb box")
    got = vdb_data[vi[0, inside], vi[1, inside], vi[2, inside]]
    want = np.asarray(nii_data)[tuple(ijk[:, inside])]
    bad = int((got != want).sum())
    check(bad == 0, f"{what}: {bad} of {got.size} voxels differ (first at NIfTI voxel "
                    f"{tuple(ijk[:, inside][:, np.argmax(got != want)]) if bad else None})")
    print(f"{what}: {got.size} voxels compared, {len(np.unique(want))} distinct ids, {bad} differ")


def check_activity(what, data, h):
    check(h["background"] == 0, f"{what}: background {h['background']}")
    check(h["active_voxels"] == int((data != 0).sum()),
          f"{what}: {h['active_voxels']} active voxels, {int((data != 0).sum())} labelled")


# 1. nibabel's NIfTI: x and z stored mirrored, ids scattered at random over the table's ids
rng = np.random.default_rng(26)
ids = np.array([0] + [t[0] for t in D.TISSUES], np.uint16)
lab = ids[rng.integers(0, len(ids), size=(19, 11, 7))]
aff = np.diag([-1.5, 0.75, -2.0, 1.0])
aff[:3, 3] = [40.25, -12.5, 30.0]
nib.save(nib.Nifti1Image(lab, aff), "nib.nii.gz")
D.write_tsv("t.tsv")
vp("convert", "nib.nii.gz", "nib.vdb", "--tissues", "t.tsv")
nl, nr, naff, nh = vdb_volume("nib.vdb", "nib_dump")
ni = nib.load("nib.nii.gz")
compare("nibabel NIfTI -> .vdb", np.asarray(ni.dataobj), ni.affine, nl, naff)
check(nr is None, "no regions grid for a file without regions")
check_activity("nibabel NIfTI -> .vdb", nl, nh)

# 2. the built-in head, tissues and regions, written by voxphantom in both formats
vp("phantom", "head", "--res", "6", "-o", "head.vdb")
vp("convert", "head.vdb", "head.nii.gz")
hl, hr, haff, hh = vdb_volume("head.vdb", "head_dump")
hi = nib.load("head.nii.gz")
compare("head labels", np.asarray(hi.dataobj), hi.affine, hl, haff)
check(hr is not None, "the head has a regions grid")
if hr is not None:
    ri = nib.load("head_regions.nii.gz")
    compare("head regions", np.asarray(ri.dataobj), ri.affine, hr, haff)
    check(len(np.unique(hr)) > 3, f"head regions hold {len(np.unique(hr))} ids")
check(len(np.unique(hl)) > 15, f"head labels hold {len(np.unique(hl))} ids")
check_activity("head", hl, hh)

# 3. Colin27's Analyze atlas (SPM/nibabel orientation: x mirrored)
atlas = os.path.join(VP_DATA, "colin27", "atlas.hdr")
if os.path.exists(atlas):
    vp("convert", atlas, "colin.vdb", "--tissues", os.path.join(VP_SRC, "data", "tissues_colin27.tsv"))
    cl, _, caff, ch = vdb_volume("colin.vdb", "colin_dump")
    # nibabel reads the header (and the affine SPM and nibabel give Analyze files); the voxels of
    # the .img.gz beside it, which nibabel does not look for, come from gzip and numpy
    hdr = nib.load(atlas)
    raw = np.frombuffer(gzip.open(atlas[:-4] + ".img.gz").read(), hdr.get_data_dtype())
    compare("Colin27 atlas -> .vdb", raw.reshape(hdr.shape[:3], order="F"), hdr.affine, cl, caff)
    check_activity("Colin27", cl, ch)
else:
    print(f"note: {atlas} absent; parts 1 and 2 checked")
done()
