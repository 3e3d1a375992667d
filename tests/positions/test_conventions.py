"""Label conventions of other tools and caps: the shipped tables --tissues charm and --tissues roast
give SimNIBS' and ROAST's tissue ids their names and those tools' default conductivities (the
numbers of simnibs/simulation/cond.py and ROAST's README); a SimNIBS-charm-labelled head (the
phantom relabelled by numpy) solves with --tissues charm --landmarks auto and reports grey matter.
Caps: the shipped 10-10 cap placed on the phantom by the affine fit lands within 5 mm of the arcs'
positions; a cap sharing too few names, or one off the skin of a volume without landmarks, fails
with one line and no output."""
import csv
import json
import math
import os
import shutil

import nibabel as nib
import numpy as np

from vptest import check, check_near, done, fails_cleanly, vp

if os.path.isdir("s_bad"):
    shutil.rmtree("s_bad")
SIMNIBS = {1: ("white_matter", 0.126), 2: ("grey_matter", 0.275), 3: ("csf", 1.654), 4: ("bone", 0.010),
           5: ("skin", 0.465), 6: ("eye", 0.5), 7: ("compact_bone", 0.008), 8: ("spongy_bone", 0.025),
           9: ("blood", 0.6), 10: ("muscle", 0.16)}
ROAST = {1: ("white_matter", 0.126), 2: ("grey_matter", 0.276), 3: ("csf", 1.65), 4: ("bone", 0.01),
         5: ("skin", 0.465), 6: ("air", 0.0)}
for conv, table in (("charm", SIMNIBS), ("roast", ROAST)):
    a = np.zeros((12, 12, 12), np.uint8)
    for i in table:
        a[i, :, :] = i
    nib.save(nib.Nifti1Image(a, np.eye(4)), f"{conv}.nii")
    info = json.loads(vp("info", f"{conv}.nii", "--tissues", conv, "--json").stdout)
    got = {t["id"]: (t["name"], t["conductivity_S_per_m"]) for t in info["tissues"]}
    for i, (name, sigma) in table.items():
        check(got.get(i, ("", -1))[0] == name, f"{conv} id {i}: {got.get(i)} vs {name}")
        check_near(got.get(i, ("", -1))[1], sigma, 1e-12, f"{conv} id {i} conductivity")
fails_cleanly(["info", "charm.nii", "--tissues", "nosuchtable"], [], "nosuchtable")

# the phantom as charm labels it: skin, fat and muscle of the scalp -> 5 Scalp, bone -> 7, ...
vp("phantom", "head", "--res", "3", "-o", "h3.nii.gz")
src = nib.load("h3.nii.gz")
ph = np.asarray(src.dataobj)
to_charm = {1: 5, 2: 5, 3: 10, 4: 7, 5: 7, 6: 8, 7: 7, 8: 7, 9: 3, 10: 2, 11: 1, 12: 2, 13: 3, 14: 6, 15: 10,
            16: 0, 17: 10, 18: 10, 19: 9, 20: 9}
ch = np.zeros_like(ph)
for k, c in to_charm.items():
    ch[ph == k] = c
nib.save(nib.Nifti1Image(ch.astype(np.uint8), src.affine), "final_tissues.nii.gz")
vp("solve", "final_tissues.nii.gz", "--tissues", "charm", "--landmarks", "auto", "--anode", "C3", "--cathode", "Fp2",
   "--no-png", "--tol", "1e-6", "-o", "s_charm")
res = json.load(open("s_charm/results.json"))
check(res["grey_matter"]["voxels"] == int((ch == 2).sum()), f"grey matter {res['grey_matter']['voxels']}")
check(res["grey_matter"]["E_p99_V_per_m"] > 0, "grey-matter |E| reported")
regions = {r["name"]: r["voxels"] for r in res["regions"]}
check(regions == {"grey_matter": int((ch == 2).sum()), "white_matter": int((ch == 1).sum()),
                  "brain": int(np.isin(ch, [1, 2]).sum())}, f"default regions {regions}")

# caps on the phantom
vp("landmarks", "positions", "h3.nii.gz", "-o", "arcs.csv")
vp("landmarks", "positions", "h3.nii.gz", "--positions", "caps/EEG10-10.csv", "-o", "cap.csv")


def read(f):
    return {r[4]: [float(v) for v in r[1:4]] for r in csv.reader(l for l in open(f) if not l.startswith("#"))
            if r[0] == "Electrode"}


arcs, cap = read("arcs.csv"), read("cap.csv")
d = {n: math.dist(arcs[n], cap[n]) for n in arcs}
print(f"phantom 3 mm, cap vs arcs: C3 {d['C3']:.1f} mm, mean {np.mean(list(d.values())):.1f}, max {max(d.values()):.1f} mm")
check(len(cap) == 77 and d["C3"] <= 5.0, f"cap C3 {d['C3']:.1f} mm from the arcs' C3")
# the cap's names resolve in solve
open("two.csv", "w").write("Electrode,1,2,3,E1\nElectrode,4,5,6,E2\n")
fails_cleanly(["solve", "h3.nii.gz", "--positions", "two.csv", "--anode", "E1", "--cathode", "E2", "-o", "s_bad"],
              ["s_bad"], "too few to place it")
vp("convert", "h3.nii.gz", "bare.mha")  # no landmarks
fails_cleanly(["solve", "bare.mha", "--positions", "two.csv", "--anode", "E1", "--cathode", "E2", "-o", "s_bad"],
              ["s_bad"], "from the skin")
open("egi.csv", "w").write("".join(f"Fiducial,{x},{y},{z},{n}\n" for n, (x, y, z) in
                                   {"Nz": (0, 86.8, -40), "Iz": (0, -118.6, -23), "LPA": (-86, -20, -48),
                                    "RPA": (86, -20, -48)}.items())
                           + "Electrode,-65.4,-11.6,64.4,E36\nElectrode,29.9,84.9,-7.1,E10\n")
vp("solve", "h3.nii.gz", "--positions", "egi.csv", "--anode", "E36", "--cathode", "E10", "--no-png", "--tol", "1e-6",
   "-o", "s_egi")
el = json.load(open("s_egi/results.json"))
check(os.path.exists("s_egi/results.json"), "a cap with fiducials and its own names solves")
done()
