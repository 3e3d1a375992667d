"""`segment-eval` (vp_seg_evaluate, the Dice of the segmentation acceptance tests) against
oracles that are not our code:
- planted overlaps on a 20^3 grid of 2 mm voxels written by nibabel, whose Dice, volumes and
  volume differences follow from the geometry (worked out in the comments);
- the 8 mm head phantom against a copy perturbed with NumPy (shifted one voxel, 5 % of the
  voxels relabelled at random, ids the reference does not have), every tissue and a group
  scored by NumPy from the files as nibabel reads them."""
import json

import numpy as np
import nibabel as nib

from vptest import check, check_near, done, fails_cleanly, vp


def scores(seg, ref, *groups):
    args = ["segment-eval", seg, ref, "--json"]
    for g in groups:
        args += ["--group", g]
    r = vp(*args)
    return {t["name"]: t for t in json.loads(r.stdout)["tissues"]}


def numpy_score(a, b, ids, ml):
    """Dice, volumes (mL) and volume difference (%) of the union of `ids`, as Dice (1945) defines them."""
    x, y = np.isin(a, ids), np.isin(b, ids)
    na, nb, both = int(x.sum()), int(y.sum()), int((x & y).sum())
    return {"dice": 2 * both / (na + nb) if na + nb else 1.0, "volume_ml": na * ml, "reference_volume_ml": nb * ml,
            "volume_difference_pct": 100 * (na - nb) / nb if nb else 0.0}


def compare(got, want, what):
    for k, v in want.items():
        check_near(got[k], v, 1e-9 * max(1.0, abs(v)), f"{what} {k}")


# 1. Planted overlaps, 2 mm voxels (8 mm^3 = 0.008 mL), slabs across y and z (400 voxels per x).
aff = np.diag([2.0, 2.0, 2.0, 1.0])
seg = np.zeros((20, 20, 20), np.uint16)
ref = np.zeros_like(seg)
seg[:10] = 1                    # tissue 1: x < 10 in seg (4000 voxels), x < 8 in ref (3200)
ref[:8] = 1
seg[15:] = 2                    # tissue 2: x >= 15 in seg (2000), x >= 14 and y < 10 in ref (1200)
ref[14:, :10] = 2
seg[10:12, :5] = 3              # tissue 3 only in seg (200), tissue 4 only in ref (200), apart
ref[10:12, 15:] = 4
nib.save(nib.Nifti1Image(seg, aff), "seg.nii")
nib.save(nib.Nifti1Image(ref, aff), "ref.nii")
s = scores("seg.nii", "ref.nii", "both=label_1+label_2")
check(sorted(s) == ["both", "label_1", "label_2", "label_3", "label_4"], f"scored {sorted(s)}")
# tissue 1: overlap 3200, Dice 2 * 3200 / (4000 + 3200) = 8/9; 32 mL against 25.6 mL, +25 %
compare(s["label_1"], {"dice": 8 / 9, "volume_ml": 32.0, "reference_volume_ml": 25.6, "volume_difference_pct": 25.0},
        "planted tissue 1")
# tissue 2: overlap x >= 15, y < 10: 1000, Dice 2000 / 3200 = 0.625; 16 mL against 9.6 mL, +66.7 %
compare(s["label_2"], {"dice": 0.625, "volume_ml": 16.0, "reference_volume_ml": 9.6, "volume_difference_pct": 200 / 3},
        "planted tissue 2")
# disjoint tissues: Dice 0; one with no reference voxels has no relative difference (0 by definition)
compare(s["label_3"], {"dice": 0.0, "volume_ml": 1.6, "reference_volume_ml": 0.0, "volume_difference_pct": 0.0},
        "planted tissue 3")
compare(s["label_4"], {"dice": 0.0, "volume_ml": 0.0, "reference_volume_ml": 1.6, "volume_difference_pct": -100.0},
        "planted tissue 4")
# the group: 6000 against 4400 voxels, overlap 3200 + 1000 (tissue 1 of seg never meets 2 of ref)
compare(s["both"], {"dice": 8400 / 10400, "volume_ml": 48.0, "reference_volume_ml": 35.2,
                    "volume_difference_pct": 1600 / 44}, "planted group")
check(s["both"].get("group") is True and "id" not in s["both"], f"group entry {s['both']}")
check(all(s[n]["id"] == int(n[-1]) for n in s if n != "both"), "tissue ids")
# a volume against itself: every Dice 1
same = scores("seg.nii", "seg.nii")
check(all(t["dice"] == 1.0 and t["volume_difference_pct"] == 0 for t in same.values()), f"self scores {same}")

# 2. The head phantom against a perturbed copy; NumPy scores every tissue from nibabel's reading.
vp("phantom", "head", "--res", "8", "-o", "h.vdb", "-q")
vp("export", "h.vdb", "--to", "nifti", "-o", "h.nii", "-q")
img = nib.load("h.nii")
b = np.asarray(img.dataobj)
rng = np.random.default_rng(26)
a = np.roll(b, 1, axis=0)
flip = rng.random(a.shape) < 0.05
a[flip] = rng.integers(0, 23, int(flip.sum()))  # 21 and 22: ids the reference has no tissue for
nib.save(nib.Nifti1Image(a.astype(np.uint16), img.affine), "p.nii")
ml = float(np.prod(img.header.get_zooms()[:3])) / 1000
names = {"skin": 1, "fat": 2, "muscle": 3}
s = scores("p.nii", "h.nii", "soft=skin+fat+muscle")
ids = sorted((set(np.unique(a)) | set(np.unique(b))) - {0})
check(len(s) == len(ids) + 1, f"{len(s)} scores for {len(ids)} ids and a group")
for t in s.values():
    if t.get("group"):
        compare(t, numpy_score(a, b, list(names.values()), ml), "head group soft")
    else:
        compare(t, numpy_score(a, b, [t["id"]], ml), f"head tissue {t['name']} ({t['id']})")
check(s["skin"]["id"] == 1 and s["muscle"]["id"] == 3, "names from the reference's table")
check(0.3 < s["skin"]["dice"] < 0.95, f"a one-voxel shift of 8 mm skin cannot score {s['skin']['dice']}")

# 3. What it refuses: grids that differ, a group of an unknown tissue.
nib.save(nib.Nifti1Image(seg[:19], aff), "short.nii")
fails_cleanly(["segment-eval", "short.nii", "ref.nii", "-q"], [], must_say="grids differ")
fails_cleanly(["segment-eval", "seg.nii", "ref.nii", "-q", "--group", "x=label_1+nerve"], [], must_say="nerve")
done()
