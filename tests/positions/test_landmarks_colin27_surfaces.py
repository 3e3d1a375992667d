"""Landmarks found on Colin27's four surfaces voxelized at 1 and 2 mm (../shared/data/colin27/*.asc;
skipped when absent). These surfaces were made from the MNI-boxed atlas: the box cuts the nose, and
the smoothed stump lies 3 mm behind the forehead, so the nose is not the most anterior point of
the face; the nasion's concavity is 3.6 mm deep and the nuchal hollow under 2 mm. Detection must
succeed at both resolutions, and the landmarks must agree: the nasion, the preauricular points and
the vertex within 4.5 mm (two 2 mm voxels: each landmark lies on a voxel skin that moves by up to a
voxel, and the preauricular points follow the nasion-inion line), the inion within 6.5 mm (the
deepest sample of a hollow no deeper than a 2 mm voxel moves along its broad bottom, the inion by
half that). The nasion must lie in the face's midline concavity, found here independently on the
skin mesh itself (its midsagittal section, the deepest point under the section's convex hull),
within 3 mm (the detector takes the concavity's centroid, about 1 mm from its deepest point on
these surfaces, on a voxel skin up to half a voxel from the mesh); and, with the surfaces put on
the atlas's grid in its MNI frame (--like atlas.hdr --mesh-frame tkr), within 3 mm of the nasion
(Nz) that FieldTrip's standard_1020.elc publishes for this template."""
import json
import math

import numpy as np

from vptest import check, done, need_data, vp

D = {s: need_data(f"colin27/{s}.asc") for s in ("outer_skin", "outer_skull", "inner_skull", "brain")}
atlas = need_data("colin27/atlas.hdr")
NZ = (0.0083, 86.8110, -39.9830)  # FieldTrip template/electrode/standard_1020.elc, as test_landmarks_colin27
with open("c4.tsv", "w") as f:
    f.write("id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n1\tskin\t255\t200\t170\t0.465\tSkinDry\t1\n"
            "2\tskull\t230\t220\t190\t0.01\tBoneCortical\t2\n3\tcsf\t85\t170\t255\t1.65\tCerebroSpinalFluid\t3\n"
            "4\tbrain\t160\t160\t160\t0.276\tBrainGreyMatter\t4\n")
meshes = ["--mesh", f"{D['outer_skin']}:skin", "--mesh", f"{D['outer_skull']}:skull",
          "--mesh", f"{D['inner_skull']}:csf", "--mesh", f"{D['brain']}:brain"]


def mesh_nasion(path):
    """The deepest point of the front profile of the skin mesh's midsagittal section under the
    profile's upper convex hull, between its bottom and 40 mm below its top; and its depth."""
    with open(path) as f:
        f.readline()
        nv, nt = map(int, f.readline().split())
        P = np.array([[float(v) for v in f.readline().split()[:3]] for _ in range(nv)])
        T = np.array([[int(v) for v in f.readline().split()[:3]] for _ in range(nt)])
    x0 = 0.5 * (P[:, 0].min() + P[:, 0].max())
    segs = []
    for t in T:  # the section by the plane x = x0: one segment per crossed triangle
        d = P[t, 0] - x0
        pts = [P[t[a]] + d[a] / (d[a] - d[b]) * (P[t[b]] - P[t[a]]) for a, b in ((0, 1), (1, 2), (2, 0))
               if (d[a] < 0) != (d[b] < 0)]
        if len(pts) == 2:
            segs.append((pts[0][1:], pts[1][1:]))
    segs = np.array(segs)  # (n, 2 ends, (y, z))
    z_top = P[:, 2].max()
    zs = np.arange(P[:, 2].min() + 1, z_top - 40, 0.25)
    front = []
    for z in zs:
        a, b = segs[:, 0], segs[:, 1]
        on = (a[:, 1] - z) * (b[:, 1] - z) <= 0
        s = (z - a[on, 1]) / np.where(b[on, 1] != a[on, 1], b[on, 1] - a[on, 1], 1)
        front.append((a[on, 0] + s * (b[on, 0] - a[on, 0])).max())
    front = np.array(front)
    hull = []  # upper hull of (z, front)
    for i in range(len(zs)):
        while len(hull) >= 2 and ((front[hull[-1]] - front[hull[-2]]) * (zs[i] - zs[hull[-2]]) <=
                                  (front[i] - front[hull[-2]]) * (zs[hull[-1]] - zs[hull[-2]])):
            hull.pop()
        hull.append(i)
    depth = np.zeros(len(zs))
    for a, b in zip(hull, hull[1:]):
        s = (front[b] - front[a]) / (zs[b] - zs[a])
        depth[a:b + 1] = (front[a] + s * (zs[a:b + 1] - zs[a]) - front[a:b + 1]) / math.sqrt(1 + s * s)
    k = int(np.argmax(depth))
    return np.array([x0, front[k], zs[k]]), depth[k]


found = {}
for res in ("1", "2"):
    vp("voxelize", "-T", "c4.tsv", *meshes, "--res", res, "--labels-only", "-o", f"c{res}.vdb")
    r = vp("landmarks", "detect", f"c{res}.vdb", "--json", ok=False)
    check(r.returncode == 0, f"{res} mm: detection failed: {r.stderr.strip()}")
    found[res] = {l["name"]: np.array(l["xyz_mm"]) for l in json.loads(r.stdout)["landmarks"]}
limits = {"nasion": 4.5, "inion": 6.5, "preauricular_left": 4.5, "preauricular_right": 4.5, "vertex": 4.5}
for n, lim in limits.items():
    e = float(np.linalg.norm(found["1"][n] - found["2"][n]))
    print(f"Colin27 surfaces, {n}: 1 mm {np.round(found['1'][n], 2)}, 2 mm {np.round(found['2'][n], 2)}, {e:.2f} mm apart")
    check(e <= lim, f"{n}: 1 and 2 mm are {e:.2f} mm apart (limit {lim} mm)")

nas, depth = mesh_nasion(D["outer_skin"])
print(f"skin mesh: nasion {np.round(nas, 2)}, {depth:.2f} mm under the hull of the midsagittal profile")
check(depth >= 2.0, f"the mesh's concavity is {depth:.2f} mm deep")
for res in ("1", "2"):
    e = float(np.linalg.norm(found[res]["nasion"] - nas))
    print(f"{res} mm: nasion {e:.2f} mm from the mesh's")
    check(e <= 3.0, f"{res} mm: the nasion is {e:.2f} mm from the mesh's concavity (limit 3 mm)")

vp("voxelize", "-T", "c4.tsv", *meshes, "--like", atlas, "--mesh-frame", "tkr", "--labels-only", "-o", "mni.vdb")
mni = {l["name"]: np.array(l["xyz_mm"]) for l in json.loads(vp("landmarks", "detect", "mni.vdb", "--json").stdout)["landmarks"]}
e = float(np.linalg.norm(mni["nasion"] - NZ))
print(f"on the atlas grid: nasion {np.round(mni['nasion'], 2)}, {e:.2f} mm from the published Nz")
check(e <= 3.0, f"on the atlas grid the nasion is {e:.2f} mm from the published Nz (limit 3 mm)")
done()
