"""NIfTI, MHA and VTI exports with eps_r and sigma maps: the maps read with nibabel and VTK must
hold, voxel by voxel, the properties of the labels at the frequency, on the labels' own geometry
(NIfTI affine to RAS mm; VTI origin/spacing in RAS mm; MHA in LPS with a flipping direction)."""
import nibabel as nib
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

from exportlib import Volume
from vptest import check, check_near, done, vp

FREQ = 64e6  # 1.5 T MRI
vol = Volume("vol.vdb")
nx, ny, nz = vol.dims
eps, sig = vol.maps(FREQ)


def rel(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-3)))


vp("export", "vol.vdb", "--to", "nifti", "--freq", "64MHz", "-o", "head.nii.gz")
lab = nib.load("head.nii.gz")
check((np.asarray(lab.dataobj) == vol.labels.transpose(2, 1, 0)).all(), "NIfTI labels")
for name, want in (("eps_r", eps), ("sigma", sig)):
    img = nib.load(f"head_{name}.nii.gz")
    d = np.asarray(img.dataobj)
    check(d.shape == (nx, ny, nz) and d.dtype == np.float32, f"{name}: {d.shape} {d.dtype}")
    check(rel(d, want.transpose(2, 1, 0)) < 1e-6, f"NIfTI {name} differs by {rel(d, want.transpose(2, 1, 0)):.3g}")
    check(np.allclose(img.affine, lab.affine, atol=1e-6), f"{name} affine equals the labels' affine")
    p = img.affine @ np.array([3, 4, 5, 1.0])
    check_near(float(np.abs(p[:3] - (vol.origin + np.array([3, 4, 5]) * vol.spacing)).max()), 0, 1e-6,
               f"{name} affine maps voxel (3,4,5) to its RAS centre")

vp("export", "vol.vdb", "--to", "vti", "--freq", "64MHz", "-o", "head.vti")
for name, want in (("eps_r", eps), ("sigma", sig)):
    r = vtk.vtkXMLImageDataReader()
    r.SetFileName(f"head_{name}.vti")
    r.Update()
    g = r.GetOutput()
    check(g.GetDimensions() == (nx, ny, nz), f"VTI {name} dims {g.GetDimensions()}")
    check_near(float(np.abs(np.array(g.GetOrigin()) - vol.origin).max()), 0, 1e-9, f"VTI {name} origin (RAS mm)")
    check_near(float(np.abs(np.array(g.GetSpacing()) - vol.spacing).max()), 0, 1e-9, f"VTI {name} spacing")
    arr = g.GetPointData().GetArray(name)
    d = vtk_to_numpy(arr).reshape(nz, ny, nx)
    check(rel(d, want) < 1e-6, f"VTI {name} differs by {rel(d, want):.3g}")

vp("export", "vol.vdb", "--to", "mha", "--freq", "64MHz", "-o", "head")
for name, want in (("eps_r", eps), ("sigma", sig)):
    r = vtk.vtkMetaImageReader()
    r.SetFileName(f"head_{name}.mha")
    r.Update()
    g = r.GetOutput()
    check(g.GetDimensions() == (nx, ny, nz), f"MHA {name} dims {g.GetDimensions()}")
    check_near(float(np.abs(np.array(g.GetSpacing()) - vol.spacing).max()), 0, 1e-9, f"MHA {name} spacing")
    # Stored as the label .mha: i and j reversed, so that the LPS Offset places every voxel.
    d = vtk_to_numpy(g.GetPointData().GetScalars()).reshape(nz, ny, nx)[:, ::-1, ::-1]
    check(rel(d, want) < 1e-6, f"MHA {name} differs by {rel(d, want):.3g}")
    last = vol.origin + (np.array([nx, ny, 1]) - 1) * vol.spacing
    check_near(float(np.abs(np.array(g.GetOrigin()) - last * np.array([-1, -1, 1])).max()), 0, 1e-9,
               f"MHA {name} Offset = LPS centre of voxel (nx-1, ny-1, 0)")
    lab = vtk.vtkMetaImageReader()
    lab.SetFileName("head.mha")
    lab.Update()
    lv = vtk_to_numpy(lab.GetOutput().GetPointData().GetScalars()).reshape(nz, ny, nx)[:, ::-1, ::-1]
    check((lv == vol.labels).all(), "MHA labels in the same layout")
    check(np.allclose(lab.GetOutput().GetOrigin(), g.GetOrigin()), "MHA map and labels share the Offset")
done()
