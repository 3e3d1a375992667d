"""The head phantom's muscle volume from the phantom's definition (docs/phantoms.md,
voxelize/phantom_anatomy.c), not from a range of adult values: the body is the smooth union of
the scalp, face, nose, neck, torso, shoulders and arms, cut by a bowl; skin is the outer 2 mm of
the body field, fat the next 3.5 to 6 mm, and every structure beneath is tested before muscle,
which takes what is left. So at every voxel centre where the body field is below -8 mm (skin and
the thickest fat) a tissue other than skin and fat must lie, and above -5.5 mm (skin and the
thinnest fat) none, which brackets muscle:
    N(body < -8) - N(others) <= N(muscle) <= N(body < -5.5) - N(others)
(N: voxel counts at the phantom's own voxel centres; others: every tissue but skin, fat, muscle).
The body field is evaluated here with numpy from the documented primitives, independently of the
phantom code. A muscle region that leaks into the fat shell, or loses voxels to air or to
another tissue, falls outside the bracket."""
import json

import nibabel as nib
import numpy as np

from vptest import check, done, vp


def oell(P, c, rp, rn):
    """Octant ellipsoid: semi-axis rp on the + side of each axis, rn on the - side."""
    k0 = 0.0
    k1 = 0.0
    for a in range(3):
        q = P[a] - c[a]
        r = np.where(q >= 0, rp[a], rn[a])
        k0 = k0 + (q / r) ** 2
        k1 = k1 + (q / r / r) ** 2
    k0 = np.sqrt(k0)
    return k0 * (k0 - 1) / np.sqrt(np.maximum(k1, 1e-24))


def caps(P, a, b, ra, rb):
    """Capsule from a to b, radius tapering from ra to rb."""
    ba = np.subtract(b, a)
    pa = [P[i] - a[i] for i in range(3)]
    t = np.clip(sum(pa[i] * ba[i] for i in range(3)) / float(ba @ ba), 0, 1)
    d = np.sqrt(sum((pa[i] - t * ba[i]) ** 2 for i in range(3)))
    return d - (ra + t * (rb - ra))


def rbox(P, c, h, r):
    """Box of half extents h with edges rounded by r."""
    q = [np.abs(P[i] - c[i]) - (h[i] - r) for i in range(3)]
    out = np.sqrt(sum(np.maximum(qq, 0) ** 2 for qq in q))
    inner = np.maximum(np.maximum(q[0], q[1]), q[2])
    return out + np.minimum(inner, 0) - r


def smin(a, b, k):
    """Polynomial smooth minimum (Quilez)."""
    h = np.maximum(k - np.abs(a - b), 0) / k
    return np.minimum(a, b) - h * h * k * 0.25


def body(P):
    P = [np.abs(P[0]), P[1], P[2]]  # mirror symmetric about x = 0
    zc = -345.0 + 0.0006 * (P[0] ** 2 + P[1] ** 2)
    cut = (zc - P[2]) / np.sqrt(1 + (2 * 0.0006 * P[0]) ** 2 + (2 * 0.0006 * P[1]) ** 2)
    head = smin(oell(P, (0, -5, 28), (65, 82, 63), (65, 90, 63)) - 12.0,
                oell(P, (0, -56, -26), (48, 28, 20), (48, 28, 21)) - 16.5, 8)
    head = smin(head, rbox(P, (0, 45, -30), (60, 45, 62), 24), 15)
    head = smin(head, oell(P, (0, 90, -4), (11, 16, 20), (11, 16, 20)), 6)
    trunk = caps(P, (0, -12, -40), (0, -8, -180), 56, 60)
    trunk = smin(trunk, rbox(P, (0, -4, -305), (150, 104, 145), 65), 40)
    trunk = smin(trunk, caps(P, (30, -18, -186), (188, -16, -206), 32, 32), 30)
    trunk = smin(trunk, caps(P, (196, -14, -214), (212, -14, -400), 40, 40), 20)
    return np.maximum(smin(head, trunk, 25), cut)


for res in (4, 3):
    vp("phantom", "head", "--res", str(res), "-o", f"head{res}.nii.gz")
    img = nib.load(f"head{res}.nii.gz")
    lab = np.asarray(img.dataobj)
    names = {t["name"]: t["id"] for t in json.loads(vp("info", f"head{res}.nii.gz", "--json").stdout)["tissues"]}
    ijk = np.indices(lab.shape).reshape(3, -1).astype(float)
    xyz = img.affine[:3, :3] @ ijk + img.affine[:3, 3:4]
    d = body(list(xyz)).reshape(lab.shape)
    ml = float(np.prod(img.header.get_zooms()[:3])) / 1000
    muscle = int((lab == names["muscle"]).sum())
    others = int(((lab != 0) & ~np.isin(lab, [names["skin"], names["fat"], names["muscle"]])).sum())
    lo, hi = int((d < -8).sum()) - others, int((d < -5.5).sum()) - others
    print(f"{res} mm: muscle {muscle * ml:.1f} mL; the definition brackets it in [{lo * ml:.1f}, {hi * ml:.1f}] mL "
          f"(others {others * ml:.1f} mL)")
    check(lo <= muscle <= hi, f"{res} mm: muscle {muscle * ml:.1f} mL outside [{lo * ml:.1f}, {hi * ml:.1f}] mL")
    # the body itself: every voxel centre inside the field is labelled, every one outside is air
    inside = d <= 0
    check(int(((lab != 0) != inside).sum()) <= int(0.0005 * inside.sum()),
          f"{res} mm: {int(((lab != 0) != inside).sum())} voxels disagree with the body field")
done()
