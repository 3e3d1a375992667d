"""The installed library as a user meets it: `cmake --install` into a temporary prefix, a small C
program compiled and linked through pkg-config alone, run, and its output file read back with
nibabel, and a PNG it writes (libpng) checked with oiiotool. The installed command loads
OpenImageIO's module (libvp_image_oiio.so) from the prefix when, and only when, an image is read
(writing PNGs needs no module); the PETSc backend's module (libvp_petsc.so) only for
`solve --backend petsc`, and with it missing that solve fails with one line naming it; OpenCV's
(libvp_segment_cv.so) for `segment`, which fails with one line without it; `info` loads no PETSc,
MPI, OpenCV, Qt or HDF5 library, and the HDF5 module (libvp_h5.so) is installed. Also: the installed headers are the public list (no solver internals, nothing that needs
nifti1_io.h or cJSON) and include only each other, and `nm -D` of libvoxphantom.so lists exactly
the functions and data those headers declare VP_API."""
import atexit
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

from vptest import check, done, loaded_objects, skip

build = sys.argv[1]
have_petsc = len(sys.argv) > 3 and sys.argv[3].upper() in ("ON", "TRUE", "1")
if len(sys.argv) > 2 and sys.argv[2].upper() in ("ON", "TRUE", "1"):
    skip("sanitizer build: a plain program cannot load the instrumented library (the plain build checks it)")
for tool in ["pkg-config", "cc", "nm", "oiiotool"]:
    if not shutil.which(tool):
        skip(f"{tool} not found")
try:
    import nibabel
    import numpy as np
except ImportError:
    skip("nibabel not installed")

# Outside the build tree: a program inside it may also load the build tree's modules.
prefix = tempfile.mkdtemp(prefix="vp-install-")
atexit.register(shutil.rmtree, prefix, True)
r = subprocess.run(["cmake", "--install", build, "--prefix", prefix], capture_output=True, text=True)
check(r.returncode == 0, f"cmake --install: {r.stderr}")
pcs = glob.glob(f"{prefix}/**/pkgconfig/voxphantom.pc", recursive=True)
check(len(pcs) == 1, f"one voxphantom.pc installed: {pcs}")
if not pcs:
    done()
env = dict(os.environ, PKG_CONFIG_PATH=os.path.dirname(pcs[0]))


def pkg(*args):
    p = subprocess.run(["pkg-config", *args, "voxphantom"], capture_output=True, text=True, env=env)
    check(p.returncode == 0, f"pkg-config {args}: {p.stderr}")
    return p.stdout.split()


incdir = [f[2:] for f in pkg("--cflags") if f.startswith("-I")][0]
libdir = pkg("--variable=libdir")[0]
headers = sorted(os.path.basename(h) for h in glob.glob(f"{incdir}/*.h"))
check(len(headers) >= 30, f"public headers installed: {headers}")
for internal in ["vp_mg.h", "vp_nifti_common.h", "vp_face_geom.h", "vp_montage_json.h", "vp_solve_json.h",
                 "decimate_internal.h", "vp_vdb.h", "vp_report.h"]:
    check(internal not in headers, f"{internal} is not installed")
declared = set()
for h in headers:
    text = open(f"{incdir}/{h}").read()
    for inc in re.findall(r'#include\s+"([^"]+)"', text):
        check(inc in headers, f"{h} includes {inc}, which is not installed")
    for inc in re.findall(r"#include\s+<([^>]+)>", text):
        check("nifti" not in inc and "cjson" not in inc and "openvdb" not in inc, f"{h} includes <{inc}>")
    # a line "VP_API TYPE NAME(..." or "extern VP_API TYPE NAME[..."
    for m in re.finditer(r"^(?:extern\s+)?VP_API\s+[^;(]*?\b([A-Za-z_]\w*)\s*[\[(]", text, re.M):
        declared.add(m.group(1))
check(len(declared) > 250, f"{len(declared)} VP_API declarations")

lib = os.path.realpath(f"{libdir}/libvoxphantom.so")
nm = subprocess.run(["nm", "-D", "--defined-only", lib], capture_output=True, text=True)
check(nm.returncode == 0, f"nm -D {lib}: {nm.stderr}")
exported = {l.split()[-1] for l in nm.stdout.splitlines() if len(l.split()) == 3 and l.split()[1] in "TDRBVW"}
exported = {s.split("@")[0] for s in exported}
ours = {s for s in exported if not s.startswith("_")}
check(ours == declared,
      f"exported but not declared VP_API: {sorted(ours - declared)[:20]}; declared but not exported: "
      f"{sorted(declared - ours)[:20]}")
foreign = sorted(s for s in exported if s.startswith("_Z"))
check(not foreign, f"{len(foreign)} C++ symbols exported, e.g. {foreign[:5]}")

# A user's program: every public header, a two-shell sphere phantom, written as NIfTI.
with open("user.c", "w") as f:
    for h in headers:
        f.write(f"#include <{h}>\n")
    f.write(r'''
#include <stdio.h>
int main(void)
{
    const double radii[2] = {20, 40}, sigma[2] = {0.3, 0.01};
    const char *const names[2] = {"core", "shell"};
    vp_labels v;
    if (vp_phantom_sphere(radii, sigma, names, 2, 2.0, &v) || vp_labels_write("sphere.nii.gz", &v)) {
        fprintf(stderr, "user: %s\n", vp_error_message());
        return 1;
    }
    for (int i = 0; i < v.tissues.n; i++) printf("%u %s\n", v.tissues.rows[i].id, v.tissues.rows[i].name);
    vp_labels_free(&v);
    /* a 4 x 2 RGB gradient written as PNG */
    unsigned char rgb[4 * 2 * 3];
    for (int i = 0; i < 4 * 2 * 3; i++) rgb[i] = (unsigned char)(10 * i);
    if (vp_image_write_rgb8("grad.png", 4, 2, rgb)) {
        fprintf(stderr, "user: %s\n", vp_error_message());
        return 1;
    }
    return 0;
}
''')
cc = ["cc", "-std=c17", "-Wall", "-Wextra", "-Werror", "user.c", "-o", "user", *pkg("--cflags"), *pkg("--libs"),
      f"-Wl,-rpath,{libdir}"]
r = subprocess.run(cc, capture_output=True, text=True)
check(r.returncode == 0, f"{' '.join(cc)}:\n{r.stderr}")
if r.returncode == 0:
    r = subprocess.run(["./user"], capture_output=True, text=True)
    check(r.returncode == 0, f"./user: {r.returncode} {r.stderr}")
    ids = {line.split()[1]: int(line.split()[0]) for line in r.stdout.splitlines()}
    check(set(ids) == {"core", "shell"}, f"tissues {ids}")
    if r.returncode == 0 and set(ids) == {"core", "shell"}:
        img = nibabel.load("sphere.nii.gz")
        a = np.asarray(img.dataobj)
        vox = abs(np.linalg.det(img.affine[:3, :3]))
        check(abs(vox - 8.0) < 1e-9, f"voxel volume {vox} mm^3")
        v_core = (a == ids["core"]).sum() * vox
        v_shell = (a == ids["shell"]).sum() * vox
        exact_core, exact_shell = 4 / 3 * np.pi * 20**3, 4 / 3 * np.pi * (40**3 - 20**3)
        check(abs(v_core / exact_core - 1) < 0.03, f"core volume {v_core:.0f} vs {exact_core:.0f} mm^3")
        check(abs(v_shell / exact_shell - 1) < 0.03, f"shell volume {v_shell:.0f} vs {exact_shell:.0f} mm^3")
    if r.returncode == 0:
        o = subprocess.run(["oiiotool", "--dumpdata:empty=1", "grad.png"], capture_output=True, text=True)
        vals = [int(x) for line in o.stdout.splitlines() if "Pixel (" in line
                for x in line.split(":", 1)[1].split("(")[0].split()]
        check(vals == [10 * i for i in range(24)], f"grad.png read back by oiiotool: {vals} {o.stderr}")


def loaded(args):
    """The shared objects the dynamic loader opened for the installed command."""
    p, objs = loaded_objects([f"{prefix}/bin/voxphantom", *args])
    check(p.returncode == 0, f"voxphantom {args}: {p.stderr}")
    return objs


def installed_module(name):
    """The installed libvp_NAME.so (LIBDIR/voxphantom/), or None after a failed check."""
    found = glob.glob(f"{prefix}/lib*/voxphantom/libvp_{name}.so") + glob.glob(f"{prefix}/lib/*/voxphantom/libvp_{name}.so")
    check(len(found) == 1, f"one installed libvp_{name}.so: {found}")
    return found[0] if len(found) == 1 else None


def fails_without(module, args, output):
    """With the installed module moved away, the command fails with one line naming it and
    writes nothing."""
    if not module:
        return
    os.rename(module, module + ".off")
    p = subprocess.run([f"{prefix}/bin/voxphantom", *args], capture_output=True, text=True)
    lines = p.stderr.strip().splitlines()
    check(p.returncode != 0 and len(lines) == 1 and os.path.basename(module) in lines[0],
          f"missing module: exit {p.returncode}, {p.stderr!r}")
    check(not os.path.exists(output), f"no partial output without the module ({output})")
    os.rename(module + ".off", module)


# The installed command: no OpenImageIO for a command that reads no image (PNGs are written with
# libpng, io/png_write.c); the prefix's module for one that reads them.
objs = info_objs = loaded(["info", "sphere.nii.gz"])
check(not any("OpenImageIO" in o or "vp_image_oiio" in o for o in objs),
      f"info loads no image library: {sorted(o for o in objs if 'Image' in o or 'vp_' in o)}")
shutil.rmtree("cryo", ignore_errors=True)
objs = loaded(["cryosim", "sphere.nii.gz", "-o", "cryo"])
check(not any("OpenImageIO" in o or "vp_image_oiio" in o for o in objs),
      f"cryosim writes its PNGs without the module: {sorted(o for o in objs if 'Image' in o or 'vp_' in o)}")
check(len(glob.glob("cryo/slice_*.png")) > 0, "cryosim wrote slices")
segment = ["segment", "--images", "cryo/slice_*.png", "--train", "cryo/slice_0020.png=cryo/truth_0020.png",
           "--tissues", "cryo/tissues.tsv", "-o"]
objs = loaded([*segment, "seg.vdb"])
mods = sorted(o for o in objs if "libvp_image_oiio" in o)
check(len(mods) >= 1 and all(os.path.realpath(m).startswith(os.path.realpath(prefix)) for m in mods),
      f"segment reads its slices through the installed module: {mods}")
mods = sorted(o for o in objs if "libvp_segment_cv" in o)
check(len(mods) == 1 and os.path.realpath(mods[0]).startswith(os.path.realpath(prefix)),
      f"segment runs OpenCV through the installed module: {mods}")
# Without its module an image reader fails with one line naming it; others still run.
fails_without(installed_module("image_oiio"), [*segment, "seg2.vdb"], "seg2.vdb")
fails_without(installed_module("segment_cv"), [*segment, "seg3.vdb"], "seg3.vdb")

# PETSc, MPI, OpenCV, Qt and HDF5 are in modules: a command that uses none of them loads none of them
heavy = re.compile(r"libpetsc|libmpi|libopen-(pal|rte)|libQt|libopencv|libhdf5|libvp_petsc|libvp_annot_window|"
                   r"libvp_segment_cv|libvp_h5\.so")
check(not any(heavy.search(o) for o in info_objs),
      f"info loads no PETSc, OpenCV, Qt or HDF5: {sorted(o for o in info_objs if heavy.search(o))}")
check(installed_module("annot_window"), "the annotate window's module is installed")
check(installed_module("h5"), "the HDF5 module is installed")
if have_petsc:
    shutil.rmtree("ps", ignore_errors=True)
    r = subprocess.run([f"{prefix}/bin/voxphantom", "phantom", "sphere", "--res", "6", "-o", "s6.vdb", "-q"],
                       capture_output=True, text=True)
    check(r.returncode == 0, f"phantom sphere: {r.stderr}")
    solve = ["solve", "s6.vdb", "--anode", "C3", "--cathode", "Fp2", "--no-png", "--fields", "none", "--backend", "petsc"]
    objs = loaded([*solve, "--output", "ps"])
    mods = sorted(o for o in objs if o.endswith("/libvp_petsc.so"))
    check(len(mods) == 1 and os.path.realpath(mods[0]).startswith(os.path.realpath(prefix)),
          f"solve --backend petsc loads the installed module: {mods}")
    check(os.path.exists("ps/results.json"), "the installed PETSc backend solved")
    fails_without(installed_module("petsc"), [*solve, "--output", "ps2"], "ps2")
done()
