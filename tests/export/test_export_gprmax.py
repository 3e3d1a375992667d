"""gprMax export read with h5py: /data int16 of shape (nx, ny, nz) holding the material index of
every voxel, root attribute dx_dy_dz in metres, and the materials file's #material lines (eps_r
sigma mu_r sigma_m name) in index order with the Gabriel 1996 values at the export frequency."""
import h5py
import numpy as np

from exportlib import Volume
from vptest import check, check_near, done, vp

FREQ = 2.45e9
vol = Volume("vol.vdb")
nx, ny, nz = vol.dims
vp("export", "vol.vdb", "--to", "gprmax", "--freq", "2.45GHz", "-o", "head.h5")
idx = vol.index_of_id()
with h5py.File("head.h5", "r") as f:
    d = f["data"]
    check(d.dtype == np.int16 and d.shape == (nx, ny, nz), f"/data int16 (nx,ny,nz): {d.dtype} {d.shape}")
    dxdydz = np.asarray(f.attrs["dx_dy_dz"], dtype=float)
    check_near(float(np.abs(dxdydz - vol.spacing * 1e-3).max()), 0.0, 1e-12, f"dx_dy_dz {dxdydz} m")
    want = np.vectorize(idx.get)(vol.labels).transpose(2, 1, 0)  # [k,j,i] -> [i,j,k]
    got = d[()]
    check((got == want).all(), f"{int((got != want).sum())} voxels carry the wrong material index")

lines = [l.split() for l in open("head_materials.txt") if l.strip()]
check(len(lines) == len(idx), f"{len(lines)} #material lines for {len(idx)} indices")
check(all(l[0] == "#material:" and len(l) == 6 for l in lines), "every line is '#material: er sigma mur sigm name'")
props = vol.props(FREQ)
for tid, n in idx.items():
    e, s = props[tid]
    l = lines[n]
    check_near(float(l[1]), e, 1e-6 * e, f"eps_r of index {n}")
    check_near(float(l[2]), s, 1e-6 * max(s, 1e-3), f"sigma of index {n}")
    check(float(l[3]) == 1.0 and float(l[4]) == 0.0, f"mu_r 1, sigma_m 0 at index {n}")
    if tid:
        check(l[5] == vol.tissues[tid]["name"].replace(" ", "_"), f"name of index {n}: {l[5]}")
check(len({l[5] for l in lines}) == len(lines), "material names are unique")
done()
