"""nibabel reads the NIfTI voxphantom writes: uint16 labels, the RAS affine (anisotropic, non-zero
origin) in both qform and sform, mm units, intent LABEL, per-label counts, the JSON extension,
the regions file and the ITK-SNAP / Slicer sidecars. Also voxphantom reads a nibabel file with a
flipped (LAS) affine and puts every label at the same world position."""
import json

import nibabel as nib
import numpy as np

import iotest_data as D
from vptest import check, check_near, done, vp

lab, doc = D.write_with_meta("in")
vp("convert", "in.nii.gz", "mid.vdb")
vp("convert", "mid.vdb", "out.nii.gz")

im = nib.load("out.nii.gz")
h = im.header
check(im.get_data_dtype() == np.uint16, f"dtype {im.get_data_dtype()}")
check(im.shape == D.SHAPE, f"shape {im.shape}")
check(np.allclose(im.affine, D.ras_affine(), atol=1e-5), f"affine\n{im.affine}")
check(np.allclose(h.get_qform(), D.ras_affine(), atol=1e-5), f"qform\n{h.get_qform()}")
check(np.allclose(h.get_sform(), D.ras_affine(), atol=1e-5), f"sform\n{h.get_sform()}")
check(int(h["qform_code"]) > 0 and int(h["sform_code"]) > 0, "qform_code and sform_code set")
check(h.get_xyzt_units()[0] == "mm", f"units {h.get_xyzt_units()}")
check(int(h["intent_code"]) == 1002, f"intent {h['intent_code']} (NIFTI_INTENT_LABEL = 1002)")
out = np.asarray(im.dataobj)
check(np.array_equal(out, lab), "labels bit-exact after nii.gz -> vdb -> nii.gz")
for t in D.TISSUES:
    check(int((out == t[0]).sum()) == int((lab == t[0]).sum()), f"count of label {t[0]}")

ext = [e for e in h.extensions if e.get_code() == 6]
check(len(ext) == 1, "one comment extension")
meta = json.loads(ext[0].get_content().rstrip(b"\0"))
check(meta.get("voxphantom") == 1, "voxphantom JSON document")
check([t["name"] for t in meta["tissues"]] == [t[1] for t in D.TISSUES], f"tissue names {meta['tissues']}")
check_near(meta["tissues"][3]["conductivity"], 1.65, 1e-12, "CSF conductivity")
check({l["name"]: l["xyz_mm"] for l in meta["landmarks"]} == {l["name"]: l["xyz_mm"] for l in doc["landmarks"]},
      "landmarks")
check(meta["grid"]["origin_mm"] == list(D.ORIGIN) and meta["grid"]["spacing_mm"] == list(D.SPACING),
      f"exact grid {meta['grid']}")
check(meta.get("regions_file") == "out_regions.nii.gz", f"regions_file {meta.get('regions_file')}")
check(meta.get("provenance") == doc["provenance"], "provenance")

reg = nib.load("out_regions.nii.gz")
check(np.array_equal(np.asarray(reg.dataobj), D.regions(lab)), "regions layer bit-exact")
check(np.allclose(reg.affine, D.ras_affine(), atol=1e-5), "regions affine")

snap = [l for l in open("out.label.txt") if not l.startswith("#")]
rows = {int(l.split()[0]): l for l in snap}
check(set(rows) == {0, 1, 2, 3, 7}, f"ITK-SNAP ids {sorted(rows)}")
check(rows[3].split()[1:4] == ["160", "160", "160"] and '"grey matter"' in rows[3], f"ITK-SNAP row {rows[3]!r}")
ctbl = {int(l.split()[0]): l.split() for l in open("out.ctbl") if not l.startswith("#")}
check(ctbl[7] == ["7", "CSF", "85", "170", "255", "255"], f"Slicer row {ctbl.get(7)}")
check(ctbl[3][1] == "grey_matter", "Slicer names without spaces")

# A file from another tool with a flipped x axis (LAS): same labels at the same world positions.
aff = D.ras_affine()
aff[0, 0] = -D.SPACING[0]
aff[0, 3] = D.ORIGIN[0] + (D.SHAPE[0] - 1) * D.SPACING[0]
D.write_nifti("las.nii.gz", lab[::-1, :, :].copy(), aff)
D.write_tsv("t.tsv")
vp("convert", "las.nii.gz", "las_ras.nii", "--tissues", "t.tsv")
r = nib.load("las_ras.nii")
check(np.allclose(r.affine, D.ras_affine(), atol=1e-4), f"reoriented affine\n{r.affine}")
check(np.array_equal(np.asarray(r.dataobj), lab), "reoriented labels")
done()
