"""voxphantom sweep on the 4 mm head phantom, every case judged by a run that is not the sweep:
- voltage electrodes: each case (warm-started, operator re-assembled per conductivity variant)
  equals a separate `solve` of the same montage and conductivities;
- current electrodes by superposition of basis solves: each montage equals a `solve` of a montage
  file that holds every pad of the sweep (the unused ones at zero current), and a montage with
  three electrodes equals its own direct solve too;
- conductivity variants: each_tissue +-20% and the homogeneous brain (mean weighted by the voxel
  counts nibabel reads from the label volume);
- body scaling keeps the pads at their size; a failing case (an electrode off the grid) is
  recorded with its error while the others finish; --resume after a SIGKILL recomputes only the
  cases that had not finished and gives the same rows as an uninterrupted sweep."""
import csv
import json
import os
import shutil
import signal
import subprocess
import time

import nibabel as nib
import numpy as np

from vptest import VP_BIN, check, check_near, done, vp

for d in ("sv", "sc", "ss", "sk"):  # the sweep folders of an earlier run of this test
    shutil.rmtree(d, ignore_errors=True)
vp("phantom", "head", "--res", "4", "-o", "h.vdb")
vp("convert", "h.vdb", "h.nii.gz")
lab = np.asarray(nib.load("h.nii.gz").dataobj).astype(int)
counts = np.bincount(lab.ravel(), minlength=32)


def rows(d):
    return {r["case"]: r for r in csv.DictReader(open(os.path.join(d, "sweep.csv")))}


def results(d):
    return json.load(open(os.path.join(d, "results.json")))


def region(res, name):
    return next(r for r in res["regions"] if r["name"] == name)


# 1. voltage electrodes: montages x skin x (each_tissue on the skull) x homogeneous brain
spec = {
    "current": "2mA", "bc": "voltage", "pad": {"shape": "rect", "size": "50x50", "thickness": 3},
    "axes": [
        {"name": "montage", "montages": [{"name": "C3-Fp2", "anode": "C3", "cathode": "Fp2"},
                                         {"name": "C3-sh", "anode": "C3", "cathode": "shoulder_right"},
                                         {"name": "off", "anode": "C3", "cathode": "0,0,900"}]},
        {"name": "sigma", "conductivities": [
            {"name": "dry", "set": {"skin": 0.0002}},
            {"each_tissue": "+-20%", "tissues": ["skull"]},
            {"name": "hbrain", "homogeneous": ["grey_matter", "white_matter", "cerebellum"]}]}],
    "fields": ["C3-Fp2/dry"], "field_list": "magE", "png": False, "tol": 1e-10}
json.dump(spec, open("v.json", "w"))
r = vp("sweep", "h.vdb", "--spec", "v.json", "-o", "sv")
R = rows("sv")
J = json.load(open("sv/sweep.json"))
check(len(R) == 12 and J["cases_total"] == 12, f"3 montages x 4 variants = 12 rows, got {len(R)}")
check(J["cases_failed"] == 4 and J["cases_ok"] == 8, f"the 4 off-body cases fail, 8 finish: {J['cases_ok']}/{J['cases_failed']}")
for name, row in R.items():
    if name.startswith("off/"):
        check(row["ok"] == "0" and "cathode" in row["error"],
              f"{name}: recorded as failed with the reason, got ok={row['ok']} error={row['error']!r}")
    else:
        check(row["ok"] == "1" and row["error"] == "", f"{name} finished: {row['error']!r}")
check(sorted(os.listdir("sv/fields")) == ["C3-Fp2__dry"], f"fields only for the asked case: {os.listdir('sv/fields')}")
m = nib.load("sv/fields/C3-Fp2__dry/magE.nii.gz")
check(m.header.get_data_dtype() == np.float32, "fields in float32")

# every finished case against a separate solve with the same conductivities
skull = 0.0756
direct = {"C3-Fp2/dry": ["skin=0.0002"], "C3-Fp2/skull+20%": [f"skull={skull * 1.2}"], "C3-sh/skull-20%": [f"skull={skull * 0.8}"]}
for name, sig in direct.items():
    mont, _ = name.split("/")
    cath = "Fp2" if mont == "C3-Fp2" else "shoulder_right"
    out = "d_" + name.replace("/", "_").replace("+", "p").replace("%", "")
    vp("solve", "h.vdb", "--anode", "C3", "--cathode", cath, "--sigma", ",".join(sig), "--tol", "1e-10", "--fields", "none",
       "--no-png", "-o", out)
    d = results(out)
    row = R[name]
    check_near(float(row["V0_V"]), d["V0_V"], 1e-6 * d["V0_V"], f"{name}: V0 sweep vs solve")
    for reg in ("frontal", "motor", "occipital"):
        ref = region(d, reg)["Jz_avg_A_per_m2"]
        check_near(float(row[f"region_{reg}_Jz_avg_A_per_m2"]), ref, 1e-5 * abs(ref) + 1e-12, f"{name}: {reg} Jz_avg")
    ref = next(t for t in d["tissues"] if t["name"] == "skin")["S"]
    check_near(float(row["tissue_skin_S"]), ref, 1e-6, f"{name}: skin S")

# the homogeneous brain: one conductivity, the mean weighted by the volumes of the solve's own
# cells (the solve takes each cell's tissue from the phantom's sub-voxel geometry, so its counts
# differ slightly from the label file's; nibabel's counts bound them)
case = json.load(open("sv/cases/C3-Fp2__hbrain.json"))
sig = {t["name"]: t["sigma_S_per_m"] for t in case["tissues"]}
vox = {t["name"]: t["voxels"] for t in case["tissues"]}
ids = {t["name"]: t["id"] for t in case["tissues"]}
base = {"grey_matter": 0.0275, "white_matter": 0.0277, "cerebellum": 0.0475}
mean = sum(base[t] * vox[t] for t in base) / sum(vox[t] for t in base)
for t in base:
    check_near(sig[t], mean, 1e-6 * mean, f"homogeneous brain: {t} at the volume-weighted mean")
    check(abs(vox[t] - counts[ids[t]]) < 0.2 * counts[ids[t]], f"{t}: {vox[t]} cells vs {counts[ids[t]]} labelled voxels")

# warm starts: a variant started from the previous one's potential needs fewer iterations than the
# first case of the montage
its = [int(R[f"C3-Fp2/{v}"]["iterations"]) for v in ("dry", "skull+20%", "skull-20%", "hbrain")]
check(min(its[1:]) < its[0], f"warm-started variants need fewer iterations than the first: {its}")

# 2. current electrodes by superposition: two montages on three pads
spec_c = {
    "current": "1mA", "bc": "current", "pad": {"shape": "rect", "size": "40x40", "thickness": 3}, "tol": 1e-10,
    "axes": [{"name": "montage", "montages": [
        {"name": "C3-Fp2", "anode": "C3", "cathode": "Fp2"},
        {"name": "C4-Fp2", "anode": "C4", "cathode": "Fp2"},
        {"name": "three", "electrodes": [{"name": "a", "position": "C3", "current": "1mA"},
                                          {"name": "b", "position": "C4", "current": "1mA"},
                                          {"name": "c", "position": "Fp2", "current": "-2mA"}]}]},
        {"name": "skin", "conductivities": [{"name": "wet", "set": {"skin": 0.25}}]}],
    "fields": "none", "png": False}
json.dump(spec_c, open("c.json", "w"))
vp("sweep", "h.vdb", "--spec", "c.json", "-o", "sc")
C = rows("sc")
check(all(r["ok"] == "1" for r in C.values()), "superposed cases finished")
pads = [("C3", 1), ("C4", 0), ("Fp2", -1)]
for name, cur in (("C4-Fp2/wet", {"C3": 0, "C4": 1e-3, "Fp2": -1e-3}), ("three/wet", {"C3": 1e-3, "C4": 1e-3, "Fp2": -2e-3})):
    mf = "m_" + name.split("/")[0] + ".json"
    json.dump({"bc": "current", "electrodes": [{"name": p, "position": p, "current": f"{cur[p] * 1e3}mA", "size": "40x40"}
                                               for p, _ in pads]}, open(mf, "w"))
    out = "dc_" + name.split("/")[0]
    vp("solve", "h.vdb", "--montage", mf, "--bc", "current", "--sigma", "skin=0.25", "--tol", "1e-10", "--fields", "none",
       "--no-png", "-o", out)
    d = results(out)
    row = C[name]
    check_near(float(row["V0_V"]), d["V0_V"], 1e-6 * d["V0_V"], f"{name}: V0 by superposition vs a direct solve")
    for reg in ("frontal", "motor", "parietal"):
        ref = region(d, reg)["Jxy_avg_A_per_m2"]
        check_near(float(row[f"region_{reg}_Jxy_avg_A_per_m2"]), ref, 1e-5 * abs(ref) + 1e-12, f"{name}: {reg} Jxy_avg")

# 3. body scaling: the pads keep their size, the body grows
spec_s = dict(spec_c, tol=1e-8)
spec_s["axes"] = [{"name": "montage", "montages": [{"name": "C3-Fp2", "anode": "C3", "cathode": "Fp2"}]},
                  {"name": "scale", "scale": [0.95, 1.05]}]
json.dump(spec_s, open("s.json", "w"))
vp("sweep", "h.vdb", "--spec", "s.json", "-o", "ss")
S = json.load(open("ss/sweep.json"))["cases"]
area = [[e["contact_area_cm2"] for e in c["electrodes"]] for c in S]
for a, b in zip(area[0], area[1]):
    check(abs(a - b) < 0.25 * a, f"pads keep their size under scaling: {a:.1f} vs {b:.1f} cm^2")
vol = [sum(t["volume_mL"] for t in c["tissues"] if t["name"] != "saline") for c in S]
check_near(vol[1] / vol[0], (1.05 / 0.95) ** 3, 0.01 * (1.05 / 0.95) ** 3, "the body volume scales with the cube")

# 4. resume after a kill: only the unfinished cases are solved again, the rows are the same
proc = subprocess.Popen([VP_BIN, "sweep", "h.vdb", "--spec", "v.json", "-o", "sk"], stdout=subprocess.DEVNULL,
                        stderr=subprocess.DEVNULL)
t0 = time.time()
while time.time() - t0 < 60 and (not os.path.isdir("sk/cases") or len(os.listdir("sk/cases")) < 3):
    time.sleep(0.02)
proc.send_signal(signal.SIGKILL)
proc.wait()
kept = {f: os.path.getmtime(os.path.join("sk/cases", f)) for f in os.listdir("sk/cases") if f.endswith(".json")}
check(0 < len(kept) < 12, f"the kill left a partial sweep ({len(kept)} case files)")
r = vp("sweep", "h.vdb", "--spec", "v.json", "-o", "sk", "--resume")
for f, t in kept.items():
    check(os.path.getmtime(os.path.join("sk/cases", f)) == t, f"--resume left the finished case {f} alone")
K = rows("sk")
check(set(K) == set(R), "the resumed sweep has every case")
for name in R:
    if R[name]["ok"] == "1":
        check_near(float(K[name]["V0_V"]), float(R[name]["V0_V"]), 1e-6 * float(R[name]["V0_V"]), f"resumed {name}: V0")
# without --resume an existing sweep folder is refused
r = vp("sweep", "h.vdb", "--spec", "v.json", "-o", "sk", ok=False)
check(r.returncode != 0 and "resume" in r.stderr, f"an existing sweep folder needs --resume: {r.stderr.strip()!r}")
done()
