"""voxphantom solve --backend petsc under mpirun against the native solver on the same problem:
the 2 mm head phantom (C3 -> Fp2, voltage BC) with 1, 2 and 3 ranks (DMDA sub-boxes meeting
inside the head, each rank's rows from its own sub-box system), the 4 mm head with 1 and 2 ranks
and with PETSc's geometric multigrid (its thin CSF's thousands of edge links, many across the
ranks' sides, in both matrix layouts), the 4 mm head as a NIfTI (faces from the labels' smoothed
indicators) with 3 ranks, the 3-shell sphere (4 mm, 2
ranks; voltage BC with GAMG, with hypre's BoomerAMG and with PETSc's geometric multigrid on the
DMDA) and on it a three-electrode montage with the current BC (the null space through
MatNullSpace) and the voltage BC (two basis solves). Both solve to a relative residual of 1e-10,
so V0, every electrode voltage, every tissue's S and every region's Jz_avg / Jxy_avg agree within
1e-6 relative, phi (read with nibabel) within 1e-6 of its range and E within 1e-5 in the L2
norm. A missing labels file and an electrode off the body under mpirun give one error line from
rank 0, a non-zero exit and no output. Run by ctest only when PETSc was found (argv[1]: the
mpiexec program)."""
import json
import os
import re
import subprocess
import sys

import nibabel as nib
import numpy as np

from vptest import VP_BIN, check, done, need_module, skip, vp, write_two_blocks

MPIEXEC = sys.argv[1]
if os.environ.get("VP_SANITIZED") == "1":
    # Open MPI's memory hooks and its never-freed start-up state are not made for AddressSanitizer
    # and LeakSanitizer; the sanitizer pass checks our code through the native backend, and the
    # ordinary pass runs this test
    skip("the PETSc backend runs under mpirun, which is not checked in a sanitizer build")
# Open MPI refuses root without these (CI containers run as root); one thread per rank on 2 cores
# (and waiting ranks yield their core instead of spinning: the machine is shared)
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1",
           OMPI_MCA_mpi_yield_when_idle="1")
TOL = ["--tol", "1e-10", "--max-iter", "1000", "--no-png", "--fields", "phi,E", "--fields-format", "nii"]


def mpi(n, *args, ok=True):
    cmd = [MPIEXEC, "--oversubscribe", "-n", str(n), VP_BIN, *map(str, args)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=ENV)
    if ok and r.returncode != 0:
        print(f"{' '.join(cmd)} exited {r.returncode}\n{r.stdout}\n{r.stderr}")
        sys.exit(1)
    return r


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def compare(nat, par, what):
    """The PETSc run `par` against the native run `nat` (output folders)."""
    a, b = json.load(open(f"{nat}/results.json")), json.load(open(f"{par}/results.json"))
    check(b["solver"]["backend"] == "petsc" and a["solver"]["backend"] == "native", f"{what}: backends")
    check(b["solver"]["converged"] and b["solver"]["true_rel_residual"] <= 1e-9,
          f"{what}: PETSc true residual {b['solver']['true_rel_residual']}")
    check(rel(b["V0_V"], a["V0_V"]) <= 1e-6, f"{what}: V0 {b['V0_V']} vs native {a['V0_V']}")
    for ea, eb in zip(a["input"]["montage"], b["input"]["montage"]):
        check(abs(eb["voltage_V"] - ea["voltage_V"]) <= 1e-6 * abs(a["V0_V"]),
              f"{what}: electrode {ea['name']} at {eb['voltage_V']} V vs {ea['voltage_V']} V")
    ta = {t["name"]: t for t in a["tissues"]}
    for t in b["tissues"]:
        if t.get("S") is not None and ta[t["name"]].get("S") is not None:
            check(abs(t["S"] - ta[t["name"]]["S"]) <= 1e-6 * max(abs(ta[t["name"]]["S"]), 1e-3),
                  f"{what}: S of {t['name']} {t['S']} vs {ta[t['name']]['S']}")
    ra = {r["name"]: r for r in a["regions"]}
    check(len(ra) == len(b["regions"]), f"{what}: region count")
    for r in b["regions"]:
        for k in ("Jz_avg_A_per_m2", "Jxy_avg_A_per_m2"):
            x, y = r.get(k), ra[r["name"]].get(k)
            if x is None or y is None:
                check(x is None and y is None, f"{what}: {r['name']} {k} null in one run only")
                continue
            scale = max(abs(ra[r["name"]]["Jz_avg_A_per_m2"] or 0), abs(ra[r["name"]]["Jxy_avg_A_per_m2"] or 0))
            check(abs(x - y) <= 1e-6 * scale, f"{what}: region {r['name']} {k} {x} vs {y}")
    pa = np.asarray(nib.load(f"{nat}/phi.nii").dataobj, dtype=np.float64)
    pb = np.asarray(nib.load(f"{par}/phi.nii").dataobj, dtype=np.float64)
    same_mask = np.array_equal(np.isfinite(pa), np.isfinite(pb))
    check(same_mask, f"{what}: phi defined on the same voxels")
    if same_mask:
        m = np.isfinite(pa)
        span = np.ptp(pa[m])
        err = np.max(np.abs(pa[m] - pb[m])) / span
        check(err <= 1e-6, f"{what}: max |phi - phi_native| / range = {err:.2e}")
    ea = np.asarray(nib.load(f"{nat}/E.nii").dataobj, dtype=np.float64)
    eb = np.asarray(nib.load(f"{par}/E.nii").dataobj, dtype=np.float64)
    m = np.isfinite(ea) & np.isfinite(eb)
    check(np.array_equal(m, np.isfinite(ea)), f"{what}: E defined on the same voxels")
    err = np.linalg.norm(eb[m] - ea[m]) / np.linalg.norm(ea[m])
    check(err <= 1e-5, f"{what}: ||E - E_native|| / ||E_native|| = {err:.2e}")


vp("phantom", "head", "--res", "2", "-o", "h2.vdb")
# a NIfTI has no geometry: the sub-voxel faces come from the labels, through a smoothing window
# that each rank's sub-box must hold whole
vp("phantom", "head", "--res", "4", "-o", "h4.vdb")
vp("convert", "h4.vdb", "h4.nii.gz")
vp("phantom", "sphere", "--radii", "85,90,95", "--sigma", "1,0.01,1", "--res", "4", "-o", "s4.vdb")
with open("m3.json", "w") as f:
    json.dump({"electrodes": [{"name": "a", "position": "Cz", "current": "2mA"},
                              {"name": "b", "position": "T7", "current": "-1.5mA"},
                              {"name": "c", "position": "T8", "current": "-0.5mA", "size": "30x30"}]}, f)

cases = [  # name, volume, electrode options, ranks
    ("head_voltage", "h2.vdb", ["--anode", "C3", "--cathode", "Fp2"], (1, 2, 3)),
    ("head4_links_voltage", "h4.vdb", ["--anode", "C3", "--cathode", "Fp2"], (1, 2)),
    ("head_labels_voltage", "h4.nii.gz", ["--anode", "C3", "--cathode", "Fp2"], (3,)),
    ("sphere_voltage", "s4.vdb", ["--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30"], (2,)),
    ("sphere_montage_current", "s4.vdb", ["--montage", "m3.json", "--bc", "current"], (2,)),
    # two basis solves with one operator: the second keeps the first's matrix and preconditioner
    ("sphere_montage_voltage", "s4.vdb", ["--montage", "m3.json"], (2,)),
]
for name, vol, el, ranks in cases:
    vp("solve", vol, *el, *TOL, "--output", f"{name}_native")
    for n in ranks:
        r = mpi(n, "solve", vol, *el, *TOL, "--backend", "petsc", "--output", f"{name}_petsc{n}")
        check(len(r.stdout.strip().splitlines()) == 1, f"{name}: one summary line from rank 0, got {r.stdout!r}")
        compare(f"{name}_native", f"{name}_petsc{n}", f"{name} ({n} ranks)")
        res = json.load(open(f"{name}_petsc{n}/results.json"))
        check(res["solver"]["ranks"] == n, f"{name}: results.json says {res['solver']['ranks']} ranks, ran {n}")

# the 4 mm head's edge links (fd_solver/face_links.h), which the cases above compare: thousands,
# mostly along the thin CSF, whose shunt they carry
r = vp("solve", "h4.vdb", "--anode", "C3", "--cathode", "Fp2", *TOL, "--output", "links_log", "-v")
m = re.findall(r"(\d+) edge links", r.stderr)
check(len(m) == 1 and int(m[0]) > 5000, f"the 4 mm head has edge links: {m}")
# ... with identity rows (-pc_type mg): the links' entries beyond the DMDA's 7-point pattern
r = mpi(2, "solve", "h4.vdb", "--anode", "C3", "--cathode", "Fp2", *TOL, "--backend", "petsc",
        "--petsc-options", "-pc_type mg -pc_mg_levels 3 -pc_mg_galerkin pmat", "--output", "head4_mg")
compare("head4_links_voltage_native", "head4_mg", "4 mm head, DMDA multigrid (2 ranks)")

# GAMG instead of the default BoomerAMG, through PETSc's own options
r = mpi(2, "solve", "s4.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", *TOL, "--backend", "petsc",
        "--petsc-options", "-pc_type gamg", "--output", "sphere_gamg")
compare("sphere_voltage_native", "sphere_gamg", "sphere, GAMG (2 ranks)")
# PETSc's geometric multigrid on the DMDA's coarsening, Galerkin coarse operators
r = mpi(2, "solve", "s4.vdb", "--anode", "C3", "--cathode", "Fp2", "--pad-size", "40x30", *TOL, "--backend", "petsc",
        "--petsc-options", "-pc_type mg -pc_mg_levels 4 -pc_mg_galerkin pmat", "--output", "sphere_mg")
compare("sphere_voltage_native", "sphere_mg", "sphere, DMDA multigrid (2 ranks)")

# a missing labels file: one error line (rank 0 speaks for all), non-zero exit, no output
r = mpi(2, "solve", "missing.vdb", "--anode", "C3", "--cathode", "Fp2", "--backend", "petsc", "--output", "bad", ok=False)
err = r.stderr.strip().splitlines()
check(r.returncode != 0, f"missing labels: exit {r.returncode}")
check(len([l for l in err if "missing.vdb" in l]) == 1, f"missing labels: one error line naming the file, got {err}")
check(not os.path.exists("bad"), "missing labels: no output folder")
# an electrode off the body: the same, found before any solve
r = mpi(2, "solve", "s4.vdb", "--anode", "0,0,108", "--cathode", "Fp2", "--backend", "petsc", "--output", "bad",
        ok=False)
err = r.stderr.strip().splitlines()
check(r.returncode != 0, f"electrode off the body: exit {r.returncode}")
check(len([l for l in err if "off the body" in l]) == 1, f"electrode off the body: one error line, got {err}")
check(not os.path.exists("bad"), "electrode off the body: no output folder")
# the same message as the native solver's, the distance to the skin included: 14 mm off (within the
# box rank 0 reads around a pad) and 91 mm off (the sphere's centre: the box grows to the skin)
for pos in ("0,0,108", "0,0,0"):
    rn = vp("solve", "s4.vdb", "--anode", pos, "--cathode", "Fp2", "--output", "bad", ok=False)
    rp = mpi(2, "solve", "s4.vdb", "--anode", pos, "--cathode", "Fp2", "--backend", "petsc", "--output", "bad", ok=False)
    en = [l for l in rn.stderr.splitlines() if "off the body" in l]
    ep = [l for l in rp.stderr.splitlines() if "off the body" in l]
    check(len(en) == 1 and en == ep, f"electrode at {pos}: the native message {en}, the PETSc ranks' {ep}")
    check(not os.path.exists("bad"), f"electrode at {pos}: no output folder")
# electrodes on two blocks apart (the voltage BC solves both): the native connectivity error after the
# solves, from the components joined over the ranks
write_two_blocks()
r = mpi(2, "solve", "two.nii", "--tissues", "two.tsv", "--pad-size", "10x10", "--anode", "-20,0,17", "--cathode", "20,0,17",
        "--backend", "petsc", "--output", "bad", ok=False)
err = r.stderr.strip().splitlines()
check(r.returncode != 0 and len([l for l in err if "not connected" in l]) == 1,
      f"electrodes apart: exit {r.returncode}, one error line, got {err}")
check(not os.path.exists("bad"), "electrodes apart: no output folder")


def peak_rss_mb(n, out, *args):
    """Every rank's peak resident set (MB, Debian's /usr/bin/time) of an n-rank solve."""
    path = f"{out}.rss"
    if os.path.exists(path):
        os.remove(path)
    cmd = [MPIEXEC, "--oversubscribe", "-n", str(n), "/usr/bin/time", "-f", "rss %M", "-a", "-o", path, VP_BIN,
           "solve", *map(str, args), "--output", out]
    r = subprocess.run(cmd, capture_output=True, text=True, env=ENV)
    return r, [int(l.split()[1]) / 1024 for l in open(path) if l.startswith("rss ")]


def test_memory_falls_with_ranks():
    """No rank holds the whole grid's system: on the 2 mm head (2.0 million cells in the solve),
    the largest rank's peak memory at 3 ranks, less the baseline (libraries, labels, domain and
    pads: a run that stops at an electrode off the body), is under 0.55 of the 1-rank run's
    (measured 0.36, docs/scaling.md), and the
    system rank 0 builds after the solves (its own box and halo, logged with -v -v) holds under
    0.6 of the 1-rank run's cells (measured 0.40). A copy of the whole system per rank during the
    solves (about 160 MB here: faces, b, parts) would add about 0.2. The preconditioner is Jacobi,
    whose memory is the matrix's: GAMG's parallel set-up costs more per unknown than its serial
    one (docs/scaling.md), which would hide ours."""
    if not os.path.exists("/usr/bin/time"):
        print("memory per rank: not checked (no /usr/bin/time: Debian package time)")
        return
    el = ["--anode", "C3", "--cathode", "Fp2", "--no-png", "--fields", "none", "--backend", "petsc", "-v", "-v"]
    r, base = peak_rss_mb(1, "mem_base", "h2.vdb", "--anode", "C3", "--cathode", "0,0,300", "--no-png", "--backend",
                          "petsc")
    check(r.returncode != 0 and len(base) == 1, f"memory baseline: exit {r.returncode}, {base}")
    jacobi = ["--tol", "1e-4", "--max-iter", "3000", "--petsc-options", "-pc_type jacobi"]
    peaks, stored = {}, {}
    for n in (1, 3):
        r, peaks[n] = peak_rss_mb(n, f"mem{n}", "h2.vdb", *el, *jacobi)
        check(r.returncode == 0 and len(peaks[n]) == n, f"memory, {n} ranks: exit {r.returncode}\n{r.stderr}")
        # the system rank 0 builds after the solves: its own box's and a halo, not the whole grid's
        m = re.findall(r"output system of rank 0's box .*: (\d+) cells stored", r.stderr)
        check(len(m) == 1, f"memory, {n} ranks: one log line of rank 0's output system, got {m}")
        stored[n] = int(m[0]) if m else 0
    print(f"cells stored in rank 0's output system: 1 rank {stored[1]:,}, 3 ranks {stored[3]:,}")
    check(0 < stored[3] < 0.6 * stored[1], f"memory: rank 0's output system at 3 ranks holds {stored[3]} of {stored[1]} cells")
    if not (base and len(peaks[1]) == 1 and len(peaks[3]) == 3):
        return
    ratio = (max(peaks[3]) - base[0]) / (peaks[1][0] - base[0])
    print(f"peak memory per rank (MB): baseline {base[0]:.0f}, 1 rank {peaks[1][0]:.0f}, 3 ranks "
          f"{', '.join(f'{m:.0f}' for m in peaks[3])}: largest above the baseline {ratio:.2f} of 1 rank's")
    check(ratio < 0.55, f"memory: the largest of 3 ranks holds {ratio:.2f} of the 1-rank run's data")


test_memory_falls_with_ranks()


# ---- the output side: metrics reduced over the ranks (each its own box of the grid), the
# grey-matter percentiles by the distributed selection (judged by numpy on the run's own E.nii),
# fields.h5 written by every rank (read with h5py), the NIfTI limit, a rank killed mid-solve ----
h5py = need_module("h5py", "python3-h5py")


def gm_percentiles(run, labels_nii):
    """The grey-matter |E| percentiles and focality of a run, recomputed with numpy from its E.nii
    and the labels (a NIfTI without geometry: the solve's cells carry its labels): the judge of the
    distributed selection, which must pick the same voxel values."""
    res = json.load(open(f"{run}/results.json"))
    gm_id = next(t["id"] for t in res["tissues"] if t["name"] == "grey_matter")
    img = nib.load(labels_nii)
    lab = np.asarray(img.dataobj)
    e = np.asarray(nib.load(f"{run}/E.nii").dataobj, dtype=np.float32)
    e = e.reshape(e.shape[0], e.shape[1], e.shape[2], 3)
    origin = np.asarray(res["input"]["fields"]["origin_mm"])
    off = np.rint((origin - img.affine[:3, 3]) / np.diag(img.affine)[:3]).astype(int)
    sub = np.zeros(e.shape[:3], dtype=lab.dtype)  # the labels on the field box (outside the file: air)
    src = [slice(max(o, 0), min(o + n, m)) for o, n, m in zip(off, e.shape[:3], lab.shape)]
    dst = [slice(s.start - o, s.stop - o) for s, o in zip(src, off)]
    sub[tuple(dst)] = lab[tuple(src)]
    m = sub == gm_id
    ed = e[m].astype(np.float64)
    em = np.sqrt(ed[:, 0] * ed[:, 0] + ed[:, 1] * ed[:, 1] + ed[:, 2] * ed[:, 2])
    em = np.where(np.isfinite(em), em, 0).astype(np.float32)
    x = np.sort(em)
    n = len(x)

    def pct(p):
        pos = p / 100.0 * (n - 1)
        i = int(np.floor(pos))
        if i >= n - 1:
            return float(x[n - 1])
        f = pos - i
        return (1 - f) * float(x[i]) + f * float(x[i + 1])

    vox_ml = abs(np.linalg.det(img.affine[:3, :3])) * 1e-3
    p999 = pct(99.9)
    return res["grey_matter"], {"voxels": n, "E_p95_V_per_m": pct(95), "E_p99_V_per_m": pct(99), "E_p99_9_V_per_m": p999,
                                "focality_50pct_mL": int(np.sum(x >= 0.5 * p999)) * vox_ml,
                                "focality_75pct_mL": int(np.sum(x >= 0.75 * p999)) * vox_ml}


ALL = ["--tol", "1e-10", "--max-iter", "1000", "--no-png", "--fields", "phi,E,J,magE"]
vp("convert", "h4.vdb", "h4.nii")
vp("solve", "h4.nii", "--anode", "C3", "--cathode", "Fp2", *ALL, "--fields-format", "nii", "--output", "out_native")
for n in (2, 4):  # 4 ranks: the grid split along two axes (the DMDA's split, vp_petsc_own_box)
    run = f"out_petsc{n}"
    mpi(n, "solve", "h4.nii", "--anode", "C3", "--cathode", "Fp2", *ALL, "--fields-format", "nii,hdf5",
        "--backend", "petsc", "--output", run)
    compare("out_native", run, f"output side ({n} ranks)")
    for r in ("out_native", run):
        got, want = gm_percentiles(r, "h4.nii")
        check(got["voxels"] == want["voxels"], f"{r}: grey matter voxels {got['voxels']} vs {want['voxels']}")
        for k, w in want.items():
            check(abs(got[k] - w) <= 1e-12 * abs(w), f"{r}: grey matter {k} {got[k]!r} vs numpy's {w!r}")
    # power and S of every tissue, reduced over the ranks, against the native pass
    a, b = json.load(open("out_native/results.json")), json.load(open(f"{run}/results.json"))
    check(rel(b["power_W"], a["power_W"]) <= 1e-6, f"{n} ranks: power {b['power_W']} vs {a['power_W']}")
    ta = {t["name"]: t for t in a["tissues"]}
    for t in b["tissues"]:
        for k in ("voxels", "volume_mL"):
            check(t[k] == ta[t["name"]][k], f"{n} ranks: {t['name']} {k} {t[k]} vs {ta[t['name']][k]}")
        if t.get("power_W") is not None and ta[t["name"]].get("power_W"):
            check(abs(t["power_W"] - ta[t["name"]]["power_W"]) <= 1e-6 * a["power_W"], f"{n} ranks: {t['name']} power")
    for ra, rb in zip(a["regions"], b["regions"]):
        check(ra["voxels"] == rb["voxels"], f"{n} ranks: region {ra['name']} voxels {rb['voxels']} vs {ra['voxels']}")
        for k in ("E_mean_V_per_m", "J_mean_A_per_m2"):
            check(rel(rb[k], ra[k]) <= 1e-6, f"{n} ranks: region {ra['name']} {k} {rb[k]} vs {ra[k]}")
    csv_a = open("out_native/regions.csv").read().splitlines()
    csv_b = open(f"{run}/regions.csv").read().splitlines()
    check(len(csv_a) == len(csv_b) and csv_a[0] == csv_b[0], f"{n} ranks: regions.csv rows")
    for la, lb in zip(csv_a[1:], csv_b[1:]):
        fa, fb = la.split(","), lb.split(",")
        check(fa[:3] == fb[:3], f"{n} ranks: regions.csv {fa[:3]} vs {fb[:3]}")
        for x, y in zip(fa[3:], fb[3:]):
            check(abs(float(x) - float(y)) <= 1e-5 * max(abs(float(y)), 1e-30), f"{n} ranks: regions.csv {x} vs {y}")
    # fields.h5, written by every rank, read with h5py: the same values as this run's NIfTI (each
    # rank's part in its place), the native run's within the solvers' agreement, the grid as attributes
    check("fields.h5" in b["input"]["fields"]["files"], f"{n} ranks: results.json lists fields.h5")
    with h5py.File(f"{run}/fields.h5", "r") as f:
        aff = np.array([float(v) for v in f.attrs["affine_voxel_to_ras_mm"].split()]).reshape(4, 4)
        nat = nib.load("out_native/phi.nii")
        check(np.allclose(aff, nat.affine, rtol=0, atol=1e-9), f"{n} ranks: fields.h5 affine {aff} vs NIfTI {nat.affine}")
        check([int(f.attrs[k]) for k in ("nx", "ny", "nz")] == list(nat.shape[:3]), f"{n} ranks: fields.h5 dims")
        for name, units in (("phi", "V"), ("E", "V/m"), ("J", "A/m^2"), ("magE", "V/m")):
            h = np.asarray(f[name])  # [k][j][i](, component)
            own = np.asarray(nib.load(f"{run}/{name}.nii").dataobj, dtype=np.float64)
            own = own.reshape(own.shape[0], own.shape[1], own.shape[2], -1)
            hh = np.moveaxis(h.reshape(h.shape[0], h.shape[1], h.shape[2], -1), (0, 1, 2), (2, 1, 0))
            check(hh.shape == own.shape, f"{n} ranks: fields.h5 {name} shape {h.shape} vs NIfTI {own.shape}")
            if hh.shape == own.shape:
                check(np.array_equal(hh, own, equal_nan=True), f"{n} ranks: fields.h5 {name} differs from the NIfTI")
                ref = np.asarray(nib.load(f"out_native/{name}.nii").dataobj, dtype=np.float64).reshape(own.shape)
                m = np.isfinite(ref)
                check(np.array_equal(m, np.isfinite(hh)), f"{n} ranks: fields.h5 {name} defined where the native is")
                err = np.linalg.norm(hh[m] - ref[m]) / np.linalg.norm(ref[m])
                check(err <= 1e-5, f"{n} ranks: fields.h5 {name} vs native: {err:.2e} in the L2 norm")
            u = f[name].attrs["units"]
            u = u.decode() if isinstance(u, bytes) else str(u)
            check(u == units, f"{n} ranks: {name} units {u!r}")

# NIfTI under --backend petsc only while rank 0 may hold a whole field: a one-line error naming hdf5, no output,
# before the solve (rank 1 would be killed at its first Krylov iteration: the solve never starts)
env_small = dict(ENV, VP_PETSC_GATHER_MAX_BYTES="1000")
r = subprocess.run([MPIEXEC, "--oversubscribe", "-n", "2", VP_BIN, "solve", "h4.nii", "--anode", "C3", "--cathode", "Fp2",
                    *ALL, "--fields-format", "nii", "--backend", "petsc", "--output", "big"],
                   capture_output=True, text=True, env=dict(env_small, VP_TEST_KILL_RANK="1:1"), timeout=600)
err = r.stderr.strip().splitlines()
check(r.returncode != 0, f"NIfTI over the limit: exit {r.returncode}")
check(len([l for l in err if "hdf5" in l]) == 1, f"NIfTI over the limit: one line naming hdf5, got {err}")
check(not os.path.exists("big"), "NIfTI over the limit: no output folder")
# hdf5 alone is not held by that limit
r = subprocess.run([MPIEXEC, "--oversubscribe", "-n", "2", VP_BIN, "solve", "h4.nii", "--anode", "C3", "--cathode", "Fp2",
                    *ALL, "--fields-format", "hdf5", "--backend", "petsc", "--output", "big_h5"],
                   capture_output=True, text=True, env=env_small, timeout=600)
check(r.returncode == 0 and os.path.exists("big_h5/fields.h5"), f"hdf5 over the NIfTI limit: {r.returncode} {r.stderr}")
# hdf5 with the native solver: refused before the solve
r = vp("solve", "h4.nii", "--anode", "C3", "--cathode", "Fp2", "--fields-format", "hdf5", "--output", "nat_h5", ok=False)
check(r.returncode != 0 and not os.path.exists("nat_h5"), "hdf5 with the native backend: refused, no output")

# a rank killed mid-solve (test hook VP_TEST_KILL_RANK=rank:iteration): mpirun fails, nothing written
for n, hook in ((2, "1:3"), (3, "2:2")):
    r = subprocess.run([MPIEXEC, "--oversubscribe", "-n", str(n), VP_BIN, "solve", "h4.nii", "--anode", "C3", "--cathode",
                        "Fp2", *ALL, "--fields-format", "hdf5", "--backend", "petsc", "--output", "killed"],
                       capture_output=True, text=True, env=dict(ENV, VP_TEST_KILL_RANK=hook), timeout=600)
    check(r.returncode != 0, f"rank killed ({hook}): mpirun exit {r.returncode}")
    check(not os.path.exists("killed") and not os.path.exists("killed/results.json"), f"rank killed ({hook}): no output")
    check(not [p for p in os.listdir(".") if p.startswith(".vp-tmp-")], f"rank killed ({hook}): no temporary folder left")
# a missing labels file and an electrode off the body with 3 ranks: every rank ends (no hang), one line
for args, what in ((["missing.nii"], "missing.nii"), (["s4.vdb", "--anode", "0,0,108"], "off the body")):
    el = [] if "--anode" in args else ["--anode", "C3"]
    r = subprocess.run([MPIEXEC, "--oversubscribe", "-n", "3", VP_BIN, "solve", *args, *el, "--cathode", "Fp2",
                        "--backend", "petsc", "--fields-format", "hdf5", "--output", "bad3"],
                       capture_output=True, text=True, env=ENV, timeout=300)
    err = [l for l in r.stderr.splitlines() if l.startswith("voxphantom")]  # ours, not mpirun's
    check(r.returncode != 0, f"{what} (3 ranks): exit {r.returncode}")
    check(len(err) == 1 and what in err[0], f"{what} (3 ranks): one error line, got {err}")
    check(not os.path.exists("bad3"), f"{what} (3 ranks): no output folder")
# ---- the label file read by box: under several ranks each rank reads its sub-box of the .vdb ----
def test_ranks_read_their_box():
    """On the 2 mm head with 3 ranks, -v: every rank, rank 0 included (it places the electrodes from
    a streamed pass over the file and boxes of it, below), reads only its box of the file for the
    solves (its DMDA sub-box widened by the sub-voxel window and the face code's ring, and its own
    box widened by the output halo), once. Each read box holds under 0.6 of the file's cells (a third
    of the body plus the halo: about 0.35-0.47 here); every body voxel of the file (read with
    nibabel from its NIfTI conversion, the whole-file reader) lies in some rank's box, and rank
    0's box holds its sub-box system as the PETSc log gives it. After the solves each rank holds
    only its own box of the domain (under 0.6 of the domain's cells; the boxes cover it), not the
    whole domain, from that one read, and --crop head, found over those boxes, gives the native
    field box. Rank 0 places the domain without the whole volume (its -v log, /proc's resident
    set): it reads the tables only (its memory then is under a 1-rank run's, which holds the whole
    volume, by more than the volume's labels), its peak over the placement (the streamed pass, the
    body mask, one box per pad, its slabs of the planes' counts) rises by under 0.6 of the
    domain's labels and regions (measured 0.40: the slabs' reads, each 1/16 of the domain with its
    level sets, OpenVDB's grids of it and their copies; 0.65 with 8 slabs; a whole read is more
    than 1) and stays under the 1-rank run's by more than half of them; the other ranks'
    placement reads are their slabs only. The solve is the one the 1- to 3-rank
    comparison with the native solver above checked: the placement gives the same domain, pads
    and DMDA split as the whole volume's."""
    import re
    r = mpi(3, "solve", "h2.vdb", "-v", "--anode", "C3", "--cathode", "Fp2", "--no-png", "--fields", "none", "--tol", "1e-4",
            "--crop", "head", "--backend", "petsc", "--petsc-options", "-pc_type jacobi", "--max-iter", "3000",
            "--output", "box3")
    pat = re.compile(r"rank (\d) (read) cells (\d+)\.\.(\d+) x (\d+)\.\.(\d+) x "
                     r"(\d+)\.\.(\d+) of the labels \(([\d.]+) MB of labels, regions and level sets, (\d+) read")
    boxes = {}
    for line in r.stderr.splitlines():
        m = pat.search(line)
        if m:
            q = [int(x) for x in m.groups()[2:8]]
            boxes[int(m.group(1))] = (int(m.group(10)), (q[0], q[2], q[4]), (q[1], q[3], q[5]), float(m.group(9)))
    check(sorted(boxes) == [0, 1, 2], f"box read: one line per rank, got {sorted(boxes)}\n{r.stderr[-3000:]}")
    if sorted(boxes) != [0, 1, 2]:
        return
    check(all(b[0] == 1 for b in boxes.values()), f"box read: every rank reads its box once, got {boxes}")
    vp("convert", "h2.vdb", "h2_box.nii")
    lab = np.asarray(nib.load("h2_box.nii").dataobj)
    total = lab.size
    covered = np.zeros(lab.shape, dtype=bool)
    for rank, (_, lo, hi, mb) in sorted(boxes.items()):
        cells = np.prod([h - l + 1 for l, h in zip(lo, hi)])
        check(all(0 <= l <= h < n for l, h, n in zip(lo, hi, lab.shape)), f"rank {rank}'s box {lo}..{hi} in {lab.shape}")
        check(cells < 0.6 * total, f"rank {rank} holds {cells / total:.2f} of the file's cells")
        # 2 B of labels and 2 B of regions per cell, and the level sets' blocks
        check(mb >= cells * 4e-6 - 0.05, f"rank {rank}: {mb} MB read for {cells} cells")
        covered[lo[0]:hi[0] + 1, lo[1]:hi[1] + 1, lo[2]:hi[2] + 1] = True
        print(f"rank {rank}: cells {lo}..{hi} of {lab.shape}, {cells / total:.2f} of the file, {mb} MB")
    check(not np.any((lab != 0) & ~covered), "every body voxel lies in some rank's box")
    m = re.search(r"rank 0: \d+x\d+x\d+ cells, sub-box system (\d+)x(\d+)x(\d+)", r.stderr)
    check(m is not None, "the PETSc log gives rank 0's sub-box system")
    if m:
        sub = [int(x) for x in m.groups()]
        ext = [h - l + 1 for l, h in zip(boxes[0][1], boxes[0][2])]
        # the box may stop at the body's box (the domain's margin is air, not read) where the
        # sub-box reaches into the margin: at most the pads' margin short per side
        check(all(e + 2 * 3 >= s for e, s in zip(ext, sub)), f"rank 0's box {ext} holds its sub-box system {sub}")
    # after the solves no rank holds the whole domain: each keeps the box of the domain its output
    # system was built from (its own part of the grid and a halo), and the boxes tile the grid
    held = {}
    for m in re.finditer(r"rank (\d) holds cells (\d+)\.\.(\d+) x (\d+)\.\.(\d+) x (\d+)\.\.(\d+) of the domain after the "
                         r"solves \((\d+) of the grid's (\d+) cells; .*?(\d+) read\(s\) of the file in all", r.stderr):
        q = [int(x) for x in m.groups()]
        held[q[0]] = (q[1:7], q[7], q[8])
        check(q[9] == 1, f"rank {q[0]}: its box after the solves from the one read of the solves, got {q[9]} reads")
    check(sorted(held) == [0, 1, 2], f"domain after the solves: one line per rank, got {sorted(held)}")
    if sorted(held) == [0, 1, 2]:
        dims = json.load(open("box3/results.json"))["input"]["domain"]["dims"]
        grid = int(np.prod(dims))
        cover = np.zeros(dims, dtype=bool)
        for rank, (q, cells, total) in sorted(held.items()):
            check(total == grid and cells == np.prod([q[1] - q[0] + 1, q[3] - q[2] + 1, q[5] - q[4] + 1]),
                  f"rank {rank}: {cells} cells held of {total}, the domain has {grid}")
            check(cells < 0.6 * grid, f"rank {rank} holds {cells / grid:.2f} of the domain's cells after the solves")
            cover[q[0]:q[1] + 1, q[2]:q[3] + 1, q[4]:q[5] + 1] = True
            print(f"rank {rank}: holds {cells / grid:.2f} of the domain's {grid} cells after the solves")
        check(cover.all(), "the boxes held after the solves cover the domain")
    # --crop head from the ranks' boxes: the native field box
    rn = vp("solve", "h2.vdb", "-v", "--anode", "C3", "--cathode", "Fp2", "--no-png", "--fields", "none", "--tol", "1e-4",
            "--crop", "head", "--output", "box_native")
    # rank 0's placement without the whole volume: the tables read (its memory then), the peak
    # over the placement, against a 1-rank run, which reads the whole volume (it stops at a cathode
    # off the grid, after the read)
    def memory(log, stage, what="resident"):
        m = re.search(rf"solve: memory after {stage}: resident ([\d.]+) MB, peak ([\d.]+) MB", log)
        return None if m is None else float(m.group(1 if what == "resident" else 2))
    r1 = mpi(1, "solve", "h2.vdb", "-v", "--anode", "C3", "--cathode", "0,0,300", "--no-png", "--backend", "petsc",
             "--output", "whole1", ok=False)
    read0, peak0, whole = memory(r.stderr, "reading the volume"), memory(r.stderr, "the domain", "peak"), \
        memory(r1.stderr, "reading the volume")
    dims = json.load(open("box3/results.json"))["input"]["domain"]["dims"]
    dom_mb = np.prod(dims) * 4 / 2**20  # the domain's labels and regions, 2 B each per cell
    vol_mb = lab.size * 4 / 2**20
    check(None not in (read0, peak0, whole), f"-v logs rank 0's memory at the read and the domain, and the 1-rank run's")
    if None not in (read0, peak0, whole):
        print(f"rank 0: {read0:.1f} MB after the tables, peak {peak0:.1f} MB over the placement (+{peak0 - read0:.1f} MB, "
              f"{(peak0 - read0) / dom_mb:.2f} of the domain's {dom_mb:.1f} MB of labels and regions); a 1-rank run holds "
              f"{whole:.1f} MB after its whole read")
        check(read0 + vol_mb < whole, f"rank 0 read the tables only: {read0:.1f} MB against the whole read's {whole:.1f} MB")
        check(peak0 - read0 < 0.6 * dom_mb, f"rank 0's placement rises {peak0 - read0:.1f} MB, the domain's labels {dom_mb:.1f} MB")
        check(peak0 < whole - 0.5 * dom_mb, f"rank 0's placement peak {peak0:.1f} MB against the whole read's {whole:.1f} MB")
    placed = {int(m.group(1)): (int(m.group(2)), float(m.group(3))) for m in
              re.finditer(r"rank (\d) placed the domain from (\d+) box read\(s\) of the labels \(([\d.]+) MB", r.stderr)}
    check(sorted(placed) == [0, 1, 2], f"placement reads: one line per rank, got {placed}")
    if sorted(placed) == [0, 1, 2]:
        # 16 slabs of the domain dealt out over 3 ranks, and rank 0's box per pad
        check([placed[q][0] for q in (0, 1, 2)] == [6 + 2, 5, 5], f"placement reads per rank: {placed}")
    fa, fb = (json.load(open(f"{d}/results.json"))["input"]["fields"] for d in ("box_native", "box3"))
    check(fa["dims"] == fb["dims"] and np.allclose(fa["origin_mm"], fb["origin_mm"], rtol=0, atol=1e-9),
          f"--crop head: field box {fb['dims']} at {fb['origin_mm']}, native {fa['dims']} at {fa['origin_mm']}")


test_ranks_read_their_box()
done()
