"""Raw voxel exports: the Virtual Population style OUT.raw (uint8, x fastest) + OUT.txt parsed with
the patterns gprMax's Virtual Population reader uses (index R G B name; nx/ny/nz; dx/dy/dz in m),
and the NICT style headerless OUT.raw with its sidecar, compared voxel by voxel with the labels."""
import re

import numpy as np

from exportlib import Volume
from vptest import check, check_near, done, vp

vol = Volume("vol.vdb")
nx, ny, nz = vol.dims
idx = vol.index_of_id()
want = np.vectorize(idx.get)(vol.labels).astype(np.uint8)

vp("export", "vol.vdb", "--to", "vpop", "-o", "vip")
raw = np.fromfile("vip.raw", dtype=np.uint8)
check(raw.size == nx * ny * nz, f"vip.raw has {raw.size} bytes, want {nx * ny * nz}")
check((raw.reshape(nz, ny, nx) == want).all(), "vip.raw voxels (x fastest) differ from the labels")
MAT = re.compile(r"(^[0-9]+)\s([0-9.]+)\s([0-9.]+)\s([0-9.]+)\s([a-zA-Z0-9_/]*)$")
mats, n, d = {}, {}, {}
for line in open("vip.txt"):
    line = line.rstrip("\n")
    if m := MAT.match(line):
        mats[int(m.group(1))] = (m.group(5), [float(m.group(c)) for c in (2, 3, 4)])
    elif m := re.match(r"^n([xyz])\s([0-9]+)$", line):
        n[m.group(1)] = int(m.group(2))
    elif m := re.match(r"^d([xyz])\s([0-9.eE+-]+)$", line):
        d[m.group(1)] = float(m.group(2))
check(n == {"x": nx, "y": ny, "z": nz}, f"grid extent {n}")
for a, ax in enumerate("xyz"):
    check_near(d.get(ax, 0), vol.spacing[a] * 1e-3, 1e-12, f"d{ax} in metres")
check(sorted(mats) == sorted(i for i in idx.values() if i), f"tissue list indices {sorted(mats)}")
for tid, i in idx.items():
    if tid:
        name, rgb = mats[i]
        check(name == vol.tissues[tid]["name"].replace(" ", "_"), f"name of {i}: {name}")
        for c in range(3):
            check_near(rgb[c], vol.tissues[tid]["rgb"][c] / 255, 1e-6, f"colour of {i}")

vp("export", "vol.vdb", "--to", "nict", "--freq", "1kHz", "-o", "nict.raw")
raw = np.fromfile("nict.raw", dtype=np.uint8)
check(raw.size == nx * ny * nz and (raw.reshape(nz, ny, nx) == want).all(), "nict.raw: headerless uint8 x fastest")
side = {l.split("\t")[0]: l.rstrip("\n").split("\t")[1:] for l in open("nict.txt") if not l.startswith("#")}
check([int(x) for x in side["dims"]] == [nx, ny, nz], f"sidecar dims {side['dims']}")
check_near(float(np.abs(np.array([float(x) for x in side["spacing_mm"]]) - vol.spacing).max()), 0, 1e-9, "spacing_mm")
check_near(float(np.abs(np.array([float(x) for x in side["origin_mm"][:3]]) - vol.origin).max()), 0, 1e-9, "origin_mm")
check_near(float(side["frequency_Hz"][0]), 1e3, 0, "sidecar frequency_Hz")
props = vol.props(1e3)
for tid, i in idx.items():
    row = side[str(i)]
    check(int(row[0]) == tid, f"sidecar index {i} -> id {row[0]}")
    check_near(float(row[2]), props[tid][0], 1e-6 * props[tid][0], f"sidecar eps_r of {i}")
    check_near(float(row[3]), props[tid][1], 1e-6 * max(props[tid][1], 1e-4), f"sidecar sigma of {i}")
done()
