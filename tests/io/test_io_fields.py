"""Debian's pyopenvdb reads the float (FloatGrid) and vec3 (Vec3SGrid) fields voxphantom writes,
with NaN voxels inactive and indexToWorld at voxel centres; nibabel reads the NIfTI scalar and
5-D vector images (intent VECTOR) with the right affine and values."""
import subprocess
import sys

import nibabel as nib
import numpy as np

from vptest import check, check_near, done, need_module

subprocess.run([sys.argv[1]], check=True)
dims, sp, org = (9, 7, 5), (0.5, 1.5, 2.0), (-10.0, 20.0, 3.25)
i, j, k = np.meshgrid(*[np.arange(n) for n in dims], indexing="ij")
x, y, z = (org[a] + (i, j, k)[a] * sp[a] for a in range(3))
phi = (x + 2 * y - 3 * z).astype(np.float32)
phi[0] = np.nan
E = np.stack([1.0 * (i + 1), -2.0 * (i + 1), 0.5 * (i + 1)], axis=-1).astype(np.float32)

vdb = need_module("pyopenvdb", "python3-openvdb")
g = vdb.read("fields.vdb", "phi")
check(g.valueTypeName == "float", f"phi type {g.valueTypeName}")
check(g.activeVoxelCount() == int(np.isfinite(phi).sum()), f"active {g.activeVoxelCount()}")
check(g.metadata.get("units") == "V", f"units {g.metadata.get('units')}")
a = np.zeros(dims, np.float32)
g.copyToArray(a, ijk=(0, 0, 0))
fin = np.isfinite(phi)
check(np.allclose(a[fin], phi[fin], rtol=0, atol=1e-4), "phi values")
acc = g.getConstAccessor()
check(not acc.isValueOn((0, 3, 2)), "NaN voxel inactive")
w = g.transform.indexToWorld((3, 4, 2))
for d in range(3):
    check_near(w[d], org[d] + (3, 4, 2)[d] * sp[d], 1e-9, f"indexToWorld axis {d}")
ge = vdb.read("fields.vdb", "E")
check(ge.valueTypeName == "vec3s", f"E type {ge.valueTypeName}")
b = np.zeros(dims + (3,), np.float32)
ge.copyToArray(b, ijk=(0, 0, 0))
check(np.allclose(b, E, atol=1e-6), "E values")
check(ge.metadata.get("units") == "V/m", "E units")

aff = np.diag(list(sp) + [1.0])
aff[:3, 3] = org
p = nib.load("phi.nii.gz")
check(p.shape == dims and p.get_data_dtype() == np.float32, f"phi.nii.gz {p.shape} {p.get_data_dtype()}")
check(np.allclose(p.affine, aff, atol=1e-5), "phi affine")
pd = np.asarray(p.dataobj)
check(np.allclose(pd[fin], phi[fin], atol=1e-4) and np.isnan(pd[0]).all(), "phi NIfTI values, NaN kept")
e = nib.load("E.nii")
check(e.shape == dims + (1, 3), f"E.nii shape {e.shape}")
check(int(e.header["intent_code"]) == 1007, f"intent {e.header['intent_code']} (VECTOR = 1007)")
check(np.allclose(np.asarray(e.dataobj)[:, :, :, 0, :], E), "E NIfTI values")
check(np.allclose(e.affine, aff, atol=1e-5), "E affine")
done()
