"""`voxphantom resample` through the sub-voxel geometry: the 1 mm head phantom resampled to 2 mm
against the phantom made at 2 mm (its level sets from the analytic fields), by the solve on both
(V0, region averages of results.json), the shells' topology (`info --topology`), the log line that
says which path ran; --labels-only and an input without a geometry keep the majority vote; a
resolution whose level sets would not fit in memory fails with one line. The resampled grid
(same box, centred) lies half a 2 mm voxel off the phantom's in x and y, so voxels are not
compared here (tests/voxelize/test_resample_geometry.c compares them on the phantom's grid)."""
import json
import shutil

import nibabel
import numpy as np

from vptest import check, done, fails_cleanly, vp

vp("phantom", "head", "--res", "1", "-o", "h1.vdb")
vp("phantom", "head", "--res", "2", "-o", "h2.vdb")
r = vp("resample", "h1.vdb", "--res", "2", "-o", "r2.vdb", "-v", "-v")
check("labels from the sub-voxel geometry" in r.stderr, f"log says the geometry path ran: {r.stderr!r}")
# the shells came with the file's geometry (its "shells" metadata), outermost first
check(all(f"close the {t} shell" in r.stderr for t in ["skin", "fat", "skull", "csf"]) and
      r.stderr.index("skin shell") < r.stderr.index("csf shell"), f"the four shells closed: {r.stderr!r}")
r = vp("resample", "h1.vdb", "--res", "2", "--labels-only", "-o", "l2.vdb", "-v")
check("--labels-only" in r.stderr and "majority vote" in r.stderr, f"log says the vote ran: {r.stderr!r}")


# The output carries the level sets (info --json: level_sets), --labels-only none.
ls = json.loads(vp("info", "r2.vdb", "--json").stdout)["level_sets"]
check(ls is not None and len(ls["fields"]) == 20 and 0 < ls["band_mm"] <= 2, f"r2.vdb's level sets: {ls}")
check(json.loads(vp("info", "l2.vdb", "--json").stdout)["level_sets"] is None, "l2.vdb has no level sets")


def topology(path):
    rows = vp("info", path, "--topology").stdout.splitlines()
    start = next(i for i, line in enumerate(rows) if line.startswith("tissue") and "cavities" in line)
    out = {}
    for line in rows[start + 1:]:
        f = line.split()
        if len(f) == 6:
            out[f[0]] = tuple(int(x) for x in f[2:5])
    return out


# The shells the phantom closes (the geometry carries them) stay closed layers: one component and
# the native cavities (the genus depends on the grid's offset: the skull's is 0 here and 1 on
# both phantoms; on the phantom's own grid it is 1, test_resample_geometry.c).
tr, tn = topology("r2.vdb"), topology("h2.vdb")
for t in ["skin", "fat", "skull", "csf"]:
    check(tr[t][:2] == tn[t][:2], f"{t}: components, cavities {tr[t][:2]} as the native 2 mm {tn[t][:2]}")


def solve(path, out):
    vp("solve", path, "--anode", "C3", "--cathode", "Fp2", "--fields", "none", "-o", out)
    with open(f"{out}/results.json") as f:
        return json.load(f)


n, g, lab = solve("h2.vdb", "s_h2"), solve("r2.vdb", "s_r2"), solve("l2.vdb", "s_l2")
dv = g["V0_V"] / n["V0_V"] - 1
print(f"V0: native 2 mm {n['V0_V']:.4f} V, resampled {g['V0_V']:.4f} V ({100 * dv:+.2f}%), "
      f"labels only {lab['V0_V']:.4f} V ({100 * (lab['V0_V'] / n['V0_V'] - 1):+.2f}%)")
# Measured +0.22% here and +1.67% on the phantom's own grid, where the resampled level sets with
# the native labels give -0.05%: the rest is the pads, grown from the labels, of which a hundred
# skin voxels flip. Without the geometry the faces come from the labels: -17%.
check(abs(dv) <= 0.025, f"V0 within 2.5% of the native 2 mm phantom's ({100 * dv:+.2f}%)")
check(lab["V0_V"] < 0.9 * n["V0_V"], "labels only: V0 more than 10% low (faces from the labels)")
worst, worst_lab = 0, 0
for rn, rg, rl in zip(n["regions"], g["regions"], lab["regions"]):
    check(rn["name"] == rg["name"] == rl["name"], "regions in the same order")
    for k in ("Jz_avg_A_per_m2", "Jxy_avg_A_per_m2", "E_mean_V_per_m", "J_mean_A_per_m2"):
        d, dl = rg[k] / rn[k] - 1, rl[k] / rn[k] - 1
        print(f"  {rn['name']:<14} {k:<18} {100 * d:+6.2f}%  (labels only {100 * dl:+6.2f}%)")
        worst, worst_lab = max(worst, abs(d)), max(worst_lab, abs(dl))
# Measured at most 6.5% (occipital Jxy; 4.5% on the phantom's grid), within the 2 mm
# discretisation's own spread (native 1 mm against native 2 mm: up to 7.3%, occipital E);
# labels only: 11-32%.
check(worst <= 0.08, f"region averages within 8% of the native 2 mm phantom's ({100 * worst:.2f}%)")
check(worst_lab > 0.1, f"labels only: region averages more than 10% off ({100 * worst_lab:.2f}%)")

# A sweep's resolution axis on the file resamples it the same way (labels only would give 13.04 V).
with open("spec.json", "w") as f:
    json.dump({"axes": [{"name": "montage", "montages": [{"name": "m", "anode": "C3", "cathode": "Fp2"}]},
                        {"name": "resolution", "resolution_mm": [2]}]}, f)
shutil.rmtree("sw", ignore_errors=True)  # a rerun's: the sweep refuses a folder that holds one
vp("sweep", "h1.vdb", "--spec", "spec.json", "-o", "sw")
with open("sw/sweep.json") as f:
    sv = json.load(f)["cases"][0]
check(abs(sv["V0_V"] / g["V0_V"] - 1) <= 1e-4, f"sweep at 2 mm (its own solver path, within 1e-4): V0 {sv['V0_V']} as resample + solve {g['V0_V']}")

# Without a geometry (NIfTI carries none) the vote runs, exactly as --labels-only on the .vdb.
vp("convert", "h2.vdb", "h2.nii.gz")
r = vp("resample", "h2.nii.gz", "--res", "4", "-o", "a4.nii.gz", "-v")
check("no sub-voxel geometry" in r.stderr, f"log says the input has no geometry: {r.stderr!r}")
vp("resample", "h2.vdb", "--res", "4", "--labels-only", "-o", "b4.nii.gz")
vp("resample", "h2.vdb", "--res", "4", "-o", "c4.nii.gz")
a, b, c = (np.asarray(nibabel.load(f).dataobj) for f in ("a4.nii.gz", "b4.nii.gz", "c4.nii.gz"))
check(np.array_equal(a, b), "no geometry: the same labels as --labels-only")
check(a.shape == c.shape and not np.array_equal(a, c), "the geometry path gives other labels")

# Level sets that would not fit in memory: one line, nothing written (about 33 GB at 0.27 mm from
# 4 mm, refused before the labels are allocated).
vp("phantom", "head", "--res", "4", "-o", "h4.vdb")
fails_cleanly(["resample", "h4.vdb", "--res", "0.27", "-o", "big.vdb"], ["big.vdb"], must_say="--labels-only")
done()
