"""Regions for the region metrics: without a regions layer, solve reports grey matter, white matter
and the whole brain (voxel counts as nibabel counts the tissue ids); a region map on another grid
(the 2 mm phantom's lobes on the 3 mm phantom) is resampled by nearest neighbour (counts as numpy
resamples it), whatever its voxel order (an LPS copy gives the same), with its names from an
ITK-SNAP label file, a TSV or the file itself. Bad input: a region map turned against the labels
(another orientation), one whose data lie in another orientation than its header says (regions
outside the body), region ids missing from the table, a table without a map, a missing file: one
error line naming the file, no output folder."""
import csv
import os
import shutil

import nibabel as nib
import numpy as np

from vptest import check, done, fails_cleanly, vp

for old in ("s_bad",):
    if os.path.isdir(old):
        shutil.rmtree(old)
vp("phantom", "head", "--res", "3", "-o", "h3.nii.gz")
vp("phantom", "head", "--res", "2", "-o", "h2.nii.gz")  # also h2_regions.nii.gz and h2_regions.label.txt
vp("convert", "h3.nii.gz", "h3.mha")  # labels without a regions layer (nor landmarks: --landmarks auto)
lab = nib.load("h3.nii.gz")
ids = np.asarray(lab.dataobj)
# the phantom's ids (data/tissues_table51.tsv): grey 10, white 11, cerebellum 12
SOLVE = ["--landmarks", "auto", "--anode", "C3", "--cathode", "Fp2", "--no-png", "--tol", "1e-6"]


def regions_of(folder):
    return {r["region"]: int(r["voxels"]) for r in csv.DictReader(open(f"{folder}/regions.csv"))}


vp("solve", "h3.mha", *SOLVE, "-o", "s_default")
want = {"grey_matter": int((ids == 10).sum()), "white_matter": int((ids == 11).sum()),
        "brain": int(np.isin(ids, [10, 11, 12]).sum())}
check(regions_of("s_default") == want, f"default regions {regions_of('s_default')} vs {want}")

# the 2 mm lobes resampled onto the 3 mm grid, by numpy
reg = nib.load("h2_regions.nii.gz")
rdat = np.asarray(reg.dataobj)
ijk = np.indices(ids.shape).reshape(3, -1).T
xyz = ijk @ lab.affine[:3, :3].T + lab.affine[:3, 3]
q = np.floor((xyz - reg.affine[:3, 3]) / np.diag(reg.affine)[:3] + 0.5).astype(int)
ok = np.all((q >= 0) & (q < rdat.shape), axis=1)
res = np.zeros(len(q), np.uint16)
res[ok] = rdat[q[ok, 0], q[ok, 1], q[ok, 2]]
names = {}
for line in open("h2_regions.label.txt"):
    if line.startswith("#") or not line.strip():
        continue
    f = line.split()
    if int(f[0]) > 0:
        names[line.split('"')[1]] = int(f[0])
want = {n: int((res == i).sum()) for n, i in names.items()}
vp("solve", "h3.mha", *SOLVE, "--regions", "h2_regions.nii.gz", "--region-table", "h2_regions.label.txt", "-o", "s_itk")
check(regions_of("s_itk") == want, f"resampled regions {regions_of('s_itk')} vs numpy {want}")

# the same map stored LPS (x and y reversed, the affine saying so): the same regions
flip = np.ascontiguousarray(rdat[::-1, ::-1, :])
aff = reg.affine.copy()
aff[0, 0], aff[1, 1] = -aff[0, 0], -aff[1, 1]
aff[0, 3] = reg.affine[0, 3] + (rdat.shape[0] - 1) * reg.affine[0, 0]
aff[1, 3] = reg.affine[1, 3] + (rdat.shape[1] - 1) * reg.affine[1, 1]
nib.save(nib.Nifti1Image(flip, aff), "lps_regions.nii.gz")
open("lobes.tsv", "w").write("id\tname\n" + "".join(f"{i}\t{n}\n" for n, i in names.items()))
vp("solve", "h3.mha", *SOLVE, "--regions", "lps_regions.nii.gz", "--region-table", "lobes.tsv", "-o", "s_lps")
check(regions_of("s_lps") == want, f"LPS regions {regions_of('s_lps')} vs {want}")

# another orientation: the affine turned 30 degrees about z
c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
rot = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
nib.save(nib.Nifti1Image(rdat, rot @ reg.affine), "turned.nii.gz")
fails_cleanly(["solve", "h3.mha", *SOLVE, "--regions", "turned.nii.gz", "--region-table", "lobes.tsv", "-o", "s_bad"],
              ["s_bad"], "another orientation")
# data in another orientation than the header says: the lobes swapped front to back and top to bottom
nib.save(nib.Nifti1Image(np.ascontiguousarray(rdat[:, ::-1, ::-1]), reg.affine), "swapped.nii.gz")
fails_cleanly(["solve", "h3.mha", *SOLVE, "--regions", "swapped.nii.gz", "--region-table", "lobes.tsv", "-o", "s_bad"],
              ["s_bad"], "fall on the brain of the labels (another orientation")
open("short.tsv", "w").write("id\tname\n1\tfrontal\n")
fails_cleanly(["solve", "h3.mha", *SOLVE, "--regions", "h2_regions.nii.gz", "--region-table", "short.tsv", "-o", "s_bad"],
              ["s_bad"], "not in the region table short.tsv")
fails_cleanly(["solve", "h3.mha", *SOLVE, "--region-table", "lobes.tsv", "-o", "s_bad"], ["s_bad"], "--regions")
fails_cleanly(["solve", "h3.mha", *SOLVE, "--regions", "nothere.nii.gz", "-o", "s_bad"], ["s_bad"], "nothere.nii.gz")
open("garbled.tsv", "w").write("id\tname\n1\tfrontal\nx\ty\n")
fails_cleanly(["solve", "h3.mha", *SOLVE, "--regions", "h2_regions.nii.gz", "--region-table", "garbled.tsv", "-o", "s_bad"],
              ["s_bad"], "garbled.tsv:3")
done()
