"""The 3-shell sphere of the analytic tests (test_solve_sphere_3shell: radii 85/90/95 mm, sigma
1/0.01/1 S/m, 10 mm discs at (0,0,+95) and (0,0,-95), 1 mA, --bc current, no pad voxels, 1 mm)
solved by `voxphantom solve --backend petsc` under mpirun with 2 ranks, and natively, each judged
against the Legendre-series reference (tests/fd_solver/sphere_ref.h, through the sphere_ref_eval
command) on the brain's voxels of E.nii read with nibabel: the PETSc run passes the native
solver's acceptance, SimNIBS's RDM < 0.1 and MAG < ln 1.1, with the same RDM and MAG as the
native run's within 1e-4, and its V0 (the electrodes' outer half cells on the bare skin from
the geometry of rank 0's box of the file) the native V0 within 1e-6. Run by ctest only when
PETSc was found (argv[1]: the mpiexec program, argv[2]: sphere_ref_eval)."""
import json
import math
import os
import subprocess
import sys

import nibabel as nib
import numpy as np

from vptest import VP_BIN, check, done, skip, vp

MPIEXEC, REF_EVAL = sys.argv[1], sys.argv[2]
if os.environ.get("VP_SANITIZED") == "1":
    skip("the PETSc backend runs under mpirun, which is not checked in a sanitizer build (test_solve_petsc)")
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1",
           OMPI_MCA_mpi_yield_when_idle="1")
RADII, SIGMA, R_OUT, CAP_MM, I = "85,90,95", "1,0.01,1", 95.0, 5.0, 1e-3
# at most this many brain voxels judged, every stride-th along each axis (as test_solve_sphere)
MAX_POINTS = 400000

vp("phantom", "sphere", "--radii", RADII, "--sigma", SIGMA, "--res", "1", "-o", "s1.vdb")
vp("convert", "s1.vdb", "s1.nii.gz")
ARGS = ["solve", "s1.vdb", "--anode", f"0,0,{R_OUT:g}", "--cathode", f"0,0,{-R_OUT:g}", "--current", "1mA", "--bc",
        "current", "--pad-shape", "disc", "--pad-size", f"{2 * CAP_MM:g}", "--pad-thickness", "0", "--tol", "1e-9",
        "--no-png", "--fields", "E", "--fields-format", "nii"]
vp(*ARGS, "--output", "native")
r = subprocess.run([MPIEXEC, "--oversubscribe", "-n", "2", VP_BIN, *ARGS, "--backend", "petsc", "--output", "petsc2"],
                   capture_output=True, text=True, env=ENV)
if r.returncode != 0:
    print(f"mpirun -n 2 voxphantom {' '.join(ARGS)} --backend petsc exited {r.returncode}\n{r.stdout}\n{r.stderr}")
    sys.exit(1)

labels = nib.load("s1.nii.gz")
lab = np.asarray(labels.dataobj)
brain_id = 1  # the innermost shell


def brain_points(img):
    """The brain's voxels of a field image (voxel indices, every stride-th) and their centres (mm)."""
    # the field box is a window of the label grid: same spacing, an integer offset
    off = np.linalg.inv(labels.affine) @ img.affine
    check(np.allclose(off[:3, :3], np.eye(3)) and np.allclose(off[:3, 3], np.round(off[:3, 3])),
          f"the field's affine {img.affine.tolist()} is not a window of the labels' {labels.affine.tolist()}")
    o = np.round(off[:3, 3]).astype(int)
    nx, ny, nz = img.shape[:3]
    sub = lab[o[0]:o[0] + nx, o[1]:o[1] + ny, o[2]:o[2] + nz] == brain_id
    stride = 1
    while sub.sum() / stride ** 3 > MAX_POINTS:
        stride += 1
    idx = np.argwhere(sub[::stride, ::stride, ::stride]) * stride
    xyz = (img.affine @ np.c_[idx, np.ones(len(idx))].T).T[:, :3]
    return idx, xyz


def judge(run, idx, Eref):
    img = nib.load(f"{run}/E.nii")
    e = np.asarray(img.dataobj, dtype=np.float64)[..., 0, :]
    E = e[idx[:, 0], idx[:, 1], idx[:, 2]]
    check(np.isfinite(E).all(), f"{run}: E defined on every brain voxel")
    ne, nr = np.linalg.norm(E), np.linalg.norm(Eref)
    rdm = np.linalg.norm(E / ne - Eref / nr)
    mag = abs(math.log(ne / nr))
    print(f"{run}: RDM {rdm:.4f} MAG {mag:.4f} over {len(idx)} brain voxels")
    return rdm, mag


img = nib.load("native/E.nii")
check(img.shape == nib.load("petsc2/E.nii").shape and np.allclose(img.affine, nib.load("petsc2/E.nii").affine),
      "the PETSc run's E.nii has the native one's box")
idx, xyz = brain_points(img)
check(len(idx) > 100000, f"{len(idx)} brain voxels judged")
xyz.astype("<f8").tofile("points.f64")
el = [f"0,0,{R_OUT:g},{CAP_MM:g},{I:g}", f"0,0,{-R_OUT:g},{CAP_MM:g},{-I:g}"]
subprocess.run([REF_EVAL, RADII, SIGMA, *el, "points.f64", "eref.f64"], check=True)
Eref = np.fromfile("eref.f64", dtype="<f8").reshape(-1, 3)
check(len(Eref) == len(idx), f"the reference at {len(Eref)} of {len(idx)} points")

rn, mn = judge("native", idx, Eref)
rp, mp = judge("petsc2", idx, Eref)
# SimNIBS's acceptance, as test_solve_sphere_3shell asserts it for the native solver
check(rp < 0.1, f"PETSc, 2 ranks: RDM {rp:.4f} >= 0.1")
check(mp < math.log(1.1), f"PETSc, 2 ranks: MAG {mp:.4f} >= ln 1.1")
check(rn < 0.1 and mn < math.log(1.1), f"native: RDM {rn:.4f}, MAG {mn:.4f} outside the acceptance")
# the electrodes on the bare skin: the same outer half cells on rank 0 (from its box of the
# file) as natively, so the same V0
vn, vpetsc = (json.load(open(f"{r}/results.json"))["V0_V"] for r in ("native", "petsc2"))
check(abs(vpetsc - vn) <= 1e-6 * abs(vn), f"V0: PETSc {vpetsc} V, native {vn} V")
# the same solution: both solve to 1e-9, so the errors agree far below their size
check(abs(rp - rn) <= 1e-4 and abs(mp - mn) <= 1e-4,
      f"PETSc RDM {rp:.6f} MAG {mp:.6f} against the native {rn:.6f} / {mn:.6f}")
done()
