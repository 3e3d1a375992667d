"""voxphantom solve --sigma-from gabriel:FREQ: every tissue's conductivity comes from the Gabriel
(1996) model at that frequency (compared with `voxphantom props`), the pads stay saline, a
--sigma override still wins, and a frequency outside the model fails cleanly."""
import json
import shutil

from vptest import check, check_near, done, fails_cleanly, vp

for d in ['g', 'g2']:  # a rerun in the same work folder starts clean
    shutil.rmtree(d, ignore_errors=True)

vp("phantom", "head", "--res", "4", "-o", "head4.vdb")
vp("solve", "head4.vdb", "--anode", "C3", "--cathode", "Fp2", "--sigma-from", "gabriel:1kHz", "--sigma", "csf=1.79",
   "--no-png", "--output", "g")
r = json.load(open("g/results.json"))
cond = r["input"]["conductivities_S_per_m"]
for tissue, gabriel in (("muscle", "Muscle"), ("fat", "Fat"), ("grey_matter", "BrainGreyMatter"), ("skull", "BoneCortical")):
    p = json.loads(vp("props", "--tissue", gabriel, "--freq", "1kHz", "--json").stdout)
    check_near(cond[tissue], p["sigma_S_per_m"], 1e-9 * p["sigma_S_per_m"], f"{tissue} at 1 kHz")
check_near(cond["csf"], 1.79, 1e-12, "--sigma overrides the model")
check_near(cond["saline"], 2.0, 1e-12, "pads stay 2 S/m saline")
check(r["V0_V"] > 0 and abs(r["S_sum"] - 1) < 1e-6, "solved")
fails_cleanly(["solve", "head4.vdb", "--anode", "C3", "--cathode", "Fp2", "--sigma-from", "gabriel:1THz", "--output", "g2"],
              ["g2"])
fails_cleanly(["solve", "head4.vdb", "--anode", "C3", "--cathode", "Fp2", "--sigma-from", "cole:1kHz", "--output", "g2"],
              ["g2"], must_say="gabriel")
done()
