"""Landmark files: JSON (three forms) and CSV (name,x,y,z with a header; SimNIBS Type,x,y,z,name)
stored by `landmarks set` into a label file's metadata, read back by nibabel from the NIfTI JSON
header extension and shown by `info --json`; aliases (NAS, LPA, RPA, Iz) become the canonical
names. Bad input: unknown names, NaN, a point more than 20 mm off the skin, duplicates, malformed
rows, missing files: one error line naming the file, a non-zero exit and no output."""
import json
import os
import shutil

import nibabel as nib

from vptest import check, check_near, done, fails_cleanly, vp

for old in ("bad.nii.gz", "sol"):  # a previous run's outputs, which the checks below must not find
    shutil.rmtree(old) if os.path.isdir(old) else os.path.exists(old) and os.remove(old)
vp("phantom", "head", "--res", "3", "-o", "head.nii.gz")
info = json.loads(vp("info", "head.nii.gz", "--json").stdout)
builtin = {l["name"]: l["xyz_mm"] for l in info["landmarks"]}

# the phantom's nasion moved 3 mm into the skin, its preauricular points as they are
nas = [builtin["nasion"][0], builtin["nasion"][1] - 3, builtin["nasion"][2]]
lpa, rpa = builtin["preauricular_left"], builtin["preauricular_right"]
forms = {
    "a.json": json.dumps({"landmarks": [{"name": "nasion", "xyz_mm": nas}, {"name": "LPA", "xyz_mm": lpa}]}),
    "b.json": json.dumps([{"name": "NAS", "xyz_mm": nas}, {"name": "preauricular_left", "xyz_mm": lpa}]),
    "c.json": json.dumps({"Nasion": nas, "lpa": lpa}),
    "d.csv": "# comment\nname,x,y,z\nnasion,%r,%r,%r\nLPA,%r,%r,%r\n" % (*nas, *lpa),
    "e.csv": "Fiducial,%r,%r,%r,Nz\nFiducial,%r,%r,%r,LPA\n" % (*nas, *lpa),
}


def stored(path):
    """The landmarks in a NIfTI's voxphantom JSON header extension, read by nibabel."""
    for e in nib.load(path).header.extensions:
        c = e.get_content()
        text = c.decode() if isinstance(c, bytes) else str(c)
        if '"voxphantom"' in text:
            return {l["name"]: l["xyz_mm"] for l in json.loads(text.rstrip("\0"))["landmarks"]}
    return {}


for name, text in forms.items():
    open(name, "w").write(text)
    out = f"set_{name.split('.')[0]}.nii.gz"
    r = vp("landmarks", "set", "head.nii.gz", name, "-o", out)
    check("from the skin" in r.stdout, f"{name}: set reports each landmark's skin distance: {r.stdout!r}")
    got = stored(out)
    for k in ("nasion", "preauricular_left"):
        want = nas if k == "nasion" else lpa
        check(k in got and all(abs(a - b) < 1e-9 for a, b in zip(got[k], want)), f"{name}: {k} {got.get(k)}")
    # the other built-in landmarks are kept
    check(all(k in got for k in builtin), f"{name}: landmarks kept {sorted(got)}")
# `info` shows them
shown = {l["name"]: l["xyz_mm"] for l in json.loads(vp("info", "set_a.nii.gz", "--json").stdout)["landmarks"]}
check(shown == stored("set_a.nii.gz"), f"info shows the stored landmarks: {shown}")

# the stored landmark is reported against the old one
r = vp("landmarks", "set", "set_a.nii.gz", "d.csv", "-o", "again.vdb")
check("0.0 mm from the stored one" in r.stdout, f"distance to the stored landmark: {r.stdout!r}")

# a measured 10-10 position and a custom one are landmarks too; solve-style resolution uses them
c3 = [-55.0, -8.0, 85.0]
open("m.csv", "w").write("C3,%r,%r,%r\ncustom_target,%r,%r,%r\n" % (*c3, *c3))
vp("landmarks", "set", "head.nii.gz", "m.csv", "-o", "m.vdb")
got = {l["name"]: l["xyz_mm"] for l in json.loads(vp("info", "m.vdb", "--json").stdout)["landmarks"]}
check("C3" in got and "custom_target" in got, f"10-10 and custom names stored: {sorted(got)}")

# bad input
bad = {
    "unknown.csv": ("nasion,0,91,24\nnasoin,0,91,24\n", "unknown landmark 'nasoin'"),
    "nan.json": ('{"nasion": [0, NaN, 24]}', "invalid JSON"),
    "nan.csv": ("nasion,0,nan,24\n", "not a finite number"),
    "null.json": ('{"nasion": [0, null, 24]}', "not a finite number"),
    "off.csv": ("nasion,%r,%r,%r\n" % (nas[0], nas[1] + 40, nas[2] + 10), "from the skin"),
    "deep.csv": ("nasion,0,40,24\n", "from the skin"),
    "dup.csv": ("nasion,0,91,24\nNAS,0,91,24\n", "both name the landmark nasion"),
    "short.csv": ("nasion,0,91\n", "expected name,x,y,z"),
    "empty.csv": ("# nothing\n", "no points"),
    "notobj.json": ('{"nasion": "here"}', "is not [x, y, z]"),
}
for name, (text, say) in bad.items():
    open(name, "w").write(text)
    r = fails_cleanly(["landmarks", "set", "head.nii.gz", name, "-o", "bad.nii.gz"], ["bad.nii.gz"], say)
    check(name in r.stderr, f"{name}: the error names the file: {r.stderr!r}")
fails_cleanly(["landmarks", "set", "head.nii.gz", "missing.csv", "-o", "bad.nii.gz"], ["bad.nii.gz"], "missing.csv")
fails_cleanly(["landmarks", "set", "head.nii.gz", "a.json"], [], "missing -o")
fails_cleanly(["landmarks", "frobnicate", "head.nii.gz"], [], "not a landmarks subcommand")
# the same checks on solve's --landmarks, with no output folder left
fails_cleanly(["solve", "head.nii.gz", "--anode", "C3", "--cathode", "Fp2", "--landmarks", "off.csv", "-o", "sol"],
              ["sol"], "off.csv")
fails_cleanly(["solve", "head.nii.gz", "--anode", "C3", "--cathode", "Fp2", "--landmarks", "unknown.csv", "-o", "sol"],
              ["sol"], "nasoin")
check(not os.path.exists("bad.nii.gz"), "no partial output")
done()
