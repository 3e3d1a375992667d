"""The study's montage comparison (dissertation chapter 5, docs/study.md) on the head phantom at
2 mm: the shipped spec examples/tdcs_montages/study.json (metrics only) gives the six cases
C3-Fp2 / C3 to the right (contralateral) / to the left (ipsilateral) shoulder x dry / wet skin,
and each of the study's conclusions is checked as it turns out on our phantom:
  I    extracephalic montages: larger mean |J| in white matter                     (holds)
  II   larger Jz_avg in motor and somatosensory cortex, Jxy_avg the same or lower  (holds)
  III  the advantage in II "significantly less apparent" with wet skin: the absolute
       difference shrinks, the relative one does not                               (does not hold)
       and "the cephalic montage is much less sensitive to skin"                   (does not hold)
  IV   less current through the frontal cortex                                     (holds)
  5.6.2 ipsi- and contralateral shoulder within 5% in every brain region           (holds)
  Table 5.3: extracephalic V0 above cephalic                                       (holds, by far
       less than the study's 13%: the dry skin under the pads sets V0 here)
Independent checks: the spec carries the study's setup (Table 5.1 in the volume, 5 x 5 cm saline
pads, 2 mA), V0 I equals the dissipated power summed over the voxel faces (Tellegen), the exact
responses S sum to one, J_in = I / 25 cm^2. Table 5.3's +20% cases (examples/tdcs_montages/
table53.json, C3-Fp2 and the right shoulder) against the exact S at both ends of the step:
d ln V0 / d ln sigma_t = -S_t, so -ln(V/V0) / ln 1.2 is S's mean over the step and lies between
S before and S after it (see the comment at the check for why this, and not the closed-form
bracket of the variational principles, is what holds for the discrete scheme)."""
import csv
import json
import math
import os
import shutil

from vptest import VP_SRC, check, check_near, done, vp

EX = os.path.join(VP_SRC, "examples", "tdcs_montages")
REGIONS = ("frontal", "parietal", "occipital", "temporal", "motor", "somatosensory")
I_IN = 0.002
# the study's Table 5.1 (S/m) against the phantom's tissue table, as `voxphantom info` prints it
TABLE51 = {"skin": 0.0002, "fat": 0.0377, "muscle": 0.202, "skull": 0.0756, "jaw": 0.0756, "spine": 0.0756,
           "scapula": 0.0756, "humerus": 0.0756, "csf": 2, "grey_matter": 0.0275, "white_matter": 0.0277,
           "cerebellum": 0.0475, "eye": 1.5, "tongue": 0.8, "sinus": 0, "lung": 0.0389, "trachea": 0.0389,
           "aorta": 0.7, "vena_cava": 0.7}

for d in ("st", "t53"):
    shutil.rmtree(d, ignore_errors=True)
vp("phantom", "head", "--res", "2", "-o", "head2.vdb")
info = vp("info", "head2.vdb").stdout
sigma = {}
for line in info.splitlines():
    f = line.split()
    if len(f) >= 5 and f[0].isdigit() and f[1] in TABLE51:
        sigma[f[1]] = float(f[4])
for t, s in TABLE51.items():
    check(sigma.get(t) == s, f"Table 5.1: {t} {s} S/m, the phantom has {sigma.get(t)}")

spec = json.load(open(os.path.join(EX, "study.json")))
check(spec["current"] == "2mA" and spec["bc"] == "voltage", "2 mA between fixed-voltage electrodes, as the study")
check(spec["pad"]["shape"] == "rect" and spec["pad"]["size"] == "50x50", "5 x 5 cm pads")
sk = {v["name"]: v["set"] for v in spec["axes"][1]["conductivities"]}
check(sk == {"dry": {"skin": 0.0002}, "wet": {"skin": 0.25}}, f"dry skin (Table 5.1) and wet skin 0.25 S/m: {sk}")
spec["fields"], spec["png"] = "none", False
json.dump(spec, open("study2.json", "w"))
vp("sweep", "head2.vdb", "--spec", "study2.json", "-o", "st")
R = {r["case"]: r for r in csv.DictReader(open("st/sweep.csv"))}
check(sorted(R) == sorted(f"{m}/{s}" for m in ("C3-Fp2", "C3-shoulder_right", "C3-shoulder_left") for s in ("dry", "wet")),
      f"the six cases: {sorted(R)}")
CEPH, CONTRA, IPSI = "C3-Fp2", "C3-shoulder_right", "C3-shoulder_left"


def val(case, col):
    return float(R[case][col])


def reg(case, region, what):
    return val(case, f"region_{region}_{what}")


def tis(case, tissue, what):
    return val(case, f"tissue_{tissue}_{what}")


# independent checks of every case
for name, r in R.items():
    check(r["ok"] == "1", f"{name} finished: {r['error']!r}")
    check_near(val(name, "V0_V") * I_IN, val(name, "power_W"), 1e-3 * val(name, "power_W"),
               f"{name}: V0 I equals the power dissipated in the faces")
    S = [float(v) for k, v in r.items() if k.startswith("tissue_") and k.endswith("_S") and v not in ("", "nan")]
    check_near(sum(S), 1.0, 1e-6, f"{name}: the voltage responses sum to 1")
    check_near(val(name, "J_in_A_per_m2"), I_IN / 25e-4, 1e-9, f"{name}: J_in = 2 mA / 25 cm^2")
    print(f"{name:24s} V0 {val(name, 'V0_V'):7.3f} V  S skin {tis(name, 'skin', 'S'):.3f} fat {tis(name, 'fat', 'S'):.3f} "
          f"muscle {tis(name, 'muscle', 'S'):.3f}  |J| WM {tis(name, 'white_matter', 'J_mean_A_per_m2'):.5f} A/m^2")
    print("    Jz/Jin  " + " ".join(f"{g[:5]} {reg(name, g, 'Jz_avg_per_J_in'):.4f}" for g in REGIONS))
    print("    Jxy/Jin " + " ".join(f"{g[:5]} {reg(name, g, 'Jxy_avg_per_J_in'):.4f}" for g in REGIONS))

for skin in ("dry", "wet"):
    c, e = f"{CEPH}/{skin}", [f"{CONTRA}/{skin}", f"{IPSI}/{skin}"]
    # I. white matter
    for x in e:
        a, b = tis(x, "white_matter", "J_mean_A_per_m2"), tis(c, "white_matter", "J_mean_A_per_m2")
        check(a > b, f"I ({skin}): {x} mean |J| in white matter {a:.5f} above cephalic {b:.5f}")
    # II. motor and somatosensory: Jz larger, Jxy the same (within 5%) or lower
    for x in e:
        for g in ("motor", "somatosensory"):
            a, b = reg(x, g, "Jz_avg_A_per_m2"), reg(c, g, "Jz_avg_A_per_m2")
            check(a > b, f"II ({skin}): {x} {g} Jz_avg {a:.5f} above cephalic {b:.5f}")
            a, b = reg(x, g, "Jxy_avg_A_per_m2"), reg(c, g, "Jxy_avg_A_per_m2")
            check(a < 1.05 * b, f"II ({skin}): {x} {g} Jxy_avg {a:.5f} the same or below cephalic {b:.5f}")
    # Fig. 5.10a: "the vertical component of current density in every subregion increases"
    for x in e:
        for g in REGIONS:
            a, b = reg(x, g, "Jz_avg_A_per_m2"), reg(c, g, "Jz_avg_A_per_m2")
            check(a > b, f"Fig. 5.10a ({skin}): {x} {g} Jz_avg {a:.5f} above cephalic {b:.5f}")
    # IV. the frontal cortex carries less current
    for x in e:
        a, b = reg(x, "frontal", "J_mean_A_per_m2"), reg(c, "frontal", "J_mean_A_per_m2")
        check(a < b, f"IV ({skin}): {x} frontal mean |J| {a:.5f} below cephalic {b:.5f}")
    # 5.6.2: the shoulder does not matter above the neck
    for g in REGIONS:
        for m in ("Jz_avg_A_per_m2", "Jxy_avg_A_per_m2", "J_mean_A_per_m2", "E_mean_V_per_m"):
            a, b = reg(e[0], g, m), reg(e[1], g, m)
            check(abs(a - b) <= 0.05 * 0.5 * (a + b), f"5.6.2 ({skin}): {g} {m} contra {a:.5g} vs ipsi {b:.5g} within 5%")
    for t in ("grey_matter", "white_matter", "cerebellum"):
        a, b = tis(e[0], t, "J_mean_A_per_m2"), tis(e[1], t, "J_mean_A_per_m2")
        check(abs(a - b) <= 0.05 * 0.5 * (a + b), f"5.6.2 ({skin}): {t} mean |J| contra {a:.5g} vs ipsi {b:.5g} within 5%")

# Table 5.3: extracephalic V0 above cephalic, but by far less than the study's 21.84 / 19.33
for x in (CONTRA, IPSI):
    a, b = val(f"{x}/dry", "V0_V"), val(f"{CEPH}/dry", "V0_V")
    print(f"V0 {x} / cephalic = {a / b:.4f} (study {21.84 / 19.334:.4f} / {21.99 / 19.334:.4f})")
    check(a > b, f"V0 (dry): {x} {a:.3f} V above cephalic {b:.3f} V")
    check(a < 1.05 * b, f"V0 (dry): {x} within 5% of cephalic ({a:.3f} vs {b:.3f} V): the skin under the pads sets V0")
    check(tis(f"{x}/dry", "skin", "S") > 0.9 and tis(f"{CEPH}/dry", "skin", "S") > 0.9,
          "dry skin takes over 90% of the power in every montage")
# why: the voltage over the skin, S_skin V0, is the through-resistance of the phantom's 2 mm skin
# (docs/phantoms.md) under two 25 cm^2 pads, 2 t / (sigma A) = 8000 ohm, whatever the montage
for m in (CEPH, CONTRA, IPSI):
    r_skin = tis(f"{m}/dry", "skin", "S") * val(f"{m}/dry", "V0_V") / I_IN
    check(abs(r_skin / (2 * 0.002 / (0.0002 * 25e-4)) - 1) < 0.1, f"{m}: skin resistance {r_skin:.0f} ohm within 10% of 8000")

# III. with wet skin the extracephalic advantage in Jz shrinks in A/m^2, not relative to cephalic
for x in (CONTRA, IPSI):
    for g in ("motor", "somatosensory"):
        jd, jw = reg(f"{x}/dry", g, "Jz_avg_A_per_m2"), reg(f"{x}/wet", g, "Jz_avg_A_per_m2")
        cd, cw = reg(f"{CEPH}/dry", g, "Jz_avg_A_per_m2"), reg(f"{CEPH}/wet", g, "Jz_avg_A_per_m2")
        print(f"III {x} {g}: Jz extra - cephalic {jd - cd:.5f} (dry) {jw - cw:.5f} (wet) A/m^2, "
              f"ratio {jd / cd:.3f} (dry) {jw / cw:.3f} (wet)")
        check(jw - cw < jd - cd, f"III: {x} {g} the difference shrinks in A/m^2 ({jd - cd:.5f} -> {jw - cw:.5f})")
        check(jw / cw > 0.95 * jd / cd,
              f"III does not hold relatively: {x} {g} ratio {jd / cd:.3f} (dry) -> {jw / cw:.3f} (wet), not 5% lower")
        # "the cephalic montage is much less sensitive to variations in skin properties": it is not
        dc, de = 1 - cw / cd, 1 - jw / jd
        check(0.5 * de < dc < 2 * de,
              f"III: {g} wet skin lowers Jz by {100 * dc:.1f}% (cephalic) and {100 * de:.1f}% ({x}): alike")

# Table 5.3: +20% of each tissue bracket the exact S (C3-Fp2 and the contralateral shoulder)
spec = json.load(open(os.path.join(EX, "table53.json")))
spec["axes"][0]["montages"] = spec["axes"][0]["montages"][:2]
check(spec["tol"] <= 1e-9, "Table 5.3 at a tight tolerance: a response of 1e-3 moves V0 by 2e-4 of itself")
json.dump(spec, open("t53.json", "w"))
vp("sweep", "head2.vdb", "--spec", "t53.json", "-o", "t53")
T = {r["case"]: r for r in csv.DictReader(open("t53/sweep.csv"))}
GROUPS = {"skin+20%": ["skin"], "fat+20%": ["fat"], "muscle+20%": ["muscle"],
          "bone+20%": ["skull", "jaw", "spine", "scapula", "humerus"], "csf+20%": ["csf", "ventricles"],
          "brain+20%": ["grey_matter", "white_matter", "cerebellum"]}
check(len(T) == 2 * (1 + len(GROUPS)), f"Table 5.3: {len(T)} cases")
for m in (CEPH, CONTRA):
    b = T[f"{m}/table5.1"]
    v0 = float(b["V0_V"])
    check_near(v0, val(f"{m}/dry", "V0_V"), 1e-3 * v0, f"{m}: Table 5.3 V0 equals the study sweep's dry case")
    line = []
    for var, ts in GROUPS.items():
        s = sum(float(b[f"tissue_{t}_S"]) for t in ts)
        s1 = sum(float(T[f"{m}/{var}"][f"tissue_{t}_S"]) for t in ts)
        v = float(T[f"{m}/{var}"]["V0_V"])
        sfd = (v0 - v) / v0 / 0.2
        line.append(f"{var[:-4]} V {v:.3f} S_fd {1e3 * sfd:.0f} S {1e3 * s:.0f}")
        check(v <= v0 * (1 + 1e-6), f"{m} {var}: V {v} not above V0 {v0}")
        # The exact responses are the derivative of ln V0: d ln V0 / d ln lambda = -S(lambda) for
        # the group's conductivities times lambda, so L = -ln(V / V0) / ln 1.2 is the mean of S
        # over the step and lies between S at its two ends (the sweep writes both) wherever S
        # changes monotonically over the step: it falls for a tissue in series (the skin) and
        # rises for a shunted one (the brain beside the CSF). The exact S come from the faces'
        # sigma dg/dsigma split and the re-solves from assembling the faces anew, so the two
        # ends check one against the other. The allowance is the old one, 1e-5: it covers the
        # solves' tolerance and S's curvature inside the step where S hardly changes (muscle
        # for C3-Fp2 at 2 mm: S 6.26e-4 and 6.24e-4 at the ends, mean 6.20e-4).
        # What this replaces: Thomson's and Dirichlet's principles with the old currents and
        # potential as trial fields give S/1.2 <= S_fd <= S/(1 + 0.2 S), true of the continuum
        # and of face conductances that are passive in sigma (each concave in sigma and its
        # resistance concave in resistivity: series and parallel connections of the tissues).
        # The sub-voxel faces' moved tangential conductance D = coef (sum w_t sigma_t - series
        # value) is not: D >= 0, D = 0 when the conductivities are equal, D is homogeneous of
        # degree 1, and such a function is concave only if it is 0 everywhere (a concave
        # function with a minimum of 0 at an interior point is 0 on every line through it). No
        # face scheme that hands a cut face's deficit to another face can meet the closed form
        # exactly; the discrete V0 leaves it by D's curvature (about 2e-5 in S_fd at 2 mm),
        # which goes with D's O(h) share of the conductance, while the mean-value bracket holds.
        L = -math.log(v / v0) / math.log(1.2)
        check(min(s, s1) - 1e-5 <= L <= max(s, s1) + 1e-5,
              f"{m} {var}: -ln(V/V0)/ln 1.2 = {L:.6f} between S = {s:.6f} before and {s1:.6f} after the step")
    print(f"Table 5.3 {m}: V0 {v0:.3f} V; " + "; ".join(line))
done()
