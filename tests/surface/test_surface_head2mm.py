"""The 2 mm head's surfaces are usable by a mesher: `gmsh -3` tetrahedralises every one of the 20
tissue surfaces (skin included) decimated and smoothed (`--smooth hc:2 --target-triangles 3000`)
and, with --light (bench/surface/head2mm.sh), lightly decimated (`--target-triangles 20000`), and
the tetrahedra fill the volume the STL's outer surfaces enclose; the thin shells (skin, fat, skull, CSF) keep their volume through smoothing and
decimation within 2 % of the raw surfaces'; the skin is two genus-0 surfaces. Every figure here is
computed from the written files by numpy or gmsh, not taken from voxphantom's own report. The
round-trip Dice of the 3000-triangle surfaces (voxelized back on the grid, against the labels) is
printed per tissue (docs/surface.md tables it)."""
import json
import os
import subprocess
import sys

import nibabel as nib
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from vptest import check, done, vp

SHELLS = ("skin", "fat", "skull", "csf")
GMSH_TIMEOUT_S = 240


def stl_triangles(path):
    """The triangles of a binary STL file, n x 3 x 3 float64."""
    d = open(path, "rb").read()
    n = int.from_bytes(d[80:84], "little")
    check(len(d) == 84 + 50 * n, f"{path}: size matches its {n} triangles")
    a = np.frombuffer(d[84 : 84 + 50 * n], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    return a["v"].astype(np.float64)


def enclosed_volume(tri):
    """Signed volume (divergence theorem) of a closed, outward oriented triangle set, mm^3."""
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0)


def components_and_genus(tri):
    """Components of the surface (nodes merged by position), the genus summed over them, from the
    Euler characteristic V - E + F = sum over components of (2 - 2 g), and each face's component."""
    v, inv = np.unique(tri.reshape(-1, 3), axis=0, return_inverse=True)
    f = inv.reshape(-1, 3)
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    e = np.unique(e, axis=0)
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(len(v), len(v)))
    nc, lab = connected_components(g, directed=False)
    chi = len(v) - len(e) + len(f)
    return nc, (2 * nc - chi) // 2, lab[f[:, 0]]


def outer_volume(tri):
    """What the outward components enclose (sum of the positive component volumes): a shell's STL is
    one surface to gmsh, which fills its cavity (the inner component, negative volume) as well."""
    comp = components_and_genus(tri)[2]
    vols = [enclosed_volume(tri[comp == c]) for c in np.unique(comp)]
    return sum(v for v in vols if v > 0)


def gmsh_volume(path, stem):
    """`gmsh -3` of the closed surface in path (default 3D algorithm); (ok, tetrahedra, their total
    volume in mm^3, the log's tail). The volume is summed here from gmsh's own .msh output."""
    geo = f"{stem}.geo"
    with open(geo, "w") as f:
        f.write(f'Merge "{path}";\nSurface Loop(1) = Surface{{:}};\nVolume(1) = {{1}};\n')
    try:
        g = subprocess.run(["gmsh", "-3", "-nt", "1", geo, "-format", "msh2", "-o", f"{stem}.msh"], capture_output=True,
                           text=True, timeout=GMSH_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return False, 0, 0.0, f"timed out after {GMSH_TIMEOUT_S} s"
    log = g.stdout + g.stderr
    if g.returncode != 0 or "Error" in log:
        return False, 0, 0.0, log[-600:]
    lines = open(f"{stem}.msh").read().split("\n")
    i = lines.index("$Nodes")
    nn = int(lines[i + 1])
    nodes = np.array([l.split()[1:4] for l in lines[i + 2 : i + 2 + nn]], dtype=np.float64)
    ids = np.array([int(l.split()[0]) for l in lines[i + 2 : i + 2 + nn]])
    index = np.zeros(ids.max() + 1, dtype=np.int64)
    index[ids] = np.arange(nn)
    j = lines.index("$Elements")
    ne = int(lines[j + 1])
    tets = [l.split() for l in lines[j + 2 : j + 2 + ne]]
    tets = np.array([t[-4:] for t in tets if t[1] == "4"], dtype=np.int64)
    p = nodes[index[tets]]
    vol = np.abs(np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))).sum() / 6.0
    os.remove(f"{stem}.msh")
    return True, len(tets), float(vol), ""


vp("phantom", "head", "--res", "2", "-o", "head.nii.gz")
table = os.path.join(os.environ["VP_DATA_DIR"], "tissues_table51.tsv")
ids = {l.split("\t")[1]: int(l.split("\t")[0]) for l in open(table) if l[0].isdigit()}

# the raw surfaces of the thin shells: the reference volumes
vp("surface", "head.nii.gz", "--output", "raw", "--only", ",".join(SHELLS), "--format", "stl")
raw = {n: stl_triangles(f"raw/{n}.stl") for n in SHELLS}
v_raw = {n: enclosed_volume(raw[n]) for n in SHELLS}
nc, genus, _ = components_and_genus(raw["skin"])
print(f"raw skin: {len(raw['skin'])} triangles, {nc} components, genus {genus}")
check(nc == 2 and genus == 0, f"raw skin is two genus-0 surfaces (outer, inner): {nc} components, genus {genus}")
del raw

# the lightly decimated set (skin 52 k, muscle 101 k triangles) takes gmsh minutes: bench only
runs = (("light", ["--target-triangles", "20000"]),) if "--light" in sys.argv else ()
runs += (("hc3k", ["--smooth", "hc:2", "--target-triangles", "3000"]),)
for folder, opts in runs:
    r = vp("surface", "head.nii.gz", "--output", folder, "--format", "stl", *opts, "--json")
    names = [m["name"] for m in json.loads(r.stdout)["surfaces"]]
    check(len(names) == 20, f"{folder}: 20 tissue surfaces")
    for n in names:
        tri = stl_triangles(f"{folder}/{n}.stl")
        v = enclosed_volume(tri)
        vo = 0.0
        ok, ntet, vtet, log = gmsh_volume(f"{folder}/{n}.stl", f"g_{folder}_{n}")
        check(ok, f"gmsh -3 {folder}/{n}.stl: {log}")
        if ok:
            vo = outer_volume(tri)
            check(abs(vtet / vo - 1) < 1e-3, f"{folder}/{n}: tetrahedra {vtet:.0f} mm^3 vs enclosed {vo:.0f} mm^3")
        line = (f"{folder} {n}: {len(tri)} triangles, {v / 1000:.1f} mL, gmsh {ntet} tetrahedra {vtet / 1000:.1f} mL"
                f" (outer surfaces enclose {vo / 1000:.1f} mL)")
        if n in SHELLS:
            dv = v / v_raw[n] - 1
            line += f", volume vs raw {100 * dv:+.2f} %"
            check(abs(dv) < 0.02, f"{folder}/{n}: volume change {100 * dv:+.2f} % through smoothing and decimation")
            if n == "skin":
                nc, genus, _ = components_and_genus(tri)
                check(nc == 2 and genus == 0, f"{folder} skin: {nc} components, genus {genus}")
        print(line)

# round trip after decimation to 3000 triangles: all 20 voxelized back together on the grid
args = []
for n in names:
    args += ["--mesh", f"hc3k/{n}.stl:{n}"]
vp("voxelize", *args, "--tissues", table, "--like", "head.nii.gz", "-o", "rt.nii.gz")
a = np.asarray(nib.load("head.nii.gz").dataobj)
b = np.asarray(nib.load("rt.nii.gz").dataobj)
check(a.shape == b.shape, "round trip on the labels' grid")
for n in names:
    x, y = a == ids[n], b == ids[n]
    dice = 2 * (x & y).sum() / (x.sum() + y.sum())
    print(f"round trip hc:2 + 3000 {n}: Dice {dice:.4f}")
    # the skin is lowest (0.881): one voxel thick, and its sealed voxels count against it
    check(dice > 0.85, f"round trip Dice of {n} = {dice:.4f}")
done()
