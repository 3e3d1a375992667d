"""What the dynamic loader opens for the commands that need neither PETSc nor a window: `--help`,
`info`, `phantom` and a native `solve` load no PETSc, MPI, OpenCV HighGUI or Qt library, and not
the modules that hold them (libvp_petsc.so, libvp_annot_window.so: core/vp_module.h); judged by
the loader itself (LD_DEBUG=files lists every object it opens, at start-up and by dlopen). With
the PETSc backend built (argv[1] ON), `solve --backend petsc` (one process, MPI's singleton
start) loads the build tree's libvp_petsc.so and PETSc, and gives the native solve's V0 (both to
a relative residual of 1e-10); not in a sanitizer build, where MPI is not run (test_solve_petsc)."""
import json
import os
import re
import sys

from vptest import VP_BIN, check, done, loaded_objects

HAVE_PETSC = len(sys.argv) > 1 and sys.argv[1].upper() in ("ON", "TRUE", "1") and os.environ.get("VP_SANITIZED") != "1"
HEAVY = re.compile(r"libpetsc|libmpi|libopen-(pal|rte)|libQt|opencv_highgui|libgtk|libvp_petsc|libvp_annot_window")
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


sphere = ["phantom", "sphere", "--radii", "85,90,95", "--sigma", "1,0.01,1", "--res", "6", "-o", "s6.vdb", "-q"]
solve = ["solve", "s6.vdb", "--anode", "C3", "--cathode", "Fp2", *TOL]
for args in (["--help"], ["info", "--help"], sphere, ["info", "s6.vdb"], [*solve, "--output", "native"]):
    heavy = sorted(o for o in run(*args) if HEAVY.search(o))
    check(not heavy, f"voxphantom {' '.join(args)} loads none of PETSc, MPI, HighGUI, Qt: {heavy[:6]}")
native = v0("native")
check(0.05 < native < 1, f"the native solve's V0 {native} V")

if HAVE_PETSC:
    objs = run(*solve, "--output", "petsc", "--backend", "petsc")
    mods = sorted(o for o in objs if o.endswith("/libvp_petsc.so"))
    check(len(mods) == 1 and "/modules/" in mods[0], f"--backend petsc loads the build tree's module: {mods}")
    check(any("libpetsc" in o for o in objs), "--backend petsc loads PETSc")
    check(abs(v0("petsc") / native - 1) < 1e-6, f"PETSc's V0 {v0('petsc')} V vs native {native} V")
done()
