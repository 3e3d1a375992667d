"""voxphantom solve on bad input: every case exits non-zero with one error line and leaves no
output folder and no temporary files (electrode off the body, unknown 10-20 name, overlapping
pads, NaN or negative conductivity, zero current, currents not summing to zero, electrodes on
unconnected bodies, a solve that cannot reach --tol within --max-iter)."""
import json
import shutil
import os

import nibabel as nib
import numpy as np

from vptest import check, done, fails_cleanly, vp, write_two_blocks

for d in ['out', 'g2']:  # a rerun in the same work folder starts clean
    shutil.rmtree(d, ignore_errors=True)

vp("phantom", "sphere", "--radii", "85,90,95", "--sigma", "1,0.01,1", "--res", "4", "-o", "s4.vdb")
base = ["solve", "s4.vdb", "--output", "out", "--no-png"]
out = ["out"]

fails_cleanly(base + ["--anode", "0,0,108", "--cathode", "Fp2"], out, must_say="off the body")
fails_cleanly(base + ["--anode", "0,0,300", "--cathode", "Fp2"], out, must_say="outside the grid")
fails_cleanly(base + ["--anode", "1e308,0,0", "--cathode", "Fp2"], out, must_say="outside the grid")
fails_cleanly(base + ["--anode", "C3", "--cathode", "C3"], out, must_say="the pads overlap")
fails_cleanly(base + ["--anode", "C3", "--cathode", "Fp2", "--threads", "100000"], out, must_say="--threads")
fails_cleanly(base + ["--anode", "C3", "--cathode", "Fp2", "--threads", "-1"], out, must_say="--threads")
fails_cleanly(base + ["--anode", "C9", "--cathode", "Fp2"], out, must_say="C9")
fails_cleanly(base + ["--anode", "C3", "--cathode", "-70,0,60"], out, must_say="overlaps")
fails_cleanly(base + ["--anode", "C3", "--cathode", "Fp2", "--sigma", "brain=nan"], out, must_say="brain")
fails_cleanly(base + ["--anode", "C3", "--cathode", "Fp2", "--sigma", "skull=-0.01"], out, must_say="skull")
fails_cleanly(base + ["--anode", "C3", "--cathode", "Fp2", "--sigma", "bone=1"], out, must_say="bone")
fails_cleanly(base + ["--anode", "C3", "--cathode", "Fp2", "--current", "0"], out, must_say="current")
fails_cleanly(base + ["--anode", "C3", "--cathode", "Fp2", "--max-iter", "1"], out, must_say="max-iter")
fails_cleanly(base + ["--anode", "C3", "--cathode", "Fp2", "--pad-sigma", "-2"], out, must_say="pad-sigma")

with open("unbalanced.json", "w") as f:
    json.dump({"electrodes": [{"position": "C3", "current": "2mA"}, {"position": "Fp2", "current": "-1mA"}]}, f)
fails_cleanly(["solve", "s4.vdb", "--output", "out", "--montage", "unbalanced.json"], out, must_say="sum")
fails_cleanly(["solve", "s4.vdb", "--output", "out", "--montage", "missing.json"], out, must_say="missing.json")
# a montage file's "bc" and --bc must agree (the file used to win silently)
with open("bc_current.json", "w") as f:
    json.dump({"bc": "current", "electrodes": [{"position": "C3", "current": "2mA"}, {"position": "Fp2", "current": "-2mA"}]}, f)
fails_cleanly(["solve", "s4.vdb", "--output", "out", "--montage", "bc_current.json", "--bc", "voltage"], out,
              must_say="bc_current.json")

# two separate conducting blocks: no conducting path between the electrodes
write_two_blocks()
fails_cleanly(["solve", "two.nii", "--tissues", "two.tsv", "--output", "out", "--pad-size", "10x10", "--anode", "-20,0,17",
               "--cathode", "20,0,17"], out, must_say="not connected")

# pad sizes are decimal millimetres: strtod's hexadecimal ("0x50" would be 80 mm) and infinities are refused
for size in ("0x50", "0X5", "inf", "50xinf", "10x", "nan"):
    fails_cleanly(["solve", "two.nii", "--tissues", "two.tsv", "--output", "out", "--pad-size", size, "--anode",
                   "-20,0,17", "--cathode", "-20,0,-17"], out, must_say="pad size")

# and the same command on one block succeeds (the failures above are not the set-up's fault)
r = vp("solve", "two.nii", "--tissues", "two.tsv", "--output", "out", "--pad-size", "10x10", "--no-png", "--anode",
       "-20,0,17", "--cathode", "-20,0,-17")
check(os.path.exists("out/results.json"), "a good run writes results.json")
check("left out" in r.stderr, f"the block without an electrode is reported: {r.stderr!r}")
done()
