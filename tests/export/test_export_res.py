"""`export --res` through the volume's sub-voxel geometry, as `resample` does: a 4-shell sphere
phantom made at 1 mm (its level sets the analytic distances |p| - R) exported as NIfTI at 2.5 mm,
read with nibabel, against the analytic shells at the new voxel centres (a centre takes the shell
it falls in). Through the geometry every label is the analytic one except at centres within
0.01 mm of a sphere (trilinear interpolation of the 1 mm distance field is off by at most
h^2 / (8 R) = 0.002 mm there); the majority vote of the 1 mm voxels (--labels-only) moves the
interfaces by up to half a fine voxel and misses far more. The shells are 6-8 mm thick, at least
two 2.5 mm voxels, so closing them changes nothing. --labels-only without --res is a usage error."""
import json

import nibabel
import numpy as np

from vptest import check, done, fails_cleanly, vp

RADII = (60.0, 66.0, 72.0, 80.0)
vp("phantom", "sphere", "--radii", ",".join(map(str, RADII)), "--sigma", "0.33,1.65,0.01,0.43", "--res", "1",
   "-o", "s1.vdb", "-q")
ids = [t["id"] for t in sorted(json.loads(vp("info", "s1.vdb", "--json").stdout)["tissues"],
                               key=lambda t: ["brain", "csf", "skull", "scalp"].index(t["name"]))]


def exported(extra, out):
    r = vp("export", "s1.vdb", "--to", "nifti", "--res", "2.5", *extra, "-o", out, "-v")
    img = nibabel.load(out)
    lab = np.asarray(img.dataobj).astype(np.int64)
    ijk = np.indices(lab.shape).reshape(3, -1)
    xyz = img.affine[:3, :3] @ ijk + img.affine[:3, 3:4]
    return r.stderr, lab.reshape(-1), np.sqrt((xyz ** 2).sum(axis=0))


def analytic(r):
    want = np.zeros(r.shape, dtype=np.int64)
    for R, tid in zip(reversed(RADII), reversed(ids)):
        want[r <= R] = tid
    return want


log, lab, r = exported([], "geo.nii.gz")
check("labels from the sub-voxel geometry" in log, f"export's log names the geometry path: {log!r}")
check(abs(nibabel.load("geo.nii.gz").header.get_zooms()[0] - 2.5) < 1e-9, "2.5 mm voxels")
want = analytic(r)
near = np.min(np.abs(r[:, None] - np.array(RADII)[None, :]), axis=1)
bad = lab != want
body = int((want > 0).sum())
print(f"through the geometry: {int(bad.sum())} of {body} body voxels differ from the analytic shells, "
      f"all within {near[bad].max() if bad.any() else 0:.4f} mm of an interface")
check(body > 100000, f"{body} body voxels at 2.5 mm")
check(not bad.any() or near[bad].max() < 0.01, "every other label is the analytic shell's")

log, lab, r = exported(["--labels-only"], "vote.nii.gz")
check("majority vote" in log, f"--labels-only takes the majority vote: {log!r}")
vote_bad = int((lab != analytic(r)).sum())
print(f"majority vote: {vote_bad} of {body} body voxels differ from the analytic shells")
check(vote_bad > 10 * max(1, int(bad.sum())), "the majority vote misses far more voxels")

fails_cleanly(["export", "s1.vdb", "--to", "nifti", "--labels-only", "-o", "x.nii.gz"], ["x.nii.gz"],
              must_say="--labels-only needs --res")
done()
