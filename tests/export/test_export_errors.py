"""Bad export requests fail with one clear line, a non-zero exit and no partial files: a
frequency outside 10 Hz..100 GHz, no frequency for a format that needs properties, a tissue in
the volume without a Gabriel mapping, more than 255 tissues for a uint8 format, an unknown format,
a missing input. The 300-tissue volume still exports to gprMax (int16 indices)."""
import os

import h5py
import numpy as np

from exportlib import Volume
from vptest import check, done, fails_cleanly, vp

Volume("vol.vdb")
Volume("unmapped.vdb", "unmapped")
many = Volume("many.vdb", "many")

disc = ["bad.xml", "bad.h5", "bad_boxes.xml"]
fails_cleanly(["export", "vol.vdb", "--to", "openems", "--freq", "5Hz", "-o", "bad"], disc, "10 Hz to 100 GHz")
fails_cleanly(["export", "vol.vdb", "--to", "meep", "--freq", "200GHz", "-o", "bad.h5"], ["bad.h5"], "10 Hz to 100 GHz")
fails_cleanly(["export", "vol.vdb", "--to", "openems", "-o", "bad"], disc, "--freq")
fails_cleanly(["export", "vol.vdb", "--to", "gprmax", "-o", "bad"], ["bad.h5", "bad_materials.txt"], "--freq")
fails_cleanly(["export", "unmapped.vdb", "--to", "gprmax", "--freq", "1GHz", "-o", "bad"],
              ["bad.h5", "bad_materials.txt"], "blood")
fails_cleanly(["export", "unmapped.vdb", "--to", "nifti", "--freq", "1GHz", "-o", "bad.nii.gz"],
              ["bad.nii.gz", "bad_eps_r.nii.gz", "bad_sigma.nii.gz"], "no dielectric mapping")
# Without a frequency the unmapped tissue is no problem for a labels-only format.
vp("export", "unmapped.vdb", "--to", "vpop", "-o", "ok_vpop")
check(os.path.exists("ok_vpop.raw") and os.path.exists("ok_vpop.txt"), "vpop without --freq")
for fmt, outs in (("vpop", ["bad.raw", "bad.txt"]), ("nict", ["bad.raw", "bad.txt"]),
                  ("openems", disc)):
    fails_cleanly(["export", "many.vdb", "--to", fmt, "--freq", "1GHz", "-o", "bad"], outs, "300 tissues")
fails_cleanly(["export", "vol.vdb", "--to", "hfss", "-o", "bad"], [], "unknown format")
fails_cleanly(["export", "missing.vdb", "--to", "vpop", "-o", "bad"], ["bad.raw", "bad.txt"], "missing.vdb")
fails_cleanly(["export", "vol.vdb", "--to", "vpop", "--res", "-2", "-o", "bad"], ["bad.raw", "bad.txt"])

vp("export", "many.vdb", "--to", "gprmax", "--freq", "1GHz", "-o", "many_gprmax")
with h5py.File("many_gprmax.h5", "r") as f:
    d = f["data"][()]
    want = np.vectorize(many.index_of_id().get)(many.labels).transpose(2, 1, 0)
    check((d == want).all() and d.max() == 300, f"gprMax int16 indices up to {d.max()}")
check(sum(1 for _ in open("many_gprmax_materials.txt")) == 301, "301 #material lines")
done()
