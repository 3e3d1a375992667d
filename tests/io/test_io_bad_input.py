"""Bad input to convert/info: a missing file, a truncated .nii.gz/.vti/.mha, unknown extensions, a label
that the tissue table lacks, a broken tissue table, a corrupt .vdb: one error line naming the
file, a non-zero exit, and no output (nor temporary file) left behind."""
import os

import iotest_data as D
from vptest import done, fails_cleanly, vp

lab = D.labels()
D.write_nifti("good.nii.gz", lab)
D.write_tsv("t.tsv")
outs = ["out.vdb", "out.nii.gz", "out.label.txt", "out.ctbl", "out_regions.nii.gz", "out.tissues.tsv"]
for o in outs + ["out.xyz", "out.hdr", "out.img"]:  # from an earlier run in this work dir
    if os.path.exists(o):
        os.remove(o)

fails_cleanly(["convert", "missing.nii.gz", "out.vdb"], outs, must_say="missing.nii.gz")
fails_cleanly(["info", "missing.vdb"], [], must_say="missing.vdb")
data = open("good.nii.gz", "rb").read()
open("trunc.nii.gz", "wb").write(data[: len(data) // 2])
fails_cleanly(["convert", "trunc.nii.gz", "out.nii.gz"], outs, must_say="trunc.nii.gz")
fails_cleanly(["convert", "good.nii.gz", "out.xyz", "--tissues", "t.tsv"], ["out.xyz"], must_say="out.xyz")
open("in.xyz", "w").write("nothing")
fails_cleanly(["convert", "in.xyz", "out.vdb"], outs, must_say="in.xyz")
fails_cleanly(["convert", "good.nii.gz", "out.hdr"], ["out.hdr", "out.img"], must_say="out.hdr")
# Every writer checks the output folder first (core/vp_atomic.c), whatever library writes the file.
for ext in ["vdb", "nii.gz", "mha", "vti"]:
    fails_cleanly(["phantom", "sphere", "--res", "8", "-o", f"no_such_dir/out.{ext}"], [f"no_such_dir/out.{ext}"],
                  must_say="the output folder no_such_dir does not exist")
open("a_file", "w").write("x")
fails_cleanly(["phantom", "sphere", "--res", "8", "-o", "a_file/out.vdb"], [], must_say="a_file is not a folder")
# Label 7 (CSF) missing from the table.
D.write_tsv("short.tsv", [t for t in D.TISSUES if t[0] != 7])
r = fails_cleanly(["convert", "good.nii.gz", "out.vdb", "--tissues", "short.tsv"], outs, must_say="label 7")
fails_cleanly(["convert", "good.nii.gz", "out.nii.gz", "--tissues", "short.tsv"], outs, must_say="good.nii.gz")
open("broken.tsv", "w").write("id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n1\tskin\t1\t2\n")
fails_cleanly(["convert", "good.nii.gz", "out.vdb", "--tissues", "broken.tsv"], outs, must_say="broken.tsv:2")
open("bad.vdb", "wb").write(b"not an openvdb file at all" * 10)
fails_cleanly(["convert", "bad.vdb", "out.nii.gz"], outs, must_say="bad.vdb")
# Truncated .vti and .mha written by voxphantom itself.
vp("convert", "good.nii.gz", "whole.vti", "--tissues", "t.tsv")
vp("convert", "good.nii.gz", "whole.mha", "--tissues", "t.tsv")
for ext in ("vti", "mha"):
    data = open(f"whole.{ext}", "rb").read()
    open(f"cut.{ext}", "wb").write(data[: len(data) * 2 // 3])
    fails_cleanly(["convert", f"cut.{ext}", "out.vdb", "--tissues", "t.tsv"], outs, must_say=f"cut.{ext}")
# A float image with fractional values is no label map.
D.write_nifti("float.nii.gz", lab.astype("float32") + 0.5)
fails_cleanly(["convert", "float.nii.gz", "out.vdb"], outs, must_say="float.nii.gz")
# The good input converts, so the failures above were about the input.
vp("convert", "good.nii.gz", "out.vdb", "--tissues", "t.tsv")
done()
