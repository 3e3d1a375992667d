"""What the dynamic loader opens for the commands that need neither PETSc, a window, an HDF5 file
nor OpenCV: `--help`, `info`, `phantom` and a native `solve` load no PETSc, MPI, OpenCV (core,
imgproc, HighGUI), Qt or HDF5 library, and not the modules that hold them (libvp_petsc.so,
libvp_annot_window.so, libvp_h5.so, libvp_segment_cv.so: core/vp_module.h); judged by the loader
itself (LD_DEBUG=files lists every object it opens, at start-up and by dlopen). An HDF5 export
(gprMax), a leadfield written and one read back (leadfield-eval) load the build tree's libvp_h5.so
and HDF5, and write their files; a segmentation of cryosim's sections loads libvp_segment_cv.so
and OpenCV and writes its label volume. With
the PETSc backend built (argv[1] ON), `solve --backend petsc` (one process, MPI's singleton
start) loads the build tree's libvp_petsc.so and PETSc, and gives the native solve's V0 (both to
a relative residual of 1e-10); not in a sanitizer build, where MPI is not run (test_solve_petsc)."""
import json
import os
import re
import shutil
import sys

from vptest import VP_BIN, check, done, loaded_objects

HAVE_PETSC = len(sys.argv) > 1 and sys.argv[1].upper() in ("ON", "TRUE", "1") and os.environ.get("VP_SANITIZED") != "1"
HEAVY = re.compile(r"libpetsc|libmpi|libopen-(pal|rte)|libQt|libopencv|libgtk|libvp_petsc|libvp_annot_window|"
                   r"libhdf5|libvp_h5\.so|libvp_segment_cv")
ENV = {"OMP_NUM_THREADS": "1"}
TOL = ["--tol", "1e-10", "--max-iter", "1000", "--no-png", "--fields", "none"]


def run(*args):
    p, objs = loaded_objects([VP_BIN, *args], env=ENV)
    check(p.returncode == 0, f"voxphantom {' '.join(map(str, args))}: exit {p.returncode}: {p.stderr.strip()[-300:]}")
    check(len(objs) > 10, f"the loader's list was read ({len(objs)} objects)")
    return objs


def v0(folder):
    with open(f"{folder}/results.json") as f:
        return json.load(f)["V0_V"]


def loads_module(args, module, lib, outputs):
    """voxphantom args works, loads the build tree's libvp_MODULE.so and a library matching lib,
    and writes outputs, each an HDF5 file (its signature) or, named otherwise, any."""
    objs = run(*args)
    mods = sorted(o for o in objs if o.endswith(f"/libvp_{module}.so"))
    check(len(mods) == 1 and "/modules/" in mods[0], f"voxphantom {args[0]} loads the build tree's module: {mods}")
    check(any(re.search(lib, o) for o in objs), f"voxphantom {args[0]} loads {lib}")
    for out in outputs:
        if out.endswith(".h5"):
            with open(out, "rb") as f:
                check(f.read(8) == b"\x89HDF\r\n\x1a\n", f"{out} is an HDF5 file")
        else:
            check(os.path.exists(out), f"voxphantom {args[0]} wrote {out}")


sphere = ["phantom", "sphere", "--radii", "85,90,95", "--sigma", "1,0.01,1", "--res", "6", "-o", "s6.vdb", "-q"]
solve = ["solve", "s6.vdb", "--anode", "C3", "--cathode", "Fp2", *TOL]
for args in (["--help"], ["info", "--help"], sphere, ["info", "s6.vdb"], [*solve, "--output", "native"]):
    heavy = sorted(o for o in run(*args) if HEAVY.search(o))
    check(not heavy, f"voxphantom {' '.join(args)} loads none of PETSc, MPI, OpenCV, Qt, HDF5: {heavy[:6]}")
native = v0("native")
check(0.05 < native < 1, f"the native solve's V0 {native} V")

# (the head: the sphere's tissues have no dielectric properties)
run("phantom", "head", "--res", "8", "-o", "h8.vdb", "-q")
loads_module(["export", "h8.vdb", "--to", "gprmax", "--freq", "1GHz", "-o", "g.h5"], "h5", r"libhdf5",
             ["g.h5", "g_materials.txt"])
loads_module(["leadfield", "s6.vdb", "--electrodes", "C3,Fp2", "--reference", "Cz", *TOL[:4], "-o", "lf.h5"], "h5",
             r"libhdf5", ["lf.h5"])
json.dump({"bc": "current", "electrodes": [{"name": "a", "position": "C3", "current": "1mA"},
                                           {"name": "b", "position": "Fp2", "current": "-1mA"}]}, open("m.json", "w"))
loads_module(["leadfield-eval", "lf.h5", "--montage", "m.json", "-o", "ev"], "h5", r"libhdf5", ["ev"])
shutil.rmtree("cryo", ignore_errors=True)  # a run before
run("cryosim", "s6.vdb", "-o", "cryo", "-q")
loads_module(["segment", "--images", "cryo/slice_*.png", "--train", "cryo/slice_0015.png=cryo/truth_0015.png",
              "--tissues", "cryo/tissues.tsv", "-o", "seg.vdb"], "segment_cv", r"libopencv_imgproc", ["seg.vdb"])

if HAVE_PETSC:
    objs = run(*solve, "--output", "petsc", "--backend", "petsc")
    mods = sorted(o for o in objs if o.endswith("/libvp_petsc.so"))
    check(len(mods) == 1 and "/modules/" in mods[0], f"--backend petsc loads the build tree's module: {mods}")
    check(any("libpetsc" in o for o in objs), "--backend petsc loads PETSc")
    check(abs(v0("petsc") / native - 1) < 1e-6, f"PETSc's V0 {v0('petsc')} V vs native {native} V")
done()
