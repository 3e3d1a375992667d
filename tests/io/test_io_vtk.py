"""VTK (python3-vtk9) reads our .vti (vtkXMLImageDataReader: RAS origin and spacing, UInt16 point
data "labels" and "regions") and .mha (vtkMetaImageReader: LPS, x and y reversed so that the
direction is the identity, see docs/formats.md) with the right values; and voxphantom reads
back .vti and .mha written by VTK (every data mode: ascii, inline base64, appended base64 and raw,
with and without zlib; point and cell data) and by itself, and a hand-made permuted MetaImage."""
import nibabel as nib
import numpy as np
import vtk
from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import iotest_data as D
from vptest import check, check_near, done, vp

lab, doc = D.write_with_meta("in")
D.write_tsv("t.tsv")
vp("convert", "in.nii.gz", "out.vti")
vp("convert", "in.nii.gz", "out.mha")


def read(reader, path):
    r = reader()
    r.SetFileName(path)
    r.Update()
    return r.GetOutput()


def volume(im, name=None):
    pd = im.GetPointData()
    arr = pd.GetArray(name) if name else pd.GetScalars()
    nx, ny, nz = im.GetDimensions()
    return vtk_to_numpy(arr).reshape(nz, ny, nx).transpose(2, 1, 0), arr.GetDataTypeAsString()


im = read(vtk.vtkXMLImageDataReader, "out.vti")
check(im.GetDimensions() == D.SHAPE, f"vti dims {im.GetDimensions()}")
for a in range(3):
    check_near(im.GetOrigin()[a], D.ORIGIN[a], 1e-9, f"vti origin {a}")
    check_near(im.GetSpacing()[a], D.SPACING[a], 1e-9, f"vti spacing {a}")
v, t = volume(im, "labels")
check(t == "unsigned short", f"vti type {t}")
check(np.array_equal(v, lab), "vti labels")
check(np.array_equal(volume(im, "regions")[0], D.regions(lab)), "vti regions")
# A labelled voxel's point sits at its RAS centre.
idx = np.argwhere(lab == 3)[0]
p = im.GetPoint(im.ComputePointId([int(c) for c in idx]))
for a in range(3):
    check_near(p[a], D.ORIGIN[a] + idx[a] * D.SPACING[a], 1e-9, f"vti point {a}")

m = read(vtk.vtkMetaImageReader, "out.mha")
check(m.GetDimensions() == D.SHAPE, f"mha dims {m.GetDimensions()}")
last = [D.ORIGIN[a] + (D.SHAPE[a] - 1) * D.SPACING[a] for a in range(3)]
lps_origin = (-last[0], -last[1], D.ORIGIN[2])
for a in range(3):
    check_near(m.GetOrigin()[a], lps_origin[a], 1e-9, f"mha LPS origin {a}")
    check_near(m.GetSpacing()[a], D.SPACING[a], 1e-9, f"mha spacing {a}")
mv, t = volume(m)
check(t == "unsigned short", f"mha type {t}")
check(np.array_equal(mv, lab[::-1, ::-1, :]), "mha labels (x, y reversed)")
hdr = open("out.mha", "rb").read(600).decode("latin-1")
check("TransformMatrix = 1 0 0 0 1 0 0 0 1" in hdr and "ElementType = MET_USHORT" in hdr, "mha header")

# A MetaImage from another writer (VTK's, identity direction): read as LPS and reoriented to RAS.
src = vtk.vtkImageData()
src.SetDimensions(*D.SHAPE)
src.SetSpacing(*D.SPACING)
src.SetOrigin(5.0, -7.5, 12.25)
arr = numpy_to_vtk(lab.transpose(2, 1, 0).ravel().copy(), deep=True, array_type=vtk.VTK_UNSIGNED_SHORT)
src.GetPointData().SetScalars(arr)
w = vtk.vtkMetaImageWriter()
w.SetFileName("vtk.mha")
w.SetInputData(src)
w.SetCompression(True)
w.Write()
vp("convert", "vtk.mha", "from_vtk.nii.gz", "--tissues", "t.tsv")
r = nib.load("from_vtk.nii.gz")
want = np.diag(list(D.SPACING) + [1.0])
want[:3, 3] = [-(5.0 + (D.SHAPE[0] - 1) * D.SPACING[0]), -(-7.5 + (D.SHAPE[1] - 1) * D.SPACING[1]), 12.25]
check(np.allclose(r.affine, want, atol=1e-4), f"affine of VTK's MetaImage in RAS\n{r.affine}")
check(np.array_equal(np.asarray(r.dataobj), lab[::-1, ::-1, :]), "VTK MetaImage labels reoriented to RAS")
# Our own .mha reads back to the same volume.
vp("convert", "out.mha", "back.nii", "--tissues", "t.tsv")
b = nib.load("back.nii")
check(np.array_equal(np.asarray(b.dataobj), lab) and np.allclose(b.affine, D.ras_affine(), atol=1e-4),
      ".mha -> .nii round trip")

# .vti written by VTK in every data mode, point data (voxel centres) and cell data (cell centres).
import itertools
for mode, z, cells in itertools.product(["ascii", "binary", "app64", "raw"], [False, True], [False, True]):
    if mode == "ascii" and z:
        continue  # VTK does not compress ascii data
    img = vtk.vtkImageData()
    org = (2.5, -3.0, 11.0)
    if cells:
        img.SetDimensions(D.SHAPE[0] + 1, D.SHAPE[1] + 1, D.SHAPE[2] + 1)
        img.SetOrigin(*[org[a] - 0.5 * D.SPACING[a] for a in range(3)])
    else:
        img.SetDimensions(*D.SHAPE)
        img.SetOrigin(*org)
    img.SetSpacing(*D.SPACING)
    arr = numpy_to_vtk(lab.transpose(2, 1, 0).ravel().astype(np.int32), deep=True, array_type=vtk.VTK_INT)
    arr.SetName("tissue")
    (img.GetCellData() if cells else img.GetPointData()).SetScalars(arr)
    wr = vtk.vtkXMLImageDataWriter()
    wr.SetInputData(img)
    wr.SetFileName("w.vti")
    if mode == "ascii":
        wr.SetDataModeToAscii()
    elif mode == "binary":
        wr.SetDataModeToBinary()
    else:
        wr.SetDataModeToAppended()
        wr.SetEncodeAppendedData(mode == "app64")
    if not z:
        wr.SetCompressorTypeToNone()
    wr.Write()
    vp("convert", "w.vti", "w.nii", "--tissues", "t.tsv")
    r = nib.load("w.nii")
    want = np.diag(list(D.SPACING) + [1.0])
    want[:3, 3] = org
    tag = f"VTK .vti {mode} zlib={z} cells={cells}"
    check(np.allclose(r.affine, want, atol=1e-5), f"{tag}: affine\n{r.affine}")
    check(np.array_equal(np.asarray(r.dataobj), lab), f"{tag}: labels")
# Our own .vti reads back with regions and the tissue table beside it.
vp("convert", "out.vti", "vti_back.vdb")
info = __import__("json").loads(vp("info", "vti_back.vdb", "--json").stdout)
check([t["name"] for t in info["tissues"]] == [t[1] for t in D.TISSUES], "tissue names through .vti + tissues.tsv")
check(sum(r["voxels"] for r in info["regions"]) == int((D.regions(lab) > 0).sum()), "regions through .vti")

# A hand-written MetaImage with permuted, flipped axes, big-endian MET_SHORT, uncompressed: our
# reader must agree with nibabel's reorientation of the same (LPS -> RAS) affine.
dims, sp, off = (6, 5, 4), (0.5, 1.25, 2.0), (3.0, -4.0, 7.5)
direction = [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]  # directions of the i, j, k axes (LPS)
rng = np.random.default_rng(7)
vol = rng.integers(0, 4, size=dims).astype(">i2")
hdr = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = True\n"
       "CompressedData = False\nTransformMatrix = " + " ".join(str(c) for d in direction for c in d) +
       "\nOffset = %g %g %g\nElementSpacing = %g %g %g\nDimSize = %d %d %d\n"
       "ElementType = MET_SHORT\nElementDataFile = LOCAL\n" % (off + sp + dims))
with open("perm.mha", "wb") as f:
    f.write(hdr.encode() + vol.transpose(2, 1, 0).tobytes())
lps = np.eye(4)
for a in range(3):
    lps[:3, a] = np.array(direction[a]) * sp[a]
lps[:3, 3] = off
ras = np.diag([-1.0, -1.0, 1.0, 1.0]) @ lps
canon = nib.as_closest_canonical(nib.Nifti1Image(vol.astype(np.uint16), ras))
D.write_tsv("t3.tsv", [(1, "a", (1, 1, 1), 1, "-", 1), (2, "b", (1, 1, 1), 1, "-", 1), (3, "c", (1, 1, 1), 1, "-", 1)])
vp("convert", "perm.mha", "perm.nii.gz", "--tissues", "t3.tsv")
p = nib.load("perm.nii.gz")
check(np.allclose(p.affine, canon.affine, atol=1e-5), f"permuted MetaImage affine\n{p.affine}\nvs\n{canon.affine}")
check(np.array_equal(np.asarray(p.dataobj), np.asarray(canon.dataobj)), "permuted MetaImage voxels")
done()
