"""voxphantom leadfield and leadfield-eval on the 4 mm head phantom: the HDF5 layout read with h5py
(names, positions, voxels inside the grid and on brain tissue, E of the documented shape and
type, the reference's voltage 0), a three-electrode montage by superposition against a direct
`solve --bc current` with the same pads on the head (V0, electrode voltages, every region's
Eq. 5.1 averages, mean |E|, the grey-matter percentiles, |E| voxel by voxel read with nibabel,
within 1e-6 relative), the float16 file, |E| on the label volume's grid (--labels), and bad input
(an electrode the leadfield lacks, a file that is not a leadfield, a truncated one, a label volume
of another grid, a file whose voxels' grid is not its source volume's)."""
import json
import os

import h5py
import nibabel as nib
import numpy as np

from vptest import check, check_near, done, fails_cleanly, vp

vp("phantom", "head", "--res", "4", "-o", "h.vdb")
vp("convert", "h.vdb", "h.nii.gz")
els = ["C3", "Fp2", "O1"]
vp("leadfield", "h.vdb", "--electrodes", ",".join(els), "--reference", "Cz", "--tol", "1e-10", "-o", "lf.h5")
vp("leadfield", "h.vdb", "--electrodes", ",".join(els), "--reference", "Cz", "--tol", "1e-10", "--float16",
   "-o", "lf16.h5")

# 1. the file, as h5py reads it
f = h5py.File("lf.h5", "r")
names = [n.decode() for n in f["electrodes/name"][:]]
check(names == els + ["Cz"], f"electrodes in order, reference last: {names}")
check(f.attrs["reference"].decode() == "Cz" and f.attrs["format"].decode() == "voxphantom leadfield", "root attributes")
nb, ne = len(els), len(els) + 1
E = f["E"][:]
nv = f["voxels/ijk"].shape[0]
check(E.shape == (nb, nv, 3) and E.dtype == np.float32, f"E is basis x voxel x 3 float32: {E.shape} {E.dtype}")
V = f["electrodes/voltage_V"][:]
check(V.shape == (nb, ne) and np.all(V[:, -1] == 0), "electrode voltages per basis, the reference at 0 V")
for b in range(nb):
    check(V[b, b] > 0 and np.all(V[b, b] >= V[b, :]), f"basis {els[b]}: its own electrode is the highest")
ijk = f["voxels/ijk"][:]
dims = f["voxels"].attrs["grid_dims"]
check(ijk.min() >= 0 and np.all(ijk.max(axis=0) < dims), "voxel indices inside the grid")
tid = dict(zip(f["tissues/id"][:], [n.decode() for n in f["tissues/name"][:]]))
kinds = {tid[t] for t in np.unique(f["voxels/tissue"][:])}
check(kinds <= {"grey_matter", "white_matter", "cerebellum"} and "grey_matter" in kinds,
      f"the stored voxels are brain tissue: {sorted(kinds)}")
check(np.isfinite(E).all() and np.abs(E).max() > 0, "E finite and not zero")
f16 = h5py.File("lf16.h5", "r")
check(f16["E"].dtype == np.float16, f"--float16 stores half precision: {f16['E'].dtype}")
check(np.allclose(f16["E"][:].astype(np.float32), E, rtol=2e-3, atol=1e-3 * np.abs(E).max()), "float16 E = float32 E")
check(os.path.getsize("lf16.h5") < 0.7 * os.path.getsize("lf.h5"), "the float16 file is smaller")

# 2. a montage by superposition against a direct solve with every pad of the leadfield on the head
pad = {"shape": "disc", "size": "12", "thickness": 3}
json.dump({"bc": "current", "electrodes": [{"name": "a", "position": "C3", "current": "1mA"},
                                           {"name": "b", "position": "O1", "current": "1mA"},
                                           {"name": "c", "position": "Fp2", "current": "-2mA"}]}, open("m.json", "w"))
cur = {"C3": "1mA", "O1": "1mA", "Fp2": "-2mA", "Cz": "0mA"}
json.dump({"bc": "current", "electrodes": [dict(pad, name=p, position=p, current=cur[p]) for p in els + ["Cz"]]},
          open("all.json", "w"))
vp("leadfield-eval", "lf.h5", "--montage", "m.json", "-o", "ev")
vp("solve", "h.vdb", "--montage", "all.json", "--bc", "current", "--tol", "1e-10", "--fields", "magE", "--no-png",
   "-o", "direct")
a, d = json.load(open("ev/results.json")), json.load(open("direct/results.json"))
check_near(a["V0_V"], d["V0_V"], 1e-6 * d["V0_V"], "V0 by superposition vs direct")
dv = {e["position"]: e["voltage_V"] for e in d["input"]["montage"]}
for e in a["electrodes"]:
    check_near(e["voltage_V"], dv[e["position"]], 1e-6 * d["V0_V"], f"voltage of {e['position']}")
check_near(a["J_in_A_per_m2"], d["J_in_A_per_m2"], 1e-9 * d["J_in_A_per_m2"], "J_in")
dr = {r["name"]: r for r in d["regions"]}
check(len(a["regions"]) == len(dr) == 6, f"the phantom's six regions: {len(a['regions'])}")
for r in a["regions"]:
    for k in ("Jz_avg_A_per_m2", "Jxy_avg_A_per_m2", "E_mean_V_per_m", "J_mean_A_per_m2"):
        ref = dr[r["name"]][k]
        check_near(r[k], ref, 1e-6 * abs(ref), f"{r['name']} {k}")
dt = {t["name"]: t for t in d["tissues"]}
for t in a["tissues"]:
    check_near(t["E_mean_V_per_m"], dt[t["name"]]["E_mean_V_per_m"], 1e-6 * dt[t["name"]]["E_mean_V_per_m"],
               f"tissue {t['name']} mean |E|")
for k in ("E_p95_V_per_m", "E_p99_V_per_m", "E_p99_9_V_per_m"):
    check_near(a["grey_matter"][k], d["grey_matter"][k], 1e-6 * d["grey_matter"][k], f"grey matter {k}")
# |E| voxel by voxel: the leadfield's box against the solve's cropped grid, matched by world position
ea, ed = nib.load("ev/magE.nii.gz"), nib.load("direct/magE.nii.gz")
A, D = np.asarray(ea.dataobj), np.asarray(ed.dataobj)
idx = np.argwhere(A > 0)
world = nib.affines.apply_affine(ea.affine, idx)
jd = np.rint(nib.affines.apply_affine(np.linalg.inv(ed.affine), world)).astype(int)
vals = D[jd[:, 0], jd[:, 1], jd[:, 2]]
err = np.abs(A[tuple(idx.T)] - vals).max() / vals.max()
check(len(idx) > 1000 and err < 1e-5, f"|E| on {len(idx)} brain voxels: max difference {err:.2e} of the maximum")
ev16 = vp("leadfield-eval", "lf16.h5", "--montage", "m.json", "-o", "ev16")
b16 = json.load(open("ev16/results.json"))
check_near(b16["V0_V"], d["V0_V"], 1e-6 * d["V0_V"], "float16 file: V0 (voltages are stored in double)")
for r in b16["regions"]:
    ref = dr[r["name"]]["Jz_avg_A_per_m2"]
    check_near(r["Jz_avg_A_per_m2"], ref, 2e-3 * ref, f"float16 file: {r['name']} Jz_avg")

# 3. bad input
json.dump({"bc": "current", "electrodes": [{"name": "a", "position": "P3", "current": "1mA"},
                                           {"name": "c", "position": "Fp2", "current": "-1mA"}]}, open("p3.json", "w"))
fails_cleanly(["leadfield-eval", "lf.h5", "--montage", "p3.json", "-o", "bad1"], ["bad1"], must_say="P3")
fails_cleanly(["leadfield-eval", "h.vdb", "--montage", "m.json", "-o", "bad2"], ["bad2"], must_say="h.vdb")
with open("lf.h5", "rb") as src, open("trunc.h5", "wb") as dst:
    dst.write(src.read(os.path.getsize("lf.h5") // 2))
fails_cleanly(["leadfield-eval", "trunc.h5", "--montage", "m.json", "-o", "bad3"], ["bad3"], must_say="trunc.h5")
fails_cleanly(["leadfield", "h.vdb", "--electrodes", "C3,C3", "-o", "bad4.h5"], ["bad4.h5"], must_say="C3")

# 4. a leadfield of another grid: a label volume of another resolution given with --labels, and
# files whose voxels' grid disagrees with the source volume's grid (voxel size, origin off its
# lattice), each edited with h5py
vp("phantom", "head", "--res", "6", "-o", "h6.vdb")
r = fails_cleanly(["leadfield-eval", "lf.h5", "--montage", "m.json", "--labels", "h6.vdb", "-o", "bad5"], ["bad5"],
                  must_say="h6.vdb")
check("lf.h5" in r.stderr and "grid" in r.stderr, f"the error names the leadfield and the grid: {r.stderr.strip()!r}")
for name, attr, change in (("sp.h5", "spacing_mm", lambda v: v * 1.5), ("org.h5", "origin_mm", lambda v: v + 1.3)):
    with open("lf.h5", "rb") as src, open(name, "wb") as dst:
        dst.write(src.read())
    with h5py.File(name, "r+") as g:
        g["voxels"].attrs[attr] = change(g["voxels"].attrs[attr])
    r = fails_cleanly(["leadfield-eval", name, "--montage", "m.json", "-o", "bad6"], ["bad6"], must_say=name)
    check("source volume" in r.stderr, f"{name}: the error says the grids disagree: {r.stderr.strip()!r}")
# --labels of the volume it was computed on: |E| on that volume's grid, equal to the box's by position
vp("leadfield-eval", "lf.h5", "--montage", "m.json", "--labels", "h.vdb", "-o", "evl")
el, hv = nib.load("evl/magE.nii.gz"), nib.load("h.nii.gz")
check(el.shape == hv.shape and np.allclose(el.affine, hv.affine), f"magE on the labels' grid: {el.shape} vs {hv.shape}")
L = np.asarray(el.dataobj)
jl = np.rint(nib.affines.apply_affine(np.linalg.inv(el.affine), world)).astype(int)
check(np.array_equal(L[jl[:, 0], jl[:, 1], jl[:, 2]], A[tuple(idx.T)]) and np.count_nonzero(L) == len(idx),
      "the same |E| values at the same positions, nothing else")
done()
