"""`voxphantom surface --level-sets` on the 3-shell sphere phantom at 2 mm (a .vdb carrying the
spheres' exact level sets): the written STL nodes lie on the analytic spheres far closer than the
labels-only surfaces' (numpy on the files, against the radii), every fitted surface is clean to
admesh, raw and after `--smooth hc:2 --target-triangles 3000`, the latter tetrahedralised by
`gmsh -3`; decimation alone keeps each fitted shell's volume (nested spheres have no junction, so
every collapse is of two regular nodes and sits on its volume plane); and
--level-sets on a volume without level sets fails cleanly; `info` says which volume carries them."""
import json

import numpy as np

from vpmesh import admesh_clean, gmsh_tetrahedralises
from vptest import check, done, fails_cleanly, need_program, vp

RADII = (40.0, 46.0, 52.0)
H = 2.0
need_program("gmsh", "gmsh")
need_program("admesh", "admesh")


def stl_triangles(path):
    """The triangles of a binary STL file, n x 3 x 3 float64."""
    d = open(path, "rb").read()
    n = int.from_bytes(d[80:84], "little")
    a = np.frombuffer(d[84 : 84 + 50 * n], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    return a["v"].astype(np.float64)


def stl_nodes(path):
    """The distinct nodes of a binary STL file, n x 3 float64."""
    return np.unique(stl_triangles(path).reshape(-1, 3), axis=0)


def stl_volume(path):
    """Signed volume (divergence theorem) of a binary STL file's closed triangle set, mm^3."""
    t = stl_triangles(path)
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6)


def sphere_errors(folder):
    """rms and largest distance (mm) of the nodes of brain, skull and scalp from the nearest sphere."""
    e = []
    for n in ("brain", "skull", "scalp"):
        r = np.linalg.norm(stl_nodes(f"{folder}/{n}.stl"), axis=1)
        e.append(np.min(np.abs(r[:, None] - np.array(RADII)[None, :]), axis=1))
    e = np.concatenate(e)
    return float(np.sqrt((e**2).mean())), float(e.max())


vp("phantom", "sphere", "--res", H, "--radii", ",".join(map(str, RADII)), "-o", "s.vdb")
vp("surface", "s.vdb", "-o", "mid")
vp("surface", "s.vdb", "-o", "fit", "--level-sets")
rms_mid, max_mid = sphere_errors("mid")
rms_fit, max_fit = sphere_errors("fit")
print(f"nodes from the spheres: midpoints rms {rms_mid:.3f} max {max_mid:.3f} mm; "
      f"--level-sets rms {rms_fit:.3f} max {max_fit:.3f} mm")
# the midpoints are up to half an edge off; a fitted node at most a quarter of the longest edge
# (sqrt(3) h, clamped where the sphere passes near a voxel centre) plus the level sets' linear
# interpolation and float32 rounding
check(rms_mid > 0.4, f"labels-only rms {rms_mid:.3f} mm")
check(rms_fit < 0.25 and rms_fit < 0.45 * rms_mid, f"--level-sets rms {rms_fit:.3f} mm against {rms_mid:.3f}")
check(max_fit <= 0.25 * np.sqrt(3) * H + 0.05, f"--level-sets largest distance {max_fit:.3f} mm")

vp("surface", "s.vdb", "-o", "fit3k", "--level-sets", "--smooth", "hc:2", "--target-triangles", "3000")
rms_3k, _ = sphere_errors("fit3k")
print(f"--level-sets hc:2 + 3000: rms {rms_3k:.3f} mm")
# gmsh on the raw surfaces (up to 136 k triangles) takes minutes: the decimated ones only
for folder in ("fit", "fit3k"):
    for n in ("brain", "skull", "scalp"):
        admesh_clean(f"{folder}/{n}.stl")
        if folder == "fit3k":
            gmsh_tetrahedralises(f"{folder}/{n}.stl", f"g_{folder}_{n}")

vp("surface", "s.vdb", "-o", "dec3k", "--level-sets", "--target-triangles", "3000")
for n in ("brain", "skull", "scalp"):
    dv = stl_volume(f"dec3k/{n}.stl") / stl_volume(f"fit/{n}.stl") - 1
    print(f"--level-sets, --target-triangles 3000 alone: {n} volume {100 * dv:+.4f} % against the raw fitted surface")
    # the quadric's free optimum (on the chords) gave -0.06 to -0.23 %; on the volume planes
    # +0.0063 % at most here
    check(abs(dv) < 2e-4, f"{n}: volume change {100 * dv:+.4f} % through decimation")

vp("convert", "s.vdb", "s.nii.gz")
# info says which of the two carries level sets: one field per shell in the .vdb, none in NIfTI
ls = json.loads(vp("info", "s.vdb", "--json").stdout)["level_sets"]
check(ls is not None and len(ls["fields"]) == len(RADII) and ls["rules"] == len(RADII), f"info s.vdb: level sets {ls}")
check(json.loads(vp("info", "s.nii.gz", "--json").stdout)["level_sets"] is None, "info s.nii.gz: no level sets")
fails_cleanly(["surface", "s.nii.gz", "-o", "bad", "--level-sets"], ["bad"], must_say="no level sets")
done()
