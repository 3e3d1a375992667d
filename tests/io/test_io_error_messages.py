"""The rough error messages of issue 26, each on the input that produced it: one line naming the
file and the problem, a non-zero exit, no output.
- a NaN or Inf coordinate in every mesh reader: the file and the element (facet, vertex, GRID, line);
- a corrupt MetaImage header line: quoted, cut, printable, one line;
- a NIfTI header libniftiio rejects: libniftiio's own '** ERROR' line does not reach the terminal;
- no doubled prefix ("voxphantom resample: resample: ...");
- --res outside 0.05..50 mm in every command that takes it;
- --threads and OMP_NUM_THREADS beyond the bound (OpenMP used to crash at 100000);
- cryosim --slices: what is wrong with the range, and the volume's real one (not "0..-1")."""
import os
import struct

import numpy as np
import nibabel as nib

from vptest import check, done, fails_cleanly, vp

for f in ("out.vdb", "x.vdb", "x.nii", "t.vdb", "r.vdb", "v.vdb", "e.nii", "s8.nii"):  # from an earlier run in this folder
    if os.path.exists(f):
        os.remove(f)
TET = [(0.0, 0.0, 0.0), (20.0, 0.0, 0.0), (0.0, 20.0, 0.0), (0.0, 0.0, 20.0)]
FACES = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def nodes(bad):
    """The tetrahedron's nodes with node 2 (0-based) made non-finite by `bad`."""
    P = [list(p) for p in TET]
    P[2][1] = bad
    return P


def stl_binary(path, bad):
    P = nodes(bad)
    b = b"\0" * 80 + struct.pack("<I", 4)
    for f in FACES:
        b += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *P[i]) for i in f) + b"\0\0"
    open(path, "wb").write(b)


def stl_ascii(path, bad):
    P = nodes(bad)
    t = "solid tet\n"
    for f in FACES:
        t += "facet normal 0 0 0\nouter loop\n" + "".join(f"vertex {P[i][0]} {P[i][1]} {P[i][2]}\n" for i in f)
        t += "endloop\nendfacet\n"
    open(path, "w").write(t + "endsolid tet\n")


def nastran(path, bad):
    P = nodes(bad)
    t = "BEGIN BULK\n" + "".join(f"GRID,{i + 1},,{p[0]},{p[1]},{p[2]}\n" for i, p in enumerate(P))
    t += "".join(f"CTRIA3,{k + 1},1,{f[0] + 1},{f[1] + 1},{f[2] + 1}\n" for k, f in enumerate(FACES))
    open(path, "w").write(t + "ENDDATA\n")


def obj(path, bad):
    P = nodes(bad)
    t = "o tet\n" + "".join(f"v {p[0]} {p[1]} {p[2]}\n" for p in P)
    open(path, "w").write(t + "".join(f"f {f[0] + 1} {f[1] + 1} {f[2] + 1}\n" for f in FACES))


def ply(path, bad):
    P = nodes(bad)
    t = ("ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
         "element face 4\nproperty list uchar int vertex_indices\nend_header\n")
    t += "".join(f"{p[0]} {p[1]} {p[2]}\n" for p in P) + "".join(f"3 {f[0]} {f[1]} {f[2]}\n" for f in FACES)
    open(path, "w").write(t)


def off(path, bad):
    P = nodes(bad)
    t = "OFF\n4 4 0\n" + "".join(f"{p[0]} {p[1]} {p[2]}\n" for p in P)
    open(path, "w").write(t + "".join(f"3 {f[0]} {f[1]} {f[2]}\n" for f in FACES))


def asc(path, bad):
    P = nodes(bad)
    t = "#!ascii version of tet\n4 4\n" + "".join(f"{p[0]} {p[1]} {p[2]} 0\n" for p in P)
    open(path, "w").write(t + "".join(f"{f[0]} {f[1]} {f[2]} 0\n" for f in FACES))


# (writer, file name, the element the message must name): node 2 is in facets 1, 3 and 4 of the
# STL soup (facet 1 comes first), GRID 3, OBJ line 4 ("o" is line 1), PLY/OFF/ASC vertex 3.
READERS = [(stl_binary, "b.stl", "facet 1"), (stl_ascii, "a.stl", "facet 1"), (nastran, "n.nas", "GRID 3"),
           (obj, "o.obj", "line 4"), (ply, "p.ply", "vertex 3"), (off, "f.off", "vertex 3"), (asc, "s.asc", "vertex 3")]
for write, name, element in READERS:
    write(name, 1.0)
    r = vp("voxelize", "--mesh", f"{name}:skin", "--res", "2", "-o", "good.vdb", ok=False)
    check(r.returncode == 0, f"{name} with finite nodes voxelizes: {r.stderr.strip()}")
    for bad in (float("nan"), float("inf"), float("-inf")):
        write(name, bad)
        r = fails_cleanly(["voxelize", "--mesh", f"{name}:skin", "--res", "2", "-o", "out.vdb"], ["out.vdb"],
                          must_say=name)
        err = r.stderr.strip()
        check(element in err and "non-finite coordinate" in err, f"{name} {bad}: {err!r} should name {element!r}")

# MetaImage header with binary bytes and a line break: echoed quoted, printable, cut.
open("bad.mha", "wb").write(b"ObjectType = Image\nNDims = 3\n\x01\x02bin\x7f\xff\x1b[31m garbage line without an "
                            b"equals sign that goes on for a long while, longer than any message should quote\r\nmore\n")
r = fails_cleanly(["convert", "bad.mha", "out.vdb"], ["out.vdb"], must_say="bad.mha: not a MetaImage header line: '")
err = r.stderr.strip()
check(all(32 <= ord(c) < 127 for c in err), f"only printable ASCII in {err!r}")
check(err.endswith("'...") and len(err) < 160, f"the line is cut: {err!r}")
# A header that claims far more voxels than the file holds fails before allocating them.
open("big.mha", "w").write("ObjectType = Image\nNDims = 3\nDimSize = 2000 2000 2000\nElementType = MET_USHORT\n"
                           "ElementDataFile = LOCAL\nxx")
fails_cleanly(["convert", "big.mha", "out.vdb"], ["out.vdb"], must_say="truncated")

# NIfTI headers libniftiio rejects: our line only, with libniftiio's reason in it.
img = nib.Nifti1Image(np.zeros((4, 4, 4), np.uint8), np.eye(4))
for name, off_, value, reason in (("dtype.nii", 70, 0, "bad datatype"), ("dim0.nii", 40, 9, "bad dim[0]")):
    b = bytearray(img.to_bytes())
    b[off_:off_ + 2] = struct.pack("<h", value)
    open(name, "wb").write(b)
    r = fails_cleanly(["info", name], [], must_say=f"{name}: not a readable NIfTI-1")
    check("** ERROR" not in r.stderr and reason in r.stderr, f"{name}: {r.stderr!r}")

# No doubled prefix.
vp("phantom", "sphere", "--res", "8", "-o", "s8.vdb")
for args in (["resample", "s8.vdb", "--res", "0", "-o", "r.vdb"], ["voxelize", "--mesh", "o.obj", "--res", "0", "-o", "v.vdb"],
             ["export", "s8.vdb", "--to", "nifti", "--res", "100", "-o", "e.nii"]):
    r = fails_cleanly(args, [args[-1]])
    check(f"voxphantom {args[0]}: {args[0]}:" not in r.stderr, f"doubled prefix: {r.stderr!r}")
obj("o.obj", 1.0)

# One --res bound for every command that takes it.
for args in (["phantom", "sphere", "-o", "x.vdb"], ["voxelize", "--mesh", "o.obj:skin", "-o", "x.vdb"],
             ["resample", "s8.vdb", "-o", "x.vdb"], ["export", "s8.vdb", "--to", "nifti", "-o", "x.nii"]):
    for res in ("0.049", "50.01", "1e30", "-1", "0", "nan"):
        fails_cleanly(args + ["--res", res], ["x.vdb", "x.nii"], must_say="--res")
    r = vp(*args, "--res", "50", ok=False)
    check(r.returncode == 0, f"{args[0]} --res 50 is inside the bound: {r.stderr.strip()}")
    for f in ("x.vdb", "x.nii"):
        if os.path.exists(f):
            os.remove(f)
fails_cleanly(["resample", "s8.vdb", "-o", "x.vdb", "--res", "2,2,0.01"], ["x.vdb"], must_say="outside 0.05..50 mm")

# --threads: the option layer's bound for every command, and OMP_NUM_THREADS too.
for args in (["phantom", "sphere", "--res", "8", "-o", "t.vdb"], ["convert", "s8.vdb", "t.vdb"]):
    for n in ("100000", "-1", "abc"):
        fails_cleanly(args + ["--threads", n], ["t.vdb"], must_say="--threads")
    fails_cleanly(args, ["t.vdb"], must_say="OMP_NUM_THREADS", env={"OMP_NUM_THREADS": "100000"})
    vp(*args, "--threads", "3")
    os.remove("t.vdb")
# sweep came with its own unbounded --threads; it has the common one now
fails_cleanly(["sweep", "s8.vdb", "--spec", "none.json", "-o", "sw", "--threads", "100000"], ["sw"], must_say="--threads")

# cryosim --slices: the 8 mm sphere has 28 z slices (0..27); each wrong range says what is wrong.
vp("export", "s8.vdb", "--to", "nifti", "-o", "s8.nii")
nz = nib.load("s8.nii").shape[2]  # read by nibabel, not by us
for sl, say in (("5:2", "ends before it starts"), ("0:%d" % nz, "outside the volume's slices"),
                ("-1:3", "outside the volume's slices"), ("2", "is not A:B"), ("1:2x", "is not A:B")):
    r = fails_cleanly(["cryosim", "s8.vdb", "-o", "frames", "--slices", sl], ["frames"], must_say=say)
    check(f"0..{nz - 1}" in r.stderr, f"--slices {sl}: the real range 0..{nz - 1} in {r.stderr!r}")
done()
