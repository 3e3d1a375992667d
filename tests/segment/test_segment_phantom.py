"""Acceptance on the head-neck-shoulders phantom at 1 mm (466 slices; `voxphantom phantom head`):
cryosim sections with noise and a 1 px slice jitter, segmented by the colour classifier trained on
the fewest annotated slices that show every tissue of at least 1 mL, scored with NumPy from the
written labels (read by nibabel), not by our own evaluator.

  whole      the whole phantom, 5 slices (no 3 axial slices show every tissue): Dice >= 0.95 for
             skin+fat, muscle, bone and brain (grey+white), >= 0.85 for every tissue of at least
             1 mL, scored against what each photograph shows (truth_NNNN.png, read by PIL);
  slab       the head slab (the top 151 slices), where the issue's 3 slices suffice: the same;
  keyframes  the whole phantom, every 5th slice segmented, --register: Dice >= 0.98 for brain,
             skull and the whole body, >= 0.97 for skin+fat and bone, scored against the anatomy
             (the phantom as nibabel reads it); the registration undoes cryosim's jitter
             (shifts.csv) exactly on at least 80% of the segmented slices and takes out at least
             three quarters of the misalignment.
The bounds are the current figures less a margin (docs/segmentation.md lists the figures)."""
import csv
import json
import shutil
import sys

import nibabel as nib
import numpy as np
from PIL import Image

from vptest import check, done, vp

mode = sys.argv[1] if len(sys.argv) > 1 else "whole"
vp("phantom", "head", "--res", "1", "-o", "head.nii.gz", "-q")
head = np.asarray(nib.load("head.nii.gz").dataobj)
nz = head.shape[2]
k0 = nz - 1 - 150 if mode == "slab" else 0
shutil.rmtree("sim", ignore_errors=True)  # a run before
vp("cryosim", "head.nii.gz", "-o", "sim", "--noise", "6", "--jitter", "1", "--seed", "7", "--slices", f"{k0}:{nz - 1}",
   "-q")
names = {}
for row in csv.reader(open("sim/tissues.tsv"), delimiter="\t"):
    if row and row[0].isdigit():
        names[row[1]] = int(row[0])
n = nz - k0
shown = np.stack([np.array(Image.open(f"sim/truth_{k:04d}.png")).T for k in range(n)], axis=2)
anatomy = head[:, :, k0:]
NT = 64
ML = 1e-3  # mL per 1 mm voxel


def counts(t):
    return np.stack([np.bincount(t[:, :, k].ravel(), minlength=NT)[:NT] for k in range(t.shape[2])])


def pick3(cnt):
    """The 3 slices an annotator would choose: those that together show the most tissues of at least
    1 mL with at least 100 pixels, then the most of each up to 400 pixels (all triples; ties: the
    first)."""
    big = [v for v in range(1, NT) if cnt[:, v].sum() * ML >= 1.0]
    C = cnt[:, big]
    best, out = -1, (0, 1, 2)
    for a in range(len(C)):
        for b in range(a + 1, len(C) - 1):
            s = C[a] + C[b] + C[b + 1:]
            score = ((s >= 100) * 1000000 + np.minimum(s, 400)).sum(axis=1)
            i = int(np.argmax(score))
            if score[i] > best:
                best, out = score[i], (a, b, b + 1 + i)
    return list(out)


def pick_cover(cnt, most=16):
    """The 3 of pick3, then one at a time the slice that brings the most tissues of at least 1 mL still
    under 100 annotated pixels up to 100 (ties: the most pixels of them), until none is left."""
    out = pick3(cnt)
    have = cnt[out].sum(axis=0)
    big = cnt.sum(axis=0) * ML >= 1.0
    big[0] = False
    while len(out) < most:
        need = big & (have < 100)
        score = (((have + cnt) >= 100) * 1000000 + cnt)[:, need].sum(axis=1)
        k = int(np.argmax(score))
        if score[k] <= 0:
            break
        out.append(k)
        have = have + cnt[k]
    return out


truth = anatomy if mode == "keyframes" else shown
picks = pick_cover(counts(truth))
print(f"training slices ({len(picks)}): {picks}")
if mode == "slab":
    check(len(picks) == 3, "3 annotated slices suffice on the head slab")
train = []
for k in picks:
    train += ["--train", f"sim/slice_{k:04d}.png=sim/truth_{k:04d}.png"]
reg = ["--register", "--keyframes", "5"] if mode == "keyframes" else []
r = vp("segment", "--images", "sim/slice_*.png", *train, "--tissues", "sim/tissues.tsv", "--like", "sim/truth.vdb",
       "--vhp-background", "--min-area", "3", *reg, "--json", "-q", "-o", "seg.nii.gz")
seg = np.asarray(nib.load("seg.nii.gz").dataobj)
check(seg.shape == truth.shape, f"shape {seg.shape} vs {truth.shape}")
GROUPS = {"skin_fat": ["skin", "fat"], "muscle": ["muscle"], "bone": ["skull", "jaw", "spine", "scapula", "humerus"],
          "brain": ["grey_matter", "white_matter"], "skull": ["skull"],
          "body": [t for t in names if t != "saline"]}


def dice(ids):
    x, y = np.isin(seg, ids), np.isin(truth, ids)
    return 2.0 * np.count_nonzero(x & y) / max(1, np.count_nonzero(x) + np.count_nonzero(y))


scores = {g: dice([names[t] for t in ts if t in names]) for g, ts in GROUPS.items()}
for t, i in names.items():
    vol = np.count_nonzero(truth == i) * ML
    if vol > 0:
        d = dice([i])
        print(f"  {t:14s} dice {d:.4f}  volume {np.count_nonzero(seg == i) * ML:9.2f} mL (truth {vol:9.2f})")
        if mode != "keyframes" and vol >= 1.0:
            check(d >= 0.85, f"{t} dice {d:.4f} < 0.85")
for g, d in scores.items():
    print(f"  {g:14s} dice {d:.4f}")
if mode == "keyframes":
    for g, want in {"brain": 0.98, "skull": 0.98, "body": 0.98, "skin_fat": 0.97, "bone": 0.97}.items():
        check(scores[g] >= want, f"keyframes {g} dice {scores[g]:.4f} < {want}")
    # the shifts --register applied undo cryosim's jitter: aligned(x) = frame(x + d)
    jit = {int(z): (int(dx), int(dy)) for z, dx, dy in np.loadtxt("sim/shifts.csv", delimiter=",", skiprows=1)}
    got = json.loads(r.stdout)["shifts_px"]
    good = sum((s["dx"], s["dy"]) == jit[s["z"]] for s in got)
    before = sum(abs(jit[s["z"]][0]) + abs(jit[s["z"]][1]) for s in got)
    after = sum(abs(jit[s["z"]][0] - s["dx"]) + abs(jit[s["z"]][1] - s["dy"]) for s in got)
    print(f"registration: {good} of {len(got)} segmented slices got the true shift; misalignment {before} px "
          f"before, {after} px after (L1 sums)")
    check(good >= 0.8 * len(got), "the true shift on at least 80% of the slices")
    check(4 * after <= before, "at least three quarters of the misalignment taken out")
else:
    for g in ("skin_fat", "muscle", "bone", "brain"):
        check(scores[g] >= 0.95, f"{g} dice {scores[g]:.4f} < 0.95")
done()
