"""The real Colin27 head (../shared/data/colin27, MNI space; skipped when absent), as a new user
meets it: labels converted with the shipped table (--tissues colin27), landmarks found on the skin
(--method geometry) within 10 mm of their published MNI positions projected onto the skin (the
fiducials of FieldTrip's standard_1020.elc, Oostenveld & Praamstra 2001, placed on this template's
scalp), the MNI method equal to our own numpy projection, C3 of the 10-10 arcs within 10 mm of
its published position projected, the shipped cap placed on the head, and `solve --anode C3
--cathode Fp2` at 2 mA with a grey-matter |E| 99th percentile between 0.1 and 1.5 V/m (the range
modelling studies report for this montage) and the default regions grey matter, white matter and
brain holding exactly the voxels nibabel counts for labels 2, 3 and 2+3+8."""
import csv
import gzip
import json
import math
import os

import nibabel as nib
import numpy as np
from scipy.spatial import cKDTree

from vptest import VP_SRC, check, done, need_data, vp

hdr = need_data("colin27/atlas.hdr")
raw = need_data("colin27/atlas.img.gz")

# FieldTrip template/electrode/standard_1020.elc (commit 5020cab01fe1cbff3ab6df4421f54e45a39adafb)
PUBLISHED = {"Nz": (0.0083, 86.8110, -39.9830), "Iz": (0.0045, -118.5650, -23.0780),
             "LPA": (-86.0761, -19.9897, -47.9860), "RPA": (85.7939, -20.0093, -48.0310),
             "C3": (-65.3581, -11.6317, 64.3580), "Fp2": (29.8723, 84.8959, -7.0800)}
cap = {}
for row in csv.reader(l for l in open(os.path.join(VP_SRC, "data", "caps", "EEG10-10.csv")) if not l.startswith("#")):
    cap.setdefault(row[4], np.array([float(v) for v in row[1:4]]))
for n, p in PUBLISHED.items():
    check(np.allclose(cap[n], p), f"shipped cap {n} {cap[n]} is the published {p}")

# the skin as voxel faces between body and outside, from nibabel's reading of the atlas (SPM
# Analyze orientation, reordered to RAS)
hd = nib.Spm99AnalyzeHeader.from_fileobj(open(hdr, "rb"))  # SPM: the originator field sets the origin
data = np.frombuffer(gzip.open(raw).read(), np.uint8).reshape(tuple(hd.get_data_shape()[:3]), order="F")
img = nib.as_closest_canonical(nib.Spm99AnalyzeImage(data, hd.get_best_affine(), hd))
labels = np.asarray(img.dataobj)
affine = img.affine
body = labels > 0
faces = []
for ax in range(3):
    for s in (1, -1):
        nb = np.zeros_like(body)
        src = [slice(None)] * 3
        dst = [slice(None)] * 3
        src[ax], dst[ax] = (slice(1, None), slice(0, -1)) if s == 1 else (slice(0, -1), slice(1, None))
        nb[tuple(dst)] = body[tuple(src)]
        f = np.argwhere(body & ~nb).astype(float)
        f[:, ax] += 0.5 * s
        faces.append(f)
faces = np.vstack(faces) @ affine[:3, :3].T + affine[:3, 3]
tree = cKDTree(faces)


def projected(p):
    return faces[tree.query(p)[1]]


vp("convert", hdr, "colin.vdb", "--tissues", "colin27")
geo = json.loads(vp("landmarks", "detect", "colin.vdb", "--json").stdout)
open("lm.json", "w").write(json.dumps(geo))
got = {l["name"]: np.array(l["xyz_mm"]) for l in geo["landmarks"]}
pairs = {"nasion": "Nz", "inion": "Iz", "preauricular_left": "LPA", "preauricular_right": "RPA"}
errs = {n: float(np.linalg.norm(got[n] - projected(PUBLISHED[m]))) for n, m in pairs.items()}
print("Colin27 geometry: " + ", ".join(f"{n} {e:.1f} mm" for n, e in errs.items()))
for n, e in errs.items():
    check(e <= 10.0, f"{n} is {e:.1f} mm from the published {pairs[n]} projected onto the skin (limit 10 mm)")

mni = json.loads(vp("landmarks", "detect", "colin.vdb", "--method", "mni", "--json").stdout)
for l in mni["landmarks"]:
    m = pairs.get(l["name"], "Cz")
    want = projected(cap[m])
    check(np.linalg.norm(np.array(l["xyz_mm"]) - want) < 0.01, f"mni {l['name']} {l['xyz_mm']} vs {want}")
    check(abs(l["projected_mm"] - math.dist(cap[m], want)) < 0.01, f"mni {l['name']} projection distance")

# 10-10 positions from the found landmarks, against the published ones projected
vp("landmarks", "positions", "colin.vdb", "--landmarks", "lm.json", "-o", "arcs.csv")
arcs = {r[4]: np.array([float(v) for v in r[1:4]]) for r in csv.reader(l for l in open("arcs.csv") if not l.startswith("#"))
        if r[0] == "Electrode"}
d = {n: float(np.linalg.norm(p - projected(cap[n]))) for n, p in arcs.items()}
print(f"Colin27 10-10 arcs vs published: C3 {d['C3']:.1f} mm, mean {np.mean(list(d.values())):.1f} mm, "
      f"max {max(d.values()):.1f} mm ({max(d, key=d.get)})")
check(len(arcs) == 77, f"{len(arcs)} positions")
check(d["C3"] <= 10.0, f"C3 {d['C3']:.1f} mm from its published position projected onto the skin (limit 10 mm)")

# the shipped cap placed on the head through the found landmarks
vp("landmarks", "positions", "colin.vdb", "--landmarks", "lm.json", "--positions", "caps/EEG10-10.csv", "-o", "cap.csv")
placed = {r[4]: np.array([float(v) for v in r[1:4]]) for r in csv.reader(l for l in open("cap.csv") if not l.startswith("#"))
          if r[0] == "Electrode"}
dc = {n: float(np.linalg.norm(p - projected(cap[n]))) for n, p in placed.items()}
print(f"Colin27 cap placed by the affine fit: mean {np.mean(list(dc.values())):.1f} mm, max {max(dc.values()):.1f} mm")
check(len(placed) == 77 and max(dc.values()) <= 10.0, f"cap positions within 10 mm of the published ones ({max(dc.values()):.1f})")

# the solve of the issue, with the found landmarks
vp("solve", "colin.vdb", "--landmarks", "lm.json", "--anode", "C3", "--cathode", "Fp2", "--no-png", "--tol", "1e-6", "-o", "sol")
res = json.load(open("sol/results.json"))
p99 = res["grey_matter"]["E_p99_V_per_m"]
print(f"Colin27 C3-Fp2, 2 mA: grey-matter |E| p99 {p99:.3f} V/m")
check(0.1 <= p99 <= 1.5, f"grey-matter |E| 99th percentile {p99} V/m outside 0.1-1.5")
want = {"grey_matter": int((labels == 2).sum()), "white_matter": int((labels == 3).sum()),
        "brain": int(np.isin(labels, [2, 3, 8]).sum())}
regions = {r["name"]: r["voxels"] for r in res["regions"]}
check(regions == want, f"default regions {regions} vs nibabel counts {want}")
done()
