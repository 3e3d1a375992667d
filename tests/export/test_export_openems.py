"""openEMS export read back by the real openEMS binary (Debian's openEMS 0.0.35): its material
dump (--debug-material --no-simulation) must show, on every interior mesh edge, the average of
eps_r and kappa of the four voxels around that edge, as openEMS averages materials, computed here
from the known labels and an independent Gabriel 1996 evaluation. The DiscMaterial HDF5 is also
checked with h5py the way CSXCAD's CSPropDiscMaterial::ReadHDF5 and GetWeightingPos read it."""
import os
import subprocess
import xml.etree.ElementTree as ET

import h5py
import numpy as np
from exportlib import Volume, openems_dump_errors
from vptest import check, check_near, done, need_program, vp

FREQ = 900e6
# CSXCAD 0.6.2 (Debian 12) compares a 64-bit HDF5 type id with an int and rejects every
# DiscMaterial file ("ReadDataSet: Error, unknown data type"; thliebig/CSXCAD issue #21).
CSXCAD_HID_BUG = "ReadDataSet: Error, unknown data type"

need_program("openEMS", "openems")
vol = Volume("vol.vdb")
nx, ny, nz = vol.dims
eps, sig = vol.maps(FREQ)


def lines_mm(a):
    n = vol.dims[a]
    return vol.origin[a] + (np.arange(n + 1) - 0.5) * vol.spacing[a]


def run_openems(xml):
    for f in os.listdir("."):
        if f.startswith("material_dump"):
            os.remove(f)
    r = subprocess.run(["openEMS", xml, "--debug-material", "--no-simulation"], capture_output=True, text=True,
                       timeout=120)
    return r.stdout + r.stderr


def check_dump(what):
    """The dump's per-edge eps and kappa against our labels and properties."""
    dims, xs, errs, arrays = openems_dump_errors("material_dump.vtr", eps, sig)
    check(dims == (nx + 1, ny + 1, nz + 1), f"{what}: dump dims {dims}")
    check_near(float(np.abs(xs - lines_mm(0) * 1e-3).max()), 0.0, 1e-9, f"{what}: x mesh lines (m)")
    for name, worst in errs.items():
        print(f"{what}: {name} worst relative difference over all interior edges {worst:.2e}")
        check(worst < 1e-5, f"{what}: openEMS {name} differs from our labels/properties by {worst:.3g}")
    # At probe voxels deep inside each tissue the value is the tissue's own.
    for tid, (e, s) in vol.props(FREQ).items():
        inner = np.argwhere(vol.labels == tid)
        for k, j, i in inner[:: max(1, len(inner) // 5)]:
            if 0 < k < nz - 1 and 0 < j < ny - 1 and 0 < i < nx - 1 and \
                    (vol.labels[k - 1:k + 2, j - 1:j + 2, i - 1:i + 2] == tid).all():
                for name, want in (("epsilon", e), ("kappa", s)):
                    check_near(float(arrays[name][k, j, i, 0]), want, 1e-5 * max(want, 1),
                               f"{what}: {name} at probe voxel {(i, j, k)} tissue {tid}")


# 1. Material boxes: any openEMS reads them.
vp("export", "vol.vdb", "--to", "openems", "--boxes", "--freq", "900MHz", "-o", "boxes.xml")
log = run_openems("boxes.xml")
check("Error" not in log, f"openEMS reported an error on boxes.xml:\n{log}")
check(os.path.exists("material_dump.vtr"), "openEMS wrote no material dump for boxes.xml")
if os.path.exists("material_dump.vtr"):
    check_dump("boxes")

# 2. DiscMaterial: the XML and the HDF5 file.
vp("export", "vol.vdb", "--to", "openems", "--freq", "900MHz", "-o", "disc")
root = ET.parse("disc.xml").getroot()
dm = root.find(".//DiscMaterial")
check(dm is not None and dm.get("File") == "disc.h5" and dm.get("Type") == "0", "DiscMaterial File/Type attributes")
grid = root.find(".//RectilinearGrid")
check(grid.get("DeltaUnit") == "0.001", "DeltaUnit mm")
for a, tag in enumerate(("XLines", "YLines", "ZLines")):
    got = np.array([float(x) for x in grid.find(tag).text.split(",")])
    check_near(float(np.abs(got - lines_mm(a)).max()), 0.0, 1e-9, f"{tag} are the voxel faces")

with h5py.File("disc.h5", "r") as f:
    check(float(f.attrs["Version"]) >= 2.0, "root attribute Version >= 2")
    d = f["DiscData"]
    check(d.dtype == np.uint8 and d.shape == (nz, ny, nx), f"DiscData uint8 (nz,ny,nx) x fastest: {d.dtype} {d.shape}")
    n = int(d.attrs["DB_Size"])
    idx = vol.index_of_id()
    check(n == len(idx), f"DB_Size {n}")
    mesh = [f["mesh/x"][()], f["mesh/y"][()], f["mesh/z"][()]]
    for a in range(3):
        check_near(float(np.abs(mesh[a] - lines_mm(a)).max()), 0.0, 1e-9, f"mesh axis {a}")
    check(np.prod([len(m) - 1 for m in mesh]) == d.size, "cells = (lines-1) product, as ReadHDF5 requires")
    data = d[()]
    attrs = {k: np.asarray(d.attrs[k], dtype=float) for k in ("epsR", "kappa", "mueR", "sigma", "density")}
    for k, a in attrs.items():
        check(a.shape == (n,), f"attribute {k} has DB_Size entries")
    # GetWeightingPos: the cell of a point is found from the mesh lines; pos = x + y*nx + z*nx*ny.
    centres = [vol.origin[a] + np.arange(vol.dims[a]) * vol.spacing[a] for a in range(3)]
    cell = [np.searchsorted(mesh[a], centres[a], side="right") - 1 for a in range(3)]
    check(all((cell[a] == np.arange(vol.dims[a])).all() for a in range(3)), "voxel centres fall in their own cells")
    flat = data.reshape(-1)
    pos = (cell[0][None, None, :] + cell[1][None, :, None] * nx + cell[2][:, None, None] * nx * ny)
    db = flat[pos]
    want_idx = np.vectorize(idx.get)(vol.labels)
    check((db == want_idx).all(), f"{int((db != want_idx).sum())} voxels have the wrong material index")
    for tid, (e, s) in vol.props(FREQ).items():
        check_near(float(attrs["epsR"][idx[tid]]), e, 1e-5 * e, f"epsR of tissue {tid}")
        check_near(float(attrs["kappa"][idx[tid]]), s, 1e-5 * max(s, 1e-3), f"kappa of tissue {tid}")
    check((attrs["mueR"] == 1).all() and (attrs["sigma"] == 0).all(), "mueR 1, magnetic sigma 0")

# The default export also writes disc_boxes.xml, the boxes model every openEMS reads.
check(os.path.exists("disc_boxes.xml"), "the default export writes disc_boxes.xml")
log = run_openems("disc_boxes.xml")
check("Error" not in log and "Unknown Property" not in log, f"openEMS reported an error on disc_boxes.xml:\n{log}")
check_dump("default export, _boxes.xml")
log = run_openems("disc.xml")
if CSXCAD_HID_BUG in log:
    # Debian 12's CSXCAD 0.6.2 (hid_t truncated to int, fixed upstream): it drops the property and
    # goes on with vacuum everywhere, exit code 0. That silent failure is why docs/formats.md
    # sends its users to --boxes; check that it is still exactly that, so a fixed openEMS (which
    # takes the branch below) or a new failure mode is noticed.
    print("this openEMS cannot read DiscMaterial files (CSXCAD's ReadDataSet hid_t bug): checking its failure mode")
    check("Unknown Property" in log, f"the dropped DiscMaterial shows as 'Unknown Property':\n{log}")
    check(os.path.exists("material_dump.vtr"), "openEMS went on and dumped the materials")
    if os.path.exists("material_dump.vtr"):
        _, _, _, arrays = openems_dump_errors("material_dump.vtr", eps, sig)
        check(np.allclose(arrays["epsilon"], 1) and np.allclose(arrays["kappa"], 0),
              "with the DiscMaterial dropped the whole model is vacuum (eps 1, kappa 0)")
else:
    check("Error" not in log and "Unknown Property" not in log, f"openEMS reported an error on disc.xml:\n{log}")
    check_dump("DiscMaterial")
done()
