"""Segmentation of real anatomy: cryosection stacks rendered by `cryosim` from the Colin27 head
labels (../shared/data, 1 mm, 181 x 217 x 181; skipped when absent), once with cryosim's own
palette and texture and once with a second palette (VHP-like colours in which skin and grey matter,
skull and white matter are close; more noise, finer and stronger texture, a stronger illumination
gradient), each classified from 3 annotated slices (at a quarter, half and three quarters of the
head's height) with --keyframes 1, 2 and 5, without and with --register. Scored with NumPy from
the written labels (read by nibabel) against the atlas itself as nibabel reads it, not by our own
evaluator. Targets (issue 29): every slice classified, brain (grey + white matter) >= 0.95, skull
>= 0.90, skin + fat >= 0.95; with --keyframes 5 brain >= 0.93, skull >= 0.85, skin + fat >= 0.90;
on the aligned stacks --register shifts no slice and changes no tissue's Dice by more than 0.005.
Registration: a stack with random shifts of up to 10 px and a slow drift (cryosim --jitter 10
--drift 6) gets every shift back within 1 px (up to the stack's one reference offset) on every
slice with tissue, those whose section is under half the largest (the skull cap below the vertex,
registered by the body's centroid) included; its --json summary lists the shifts applied.
Prints the Dice tables (docs/segmentation.md).

With the argument `methods` (not part of the suite: bench/segment/run.sh runs it) it compares the
interpolations between keyframes instead: --interpolate per-tissue, nested and guided at
--keyframes 2 and 5 on both stacks, without --register, and prints their Dice table. With
`registration` (bench/segment/run.sh too) it prints the registration's counts on jittered stacks
of cryosim's palette (--seed 3 to 10) and the second palette (--seed 5 to 8)."""
import gzip
import json
import os
import shutil
import sys
import time

import nibabel as nib
import numpy as np
from PIL import Image

from vptest import VP_SRC, check, done, need_data, vp

hdr = need_data("colin27/atlas.hdr")
img = need_data("colin27/atlas.img.gz")
tsv = os.path.join(VP_SRC, "data", "tissues_colin27.tsv")

# The atlas on RAS axes as nibabel puts it (the SPM convention, as in tests/io/test_io_colin27.py).
raw = np.frombuffer(gzip.open(img).read(), np.uint8).reshape(181, 217, 181, order="F")
h = nib.load(hdr)
atlas = np.asarray(nib.as_closest_canonical(nib.Spm2AnalyzeImage(raw, h.affine, h.header)).dataobj)
vp("convert", hdr, "colin.vdb", "--tissues", tsv)

GROUPS = {"brain": [2, 3], "skull": [7], "skin+fat": [4, 6]}
TISSUES = {1: "CSF", 2: "grey", 3: "white", 4: "fat", 5: "muscle/skin", 6: "skin", 7: "skull", 9: "connective"}
TARGETS = {1: {"brain": 0.95, "skull": 0.90, "skin+fat": 0.95}, 5: {"brain": 0.93, "skull": 0.85, "skin+fat": 0.90}}


NL = 16  # the atlas's labels are 0..9
check(atlas.max() < NL, f"atlas labels up to {atlas.max()}")
atlas_flat = atlas.ravel().astype(np.int64)


def scores_of(seg):
    """Dice of every group and tissue of GROUPS and TISSUES, from one confusion matrix (NumPy)."""
    check(seg.max() < NL, f"segmentation labels up to {seg.max()}")
    cm = np.bincount(seg.ravel().astype(np.int64) * NL + atlas_flat, minlength=NL * NL).reshape(NL, NL)

    def dice(ids):
        both = cm[np.ix_(ids, ids)].sum()
        return 2.0 * both / (cm[ids, :].sum() + cm[:, ids].sum())
    s = {g: dice(ids) for g, ids in GROUPS.items()}
    s.update({t: dice([i]) for i, t in TISSUES.items()})
    return s


# Training slices: a quarter, half and three quarters up the head (its labelled z range).
zs = np.where(atlas.reshape(-1, atlas.shape[2]).any(0))[0]
picks = [int(zs[0] + (zs[-1] - zs[0]) * f) for f in (0.25, 0.5, 0.75)]
print(f"training slices {picks}")

# cryosim's palette; and a second one, written here as a tissue table (its r g b columns).
palette2 = "palette2.tsv"
with open(tsv) as f, open(palette2, "w") as o:
    colours = {1: (96, 84, 92), 2: (178, 136, 122), 3: (206, 182, 164), 4: (226, 196, 118), 5: (138, 58, 52),
               6: (200, 148, 124), 7: (218, 208, 178), 8: (190, 150, 140), 9: (170, 128, 86)}
    for line in f:
        cols = line.rstrip("\n").split("\t")
        if cols[0].isdigit():
            cols[2:5] = map(str, colours[int(cols[0])])
        o.write("\t".join(cols) + "\n")
STACKS = {
    "cryosim": ["--seed", "7"],
    "palette 2": ["--palette", palette2, "--gel", "30,96,150", "--noise", "12", "--texture", "0.10",
                  "--texture-cell", "2", "--gradient", "0.10", "--seed", "5"],
}
# The classifier as a user would set it for real anatomy: the VHP background removal, small
# islands removed, colour at two scales (the 15 mm context: docs/segmentation.md).
SEGMENT = ["--vhp-background", "--min-area", "3", "--context-mm", "15"]


def segment(sim, k, register, out, *extra):
    train = []
    for z in picks:
        train += ["--train", f"{sim}/slice_{z:04d}.png={sim}/truth_{z:04d}.png"]
    args = ["segment", "--images", f"{sim}/slice_*.png", *train, "--tissues", f"{sim}/tissues.tsv", "--like",
            f"{sim}/truth.vdb", *SEGMENT, "--keyframes", str(k), "--json", "-q", "-o", out]
    r = vp(*args, *(["--register"] if register else []), *extra)
    return json.loads(r.stdout)


def registration(sim, opts):
    """Renders a stack with known shifts (cryosim --jitter 10 --drift 6, opts), registers it with
    --register --json and compares: per slice whether its section is at least half the largest
    (big), smaller but with tissue (small), and how far off its shift is (px, the larger axis),
    up to the stack's one reference offset. Prints the counts."""
    shutil.rmtree(sim, ignore_errors=True)
    vp("cryosim", "colin.vdb", "-o", sim, "--jitter", "10", "--drift", "6", *opts, "-q")
    summary = segment(sim, 1, True, f"{sim}.vdb")
    got = {x["z"]: (x["dx"], x["dy"]) for x in summary["shifts_px"]}
    true = np.loadtxt(f"{sim}/shifts.csv", delimiter=",", skiprows=1, dtype=int)
    check(sorted(got) == list(true[:, 0]), f"{sim}: the shifts of slices {sorted(got)[:3]}...")
    err = np.array([[got[z][0] - dx, got[z][1] - dy] for z, dx, dy in true])
    err -= np.median(err, axis=0).astype(int)  # the stack's reference: one offset for all
    area = np.array([np.count_nonzero(np.array(Image.open(f"{sim}/truth_{z:04d}.png"))) for z in true[:, 0]])
    big = area >= 0.5 * area.max()
    small = ~big & (area > 0)
    off = np.abs(err).max(axis=1)
    name = ("palette 2 " if "--palette" in opts else "") + " ".join(opts[-2:])
    print(f"registration {name}: {np.count_nonzero(off[big] <= 1)} of {np.count_nonzero(big)} slices with "
          f"at least half the largest section within 1 px ({np.count_nonzero(off[big] == 0)} exact); of the smaller "
          f"ones with tissue {np.count_nonzero(off[small] <= 1)} of {np.count_nonzero(small)} "
          f"({np.count_nonzero(off[small] == 0)} exact); moved by up to {np.abs(true[:, 1:]).max()} px", flush=True)
    return big, small, off


def registrations():
    """Registration on jittered stacks of both palettes, other seeds (docs/segmentation.md)."""
    for seed in range(3, 11):
        registration("sim_jitter", ["--seed", str(seed)])
    for seed in range(5, 9):
        registration("sim_jitter", STACKS["palette 2"][:-1] + [str(seed)])


def methods():
    """The interpolations between keyframes side by side (docs/segmentation.md)."""
    rows = []
    for name, opts in STACKS.items():
        sim = "sim_" + name.replace(" ", "")
        shutil.rmtree(sim, ignore_errors=True)
        vp("cryosim", "colin.vdb", "-o", sim, *opts, "-q")
        for k in (2, 5):
            for how in ("per-tissue", "nested", "guided"):
                segment(sim, k, False, "seg.nii", "--interpolate", how)
                seg = np.asarray(nib.load("seg.nii").dataobj)
                s = scores_of(seg)
                rows.append((name, k, how, s))
                print(f"{name:9s} k={k} {how:10s} " + " ".join(f"{g} {v:.3f}" for g, v in s.items()), flush=True)
    print("\n| stack | k | interpolation | " + " | ".join(rows[0][3]) + " |")
    print("|---|---|---|" + "---|" * len(rows[0][3]))
    for name, k, how, sc in rows:
        print(f"| {name} | {k} | {how} | " + " | ".join(f"{v:.3f}" for v in sc.values()) + " |")


if sys.argv[1:] == ["methods"]:
    methods()
    sys.exit(0)
if sys.argv[1:] == ["registration"]:
    registrations()
    sys.exit(0)

table = []
for name, opts in STACKS.items():
    sim = "sim_" + name.replace(" ", "")
    shutil.rmtree(sim, ignore_errors=True)  # a run before
    vp("cryosim", "colin.vdb", "-o", sim, *opts, "-q")
    for k in (1, 2, 5):
        scores = {}
        for register in (False, True):
            t0 = time.time()
            summary = segment(sim, k, register, "seg.nii")
            seg = np.asarray(nib.load("seg.nii").dataobj)
            check(seg.shape == atlas.shape, f"{name} k={k}: shape {seg.shape}")
            s = scores_of(seg)
            scores[register] = s
            moved = [x for x in summary.get("shifts_px", []) if x["dx"] or x["dy"]]
            table.append((name, k, register, s, time.time() - t0))
            print(f"{name:9s} k={k} {'--register' if register else '          '} " +
                  " ".join(f"{g} {v:.3f}" for g, v in s.items()) + f"  ({time.time() - t0:.1f} s)", flush=True)
            if register:
                check(len(summary["shifts_px"]) == summary["segmented"], f"{name} k={k}: one shift per slice")
                check(not moved, f"{name} k={k}: --register moved {len(moved)} slice(s) of an aligned stack")
            for g, want in TARGETS.get(k, {}).items():
                check(s[g] >= want, f"{name} k={k}{' --register' if register else ''}: {g} dice {s[g]:.4f} < {want}")
        for t, v in scores[False].items():
            d = abs(scores[True][t] - v)
            check(d <= 0.005, f"{name} k={k}: --register changed the {t} dice by {d:.4f} (aligned stack)")
    if name != "cryosim":
        continue
    # Known shifts: up to 10 px at random and a slow drift (6 px in x, a 3 px half sine in y).
    big, small, off = registration("sim_jitter", ["--seed", "3"])
    tissue = big | small
    check(np.all(off[tissue] <= 1),
          f"registration: shifts off by more than 1 px on slices {np.nonzero(tissue & (off > 1))[0]}")
    check(np.count_nonzero(big) >= 120, f"only {np.count_nonzero(big)} slices with at least half the largest section")
    check(np.count_nonzero(small) >= 25, f"only {np.count_nonzero(small)} slices with a smaller section")
print("\n| stack | k | register | " + " | ".join(table[0][3]) + " | s |")
print("|---|---|---|" + "---|" * (len(table[0][3]) + 1))
for name, k, register, sc, sec in table:
    print(f"| {name} | {k} | {'yes' if register else 'no'} | " + " | ".join(f"{v:.3f}" for v in sc.values()) +
          f" | {sec:.1f} |")
done()
