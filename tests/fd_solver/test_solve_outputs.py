"""voxphantom solve end to end on the 3-shell sphere (3 mm), read back with the real readers:
results.json (V0, impedance and power consistent, exact voltage responses summing to one and
agreeing with the +20% re-solves), phi/E/J.nii.gz with nibabel (geometry, vector intent, the
maximum principle for phi, J = sigma E), fields.vdb with pyopenvdb, regions.csv, the PNGs, and a
three-electrode voltage montage (currents as requested, power = sum I V)."""
import csv
import json
import os
import struct

import nibabel as nib
import numpy as np

from vptest import check, check_near, done, vp

vp("phantom", "sphere", "--radii", "85,90,95", "--sigma", "1,0.01,1", "--res", "3", "-o", "s3.vdb")

# 1. two voltage pads, C3 -> Fp2, 2 mA
vp("solve", "s3.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", "--fields", "phi,E,J,magE",
   "--fields-format", "nifti,vdb", "--output", "o1")
r = json.load(open("o1/results.json"))
I = 0.002
check_near(r["input"]["current_A"], I, 1e-15, "current")
check(len(r["input"]["montage"]) == 2, "two electrodes")
V0 = r["V0_V"]
check(V0 > 0, f"V0 {V0} > 0")
check_near(r["impedance_ohm"] * I, V0, 1e-9 * V0, "impedance x I = V0")
check_near(r["power_W"], V0 * I, 1e-6 * V0 * I, "power = V0 I")
check_near(r["S_sum"], 1.0, 1e-6, "exact responses sum to 1")
check(all(t["S"] >= -1e-12 for t in r["tissues"]), "responses are positive")
check_near(r["J_in_A_per_m2"], I / 12e-4, 1e-9, "J_in = I / (40 x 30 mm)")
# per-tissue power uses the split of S: power_W = S P in every tissue, summing to P
for t in r["tissues"]:
    check_near(t["power_W"], t["S"] * r["power_W"], 1e-9 * r["power_W"], f"{t['name']}: power_W = S P")
check_near(sum(t["power_W"] for t in r["tissues"]), r["power_W"], 1e-6 * r["power_W"], "tissue powers sum to P")
# the true residual recomputed after CG agrees with the requested tolerance
check(r["solver"]["true_rel_residual"] <= 10 * r["solver"]["tol"], f"true residual {r['solver']['true_rel_residual']}")
# the pad's real contact: the staircase faces projected on the tangent plane, a little under the
# nominal 12 cm^2 on a 95 mm sphere (the footprint's corners reach down the curve)
for e in r["input"]["montage"]:
    check(0.85 * 12 <= e["contact_area_cm2"] <= 1.02 * 12, f"{e['name']}: contact {e['contact_area_cm2']:.2f} cm^2")
check(r["solver"]["converged"] and r["solver"]["iterations"] > 0, "solver statistics")
for k in ("assembly", "solver_setup", "solver_solve", "fields", "metrics", "write_fields"):
    check(k in r["solver"]["time_s"], f"time split has {k}")
an = r["input"]["montage"][0]
check(an["pad_voxels"] > 0 and an["contact_faces"] > 0, "anode pad built")
check_near(an["area_cm2"], 12.0, 1e-9, "anode area")
check(np.linalg.norm(np.array(an["skin_mm"])) > 90, "anode on the scalp")

phi_img = nib.load("o1/phi.nii.gz")
E_img, J_img = nib.load("o1/E.nii.gz"), nib.load("o1/J.nii.gz")
magE_img = nib.load("o1/magE.nii.gz")
# the fields lie on the box of the conducting body and the pads, inside the solve domain
dims = r["input"]["fields"]["dims"]
check(all(0 < f <= d for f, d in zip(dims, r["input"]["domain"]["dims"])), f"field box {dims} inside the domain")
check(sorted(r["input"]["fields"]["files"]) == sorted(["phi.nii.gz", "E.nii.gz", "J.nii.gz", "magE.nii.gz",
                                                      "fields.vdb"]), f"files {r['input']['fields']['files']}")
check(list(phi_img.shape) == dims, f"phi shape {phi_img.shape} vs {dims}")
check(E_img.shape == tuple(dims) + (1, 3) and J_img.shape == tuple(dims) + (1, 3), f"vector shapes {E_img.shape}")
check(E_img.header.get_intent()[0] == "vector", "E has the vector intent")
aff = phi_img.affine
check(np.allclose(np.diag(aff)[:3], [3, 3, 3]) and np.allclose(aff[:3, 3], r["input"]["fields"]["origin_mm"]),
      f"affine {aff}")
check(all(np.allclose(img.affine, aff) for img in (E_img, J_img, magE_img)), "one affine for every field file")
phi = np.asarray(phi_img.dataobj)
E = np.asarray(E_img.dataobj)[:, :, :, 0, :]
J = np.asarray(J_img.dataobj)[:, :, :, 0, :]
inside = np.isfinite(phi)
check(np.nanmax(phi) <= V0 * (1 + 1e-6) and np.nanmin(phi) >= -1e-6 * V0, "maximum principle: 0 <= phi <= V0")
# tissue per voxel from the radius of the voxel centre
ii, jj, kk = np.meshgrid(*[np.arange(n) for n in dims], indexing="ij")
xyz = [aff[a, a] * idx + aff[a, 3] for a, idx in enumerate((ii, jj, kk))]
rad = np.sqrt(xyz[0] ** 2 + xyz[1] ** 2 + xyz[2] ** 2)
brain, skull = inside & (rad <= 85), inside & (rad > 85) & (rad <= 90)
check(np.allclose(J[brain], E[brain], rtol=1e-5, atol=1e-12), "J = E in the brain (1 S/m)")
check(np.allclose(J[skull], 0.01 * E[skull], rtol=1e-4, atol=1e-12), "J = 0.01 E in the skull")
check(np.all(np.isnan(E[~inside])), "E is NaN outside the body")
magE = np.asarray(magE_img.dataobj)
check(np.allclose(magE[inside], np.linalg.norm(E[inside], axis=1), rtol=1e-5, atol=1e-12), "magE = |E|")
check(np.all(np.isnan(magE[~inside])), "magE is NaN outside the body")

try:
    import pyopenvdb as vdb
    grids = {g.name: g for g in vdb.readAll("o1/fields.vdb")[0]}
    check(set(grids) >= {"phi", "E", "J"}, f"vdb grids {sorted(grids)}")
    if "phi" in grids:
        check(grids["phi"].activeVoxelCount() == int(inside.sum()),
              f"phi active voxels {grids['phi'].activeVoxelCount()} vs {int(inside.sum())}")
except ImportError:
    print("pyopenvdb not importable: fields.vdb not read back")

rows = list(csv.reader(open("o1/regions.csv")))
check(rows and rows[0][:4] == ["region", "id", "voxels", "volume_mL"], f"regions.csv header {rows[:1]}")
for name in ("J_sagittal_anode.png", "J_axial_brain.png", "J_coronal_anode.png", "J_oblique_anode_cathode.png"):
    p = os.path.join("o1", name)
    head = open(p, "rb").read(24) if os.path.exists(p) else b""
    ok = head[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", head[16:24]) if ok else (0, 0)
    check(ok and w >= 300 and h >= 200, f"{name}: PNG {w}x{h}")

# the default outputs: magE and phi as .nii.gz on the body's box, no fields.vdb; --fields none
# writes no field file; an uncompressed .nii reads back with the same values
vp("solve", "s3.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", "--no-png", "--output", "od")
check(sorted(f for f in os.listdir("od") if "nii" in f or f.endswith(".vdb")) ==
      ["magE.nii.gz", "phi.nii.gz"], f"default field files {sorted(os.listdir('od'))}")
# the default outputs' |E| is the one the metrics pass kept for the writer, o1's the writer's own
# from its rows of E (E and J asked for): the same values bit for bit
check(np.array_equal(np.asarray(nib.load("od/magE.nii.gz").dataobj), magE, equal_nan=True),
      "default magE (kept by the metrics pass) = magE written beside E")
vp("solve", "s3.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", "--no-png", "--fields", "magE",
   "--output", "om")
check(np.array_equal(np.asarray(nib.load("om/magE.nii.gz").dataobj), magE, equal_nan=True), "--fields magE alone: the same")
vp("solve", "s3.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", "--no-png", "--fields", "none",
   "--output", "on")
check(not [f for f in os.listdir("on") if "nii" in f or f.endswith(".vdb")], f"--fields none: {sorted(os.listdir('on'))}")
# the outputs do not touch the solve, and its sums come out the same on any number of threads
# (fixed blocks added in a fixed order): the same V0 bit for bit
check(json.load(open("on/results.json"))["V0_V"] == V0, "--fields none: the same V0 bit for bit")

# 1b. one thread and three threads (more than the cores here, so the dynamic schedule hands the
# blocks out differently): every number of results.json and regions.csv, and phi, identical


def numbers(x, path=""):
    """The results' numbers and strings by path, without the timings and the thread count."""
    if isinstance(x, dict):
        out = {}
        for k, v in x.items():
            if k not in ("time_s", "cpu_s", "command", "output", "threads"):
                out.update(numbers(v, f"{path}/{k}"))
        return out
    if isinstance(x, list):
        out = {}
        for i, v in enumerate(x):
            out.update(numbers(v, f"{path}/{i}"))
        return out
    return {path: x}


for t in ("1", "3"):
    vp("solve", "s3.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", "--no-png", "--fields", "phi",
       "--bc", "current", "--output", "ot" + t, env={"OMP_NUM_THREADS": t})
n1, n3 = (numbers(json.load(open(f"ot{t}/results.json"))) for t in ("1", "3"))
differ = sorted(k for k in set(n1) | set(n3) if n1.get(k) != n3.get(k))
check(len(n1) > 100 and not differ, f"1 vs 3 threads: {len(differ)} of {len(n1)} values differ {differ[:4]}")
check(open("ot1/regions.csv").read() == open("ot3/regions.csv").read(), "1 vs 3 threads: regions.csv identical")
phi1, phi3 = (np.asarray(nib.load(f"ot{t}/phi.nii.gz").dataobj) for t in ("1", "3"))
check(np.array_equal(phi1, phi3, equal_nan=True), "1 vs 3 threads: phi identical")
vp("solve", "s3.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", "--no-png", "--fields", "J",
   "--fields-format", "nii", "--output", "ou")
Ju = np.asarray(nib.load("ou/J.nii").dataobj)[:, :, :, 0, :]
check(np.array_equal(np.isnan(Ju), np.isnan(J)) and np.allclose(Ju[inside], J[inside], rtol=1e-6, atol=1e-9),
      "J.nii (uncompressed) equals J.nii.gz to the solver's run-to-run rounding")

# 2. current electrodes: exact responses against the +20% re-solves of Table 5.3
vp("solve", "s3.vdb", "--anode", "C3", "--cathode", "Fp2", "--bc", "current", "--pad-thickness", "0", "--pad-shape",
   "disc", "--pad-size", "20", "--check-sensitivity", "--no-png", "--output", "o2")
r2 = json.load(open("o2/results.json"))
check_near(r2["S_sum"], 1.0, 1e-6, "current BC: responses sum to 1")
check_near(r2["power_W"], r2["V0_V"] * I, 1e-6 * r2["power_W"], "current BC: power = V0 I (Tellegen)")
check(r2["input"]["montage"][0]["pad_voxels"] == 0, "no pad voxels with --pad-thickness 0")
# the re-solves' statistics are kept apart from the solve's
check(r2["solver"]["solves"] == 1, f"one solve, got {r2['solver']['solves']}")
nres = sum(1 for t in r2["tissues"] if t["S_resolve_20pct"] is not None)
check(r2["solver"]["sensitivity_resolves"]["solves"] == nres, f"{nres} re-solves: {r2['solver']['sensitivity_resolves']}")
for t in r2["tissues"]:
    S, Sfd = t["S"], t["S_resolve_20pct"]
    check(Sfd is not None, f"{t['name']}: re-solve done")
    if Sfd is not None:
        # V0(sigma) is convex: the 20% secant lies below the derivative, by at most ~20%
        check(Sfd <= S + 1e-4 and Sfd >= 0.75 * S - 1e-4, f"{t['name']}: S {S:.4f} vs +20% re-solve {Sfd:.4f}")
# without the re-solves the geometry's values are freed once the face cache is built
# (vp_solution.release_geometry): V0, the power and every exact response the same bit for bit
vp("solve", "s3.vdb", "--anode", "C3", "--cathode", "Fp2", "--bc", "current", "--pad-thickness", "0", "--pad-shape",
   "disc", "--pad-size", "20", "--no-png", "--output", "o2r")
r2r = json.load(open("o2r/results.json"))
check(r2r["V0_V"] == r2["V0_V"] and r2r["power_W"] == r2["power_W"] and
      [t["S"] for t in r2r["tissues"]] == [t["S"] for t in r2["tissues"]], "geometry released: the same V0, power and S")

# 3. a three-electrode voltage montage: the currents come out as requested
with open("m3.json", "w") as f:
    json.dump({"electrodes": [{"name": "a", "position": "Cz", "current": "2mA"},
                              {"name": "b", "position": "T7", "current": "-1.5mA"},
                              {"name": "c", "position": "T8", "current": "-0.5mA", "size": "30x30"}]}, f)
vp("solve", "s3.vdb", "--montage", "m3.json", "--no-png", "--output", "o3")
r3 = json.load(open("o3/results.json"))
els = r3["input"]["montage"]
check(r3["solver"]["solves"] == 2, f"two basis solves for three electrodes, got {r3['solver']['solves']}")
P = sum(e["current_A"] * e["voltage_V"] for e in els)
check_near(r3["power_W"], P, 1e-6 * P, "power = sum of I V over the electrodes")
check(els[0]["voltage_V"] > els[1]["voltage_V"] and els[0]["voltage_V"] > els[2]["voltage_V"], "anode highest")
check_near(els[2]["voltage_V"], 0.0, 1e-15, "last electrode is the reference")

# 4. two anodes: J_in is the injected current over their summed area (Table 5.3's definition)
with open("m4.json", "w") as f:
    json.dump({"electrodes": [{"name": "a1", "position": "C3", "current": "1mA", "size": "30x30"},
                              {"name": "a2", "position": "C4", "current": "1mA", "size": "30x30"},
                              {"name": "c", "position": "Oz", "current": "-2mA", "size": "30x30"}]}, f)
vp("solve", "s3.vdb", "--montage", "m4.json", "--no-png", "--fields", "none", "--output", "o4")
r4 = json.load(open("o4/results.json"))
check_near(r4["J_in_A_per_m2"], 2e-3 / (2 * 9e-4), 1e-9, "J_in = 2 mA / (2 x 9 cm^2)")

# 5. the same pads with voltage and with current electrodes: V0 includes each current electrode's
# outer half cell, as the voltage electrodes' Dirichlet conductance does. The two then differ only
# by the current distribution (uniform under a current electrode, equipotential under a voltage
# one; Thomson's principle puts the current BC above), which a resistive skin under a sponge two
# voxels thick or more makes small: within 1% (pads one voxel thick at 3 mm differ by 2-5%).
vp("phantom", "sphere", "--radii", "80,88,95", "--sigma", "0.3,0.01,0.002", "--res", "2", "-o", "s5.vdb")
V5 = {}
for bc in ("voltage", "current"):
    vp("solve", "s5.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", "--bc", bc, "--no-png",
       "--fields", "none", "--output", "o5" + bc)
    V5[bc] = json.load(open(f"o5{bc}/results.json"))["V0_V"]
check(V5["current"] >= V5["voltage"] * (1 - 1e-9), f"current BC V0 {V5['current']:.6g} >= voltage BC {V5['voltage']:.6g}")
check_near(V5["current"], V5["voltage"], 0.01 * V5["voltage"], "V0 current BC vs voltage BC")
done()
