"""The Colin27 atlas (Analyze 7.5 .hdr/.img.gz, uint8, 181 x 217 x 181, 1 mm) reads, converts to
.vdb with data/tissues_colin27.tsv and back to NIfTI, keeping every label at the same RAS position
as nibabel (SPM convention: x = -i, the originator at 0 mm) puts it; `info --json` reports
the per-tissue voxel counts and volumes of the atlas as counted here with numpy."""
import gzip
import json
import os

import nibabel as nib
import numpy as np

from vptest import VP_SRC, check, check_near, done, need_data, vp

hdr = need_data("colin27/atlas.hdr")
img = need_data("colin27/atlas.img.gz")
tsv = os.path.join(VP_SRC, "data", "tissues_colin27.tsv")
raw = np.frombuffer(gzip.open(img).read(), np.uint8).reshape(181, 217, 181, order="F")
counts = np.bincount(raw.ravel(), minlength=10)

vp("convert", hdr, "colin.vdb", "--tissues", tsv)
info = json.loads(vp("info", "colin.vdb", "--json").stdout)
check(info["dims"] == [181, 217, 181], f"dims {info['dims']}")
check(info["spacing_mm"] == [1, 1, 1], f"spacing {info['spacing_mm']}")
# SPM originator (91, 127, 73) -> voxel (90, 126, 72) at 0 mm.
check(info["origin_mm"] == [-90, -126, -72], f"origin {info['origin_mm']}")
got = {t["id"]: t for t in info["tissues"]}
names = {1: "CSF", 2: "grey matter", 3: "white matter", 6: "skin", 7: "skull"}
for i in range(1, 10):
    check(got.get(i, {}).get("voxels") == int(counts[i]), f"label {i}: {got.get(i)} vs {counts[i]}")
    check_near(got.get(i, {}).get("volume_ml", -1), counts[i] / 1000.0, 1e-9, f"label {i} mL")
    if i in names:
        check(got[i]["name"] == names[i], f"name of {i}")
check(info["labelled_voxels"] == int((raw > 0).sum()), "labelled voxels")
# nibabel's reading, reordered onto RAS axes: the grid voxphantom keeps
hdr_img = nib.load(hdr)  # the header only: nibabel does not look for the .img.gz beside it
ref = nib.as_closest_canonical(nib.Spm2AnalyzeImage(raw, hdr_img.affine, hdr_img.header))
ras = np.asarray(ref.dataobj)
check(np.allclose(ref.affine[:3, 3], [-90, -126, -72]) and np.allclose(ref.affine[:3, :3], np.eye(3)),
      f"nibabel's canonical affine {ref.affine.tolist()}")
nz = np.argwhere(ras > 0)
bmin = (nz.min(0) - 0.5 + np.array([-90, -126, -72])).tolist()
bmax = (nz.max(0) + 0.5 + np.array([-90, -126, -72])).tolist()
check(info["bbox_mm"]["min"] == bmin and info["bbox_mm"]["max"] == bmax, f"bbox {info['bbox_mm']} vs {bmin} {bmax}")

vp("convert", "colin.vdb", "colin.nii.gz")
bk = nib.load("colin.nii.gz")
back = np.asarray(bk.dataobj)
check(np.allclose(bk.affine, ref.affine, atol=1e-4), f"affine {bk.affine.tolist()} vs nibabel's {ref.affine.tolist()}")
check(np.array_equal(back, ras), "atlas labels unchanged through .vdb and .nii.gz, at nibabel's RAS positions")
check(not np.array_equal(back, raw), "the x axis is mirrored against the file's voxel order (x = -i)")
size, dense = os.path.getsize("colin.vdb"), raw.size * 2
print(f"colin27 .vdb {size} bytes = {100.0 * size / dense:.1f}% of dense uint16 ({dense} bytes)")
text = vp("info", hdr, "--tissues", tsv).stdout
check("white matter" in text and "674777" in text.replace(",", ""), "text summary lists white matter")
done()
