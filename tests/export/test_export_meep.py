"""MEEP export: eps_r and sigma arrays read with h5py against the labels and an independent
Gabriel 1996 evaluation, then loaded into Debian's python3-meep by examples/meep/load_phantom.py
(a 6 x 6 x 5 voxel block, a few time steps): MEEP's own material at each voxel centre must have
our eps_r, and MEEP's complex permittivity of that medium at the export frequency our sigma."""
import os
import subprocess
import sys

import h5py
import numpy as np

from exportlib import EPS0, Volume
from vptest import check, check_near, done, need_module, vp

FREQ = 900e6
vol = Volume("vol.vdb")
nx, ny, nz = vol.dims
vp("export", "vol.vdb", "--to", "meep", "--freq", "900MHz", "-o", "head.h5")
eps, sig = vol.maps(FREQ)
with h5py.File("head.h5", "r") as f:
    for name, want in (("eps_r", eps), ("sigma", sig)):
        d = f[name]
        check(d.shape == (nx, ny, nz), f"{name} shape {d.shape} is (nx, ny, nz)")
        err = float(np.max(np.abs(d[()] - want.transpose(2, 1, 0)) / np.maximum(want.transpose(2, 1, 0), 1e-3)))
        check(err < 1e-9, f"{name} differs from the labels' properties by {err:.3g}")
    check((f["labels"][()] == vol.labels.transpose(2, 1, 0)).all(), "labels array")
    check_near(float(np.abs(np.asarray(f.attrs["spacing_mm"]) - vol.spacing).max()), 0, 1e-12, "spacing_mm")
    check_near(float(np.abs(np.asarray(f.attrs["origin_mm"]) - vol.origin).max()), 0, 1e-12, "origin_mm")
    check_near(float(f.attrs["frequency_Hz"]), FREQ, 0, "frequency_Hz")

mp = need_module("meep", "python3-meep")
sys.path.insert(0, os.path.join(os.environ["VP_SRC"], "examples", "meep"))
from load_phantom import A_M, C0, Phantom  # noqa: E402

# The example as a user runs it, on a small block.
r = subprocess.run([sys.executable, os.path.join(os.environ["VP_SRC"], "examples/meep/load_phantom.py"), "head.h5",
                    "--region", "8:14,6:12,4:9", "--steps", "5", "--resolution", "2"], capture_output=True, text=True)
check(r.returncode == 0 and "5 steps" in r.stdout, f"example failed: {r.stdout[-500:]} {r.stderr[-1500:]}")

region = [(8, 14), (6, 12), (4, 9)]
ph = Phantom("head.h5", region)
sim = ph.simulation(2.0)
sim.init_sim()
for _ in range(5):
    sim.fields.step()
fm = FREQ * A_M / C0
seen = set()
for k in range(*region[2]):
    for j in range(*region[1]):
        for i in range(*region[0]):
            tid = int(vol.labels[k, j, i])
            p = vol.origin + np.array([i, j, k]) * vol.spacing - ph.centre_mm
            e = sim.get_epsilon_point(mp.Vector3(*p), frequency=fm)
            check_near(e.real, eps[k, j, i], 1e-9 * eps[k, j, i], f"MEEP eps at voxel {(i, j, k)}")
            if tid not in seen:
                seen.add(tid)
                med = ph.medium(mp.Vector3(*p))
                ec = complex(np.asarray(med.epsilon(fm))[0, 0])
                s = ec.imag * 2 * np.pi * FREQ * EPS0
                check_near(ec.real, eps[k, j, i], 1e-9 * eps[k, j, i], f"MEEP medium eps_r, tissue {tid}")
                check_near(s, sig[k, j, i], 1e-6 * max(sig[k, j, i], 1e-3), f"MEEP medium sigma, tissue {tid}")
check(len(seen) >= 3, f"the block holds {len(seen)} tissues; want several")
ez = sim.get_array(component=mp.Ez, center=mp.Vector3(), size=mp.Vector3(*ph.size_mm))
check(np.isfinite(ez).all() and np.abs(ez).max() > 0, "fields after 5 steps are finite and non-zero")
done()
