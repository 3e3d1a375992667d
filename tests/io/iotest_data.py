"""Small label volumes for the io tests, made with nibabel (not with voxphantom), so that the
tests also check that voxphantom reads NIfTI written by another tool."""
import json

import nibabel as nib
import numpy as np

SHAPE = (21, 17, 13)
SPACING = (1.25, 0.8, 2.0)
ORIGIN = (-31.3, 17.125, -40.0625)  # RAS mm of the centre of voxel 0
TISSUES = [(1, "skin", (255, 200, 170), 0.465, "SkinWet", 1),
           (2, "skull", (230, 220, 190), 0.01, "BoneCortical", 2),
           (3, "grey matter", (160, 160, 160), 0.276, "BrainGreyMatter", 3),
           (7, "CSF", (85, 170, 255), 1.65, "CerebroSpinalFluid", 4)]


def ras_affine():
    a = np.diag(list(SPACING) + [1.0])
    a[:3, 3] = ORIGIN
    return a


def labels():
    """Nested ellipsoids with ids 1, 2, 7, 3 (outside in), x fastest as in voxphantom."""
    i, j, k = np.meshgrid(*[np.arange(n) for n in SHAPE], indexing="ij")
    r = np.sqrt(sum(((c - 0.5 * n) / (0.45 * n)) ** 2 for c, n in zip((i, j, k), SHAPE)))
    lab = np.zeros(SHAPE, np.uint16)
    lab[r < 1] = 1
    lab[r < 0.8] = 2
    lab[r < 0.6] = 7
    lab[r < 0.4] = 3
    lab[(r < 0.4) & (i < SHAPE[0] // 2)] = 3
    return lab


def regions(lab):
    reg = np.zeros(SHAPE, np.uint16)
    i = np.arange(SHAPE[0])[:, None, None] * np.ones(SHAPE)
    reg[(lab == 3) & (i >= SHAPE[0] // 2)] = 1
    reg[(lab == 3) & (i < SHAPE[0] // 2)] = 2
    return reg


def write_tsv(path, rows=TISSUES):
    with open(path, "w") as f:
        f.write("id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n")
        for i, n, c, s, g, p in rows:
            f.write(f"{i}\t{n}\t{c[0]}\t{c[1]}\t{c[2]}\t{s}\t{g}\t{p}\n")


def write_nifti(path, data, affine=None):
    im = nib.Nifti1Image(data, ras_affine() if affine is None else affine)
    im.header.set_xyzt_units("mm")
    nib.save(im, path)
    return im


def write_with_meta(base):
    """BASE.nii.gz + BASE_regions.nii.gz carrying voxphantom's JSON header extension, written by
    nibabel from the scheme in docs/formats.md (tables, landmarks, regions file)."""
    lab = labels()
    doc = {"voxphantom": 1, "role": "labels", "regions_file": base + "_regions.nii.gz",
           "tissues": [{"id": i, "name": n, "rgb": list(c), "conductivity": s, "gabriel": g, "priority": p}
                       for i, n, c, s, g, p in TISSUES],
           "regions": [{"id": 1, "name": "frontal lobe", "rgb": [200, 50, 50]},
                       {"id": 2, "name": "motor cortex", "rgb": [50, 200, 50]}],
           "landmarks": [{"name": "nasion", "xyz_mm": [0.5, 31.25, -3.125]},
                         {"name": "vertex", "xyz_mm": [-1.5, 2.0, 44.4]}],
           "provenance": "made by iotest_data.py"}
    for name, data, role in ((base + ".nii.gz", lab, "labels"), (base + "_regions.nii.gz", regions(lab), "regions")):
        doc["role"] = role
        im = nib.Nifti1Image(data, ras_affine())
        im.header.set_xyzt_units("mm")
        im.header.extensions.append(nib.nifti1.Nifti1Extension(6, json.dumps(doc).encode()))
        nib.save(im, name)
    return lab, doc
