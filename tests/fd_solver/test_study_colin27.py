"""The cephalic half of the study (docs/study.md) on the real Colin27 head from ../shared/data
(skipped when absent; Colin27 has no shoulders): examples/tdcs_montages/colin27_c3fp2.json, C3-Fp2
with landmarks found on the skin, 5 x 5 cm pads, 2 mA, the study's Table 5.1 conductivities, dry
and wet skin. Checked: the spec's conductivities are Table 5.1's; both pads sit on the scalp at
their 10-20 places (C3 within 10 mm of FieldTrip's published position projected onto this skin is
checked in test_landmarks_colin27; here: left-superior and right-frontal) with a full contact
area; V0 I equals the power summed over the faces; the responses sum to 1; dry skin takes most of
the power (as in the study's Table 5.3, S_skin 813e-3 by +20% difference, i.e. at least 0.81
exact) and the skin's voltage S_skin V0 is the through-resistance of a scalp 0.5..8 mm thick under
two 25 cm^2 pads (printed: the effective thickness); wet skin lowers V0 by far more than it lowers the current in the brain (the
study's "the cephalic montage is much less sensitive to variations in skin properties")."""
import csv
import json
import os
import shutil

from vptest import VP_SRC, check, check_near, done, need_data, vp

hdr = need_data("colin27/atlas.hdr")
EX = os.path.join(VP_SRC, "examples", "tdcs_montages")
shutil.rmtree("colin_study", ignore_errors=True)
vp("convert", hdr, "colin27.vdb", "--tissues", "colin27")
spec = json.load(open(os.path.join(EX, "colin27_c3fp2.json")))
T51 = {"fat": 0.0377, "muscle/skin": 0.202, "skull": 0.0756, "CSF": 2.0, "grey matter": 0.0275,
       "glial matter": 0.0275, "white matter": 0.0277}
for v in spec["axes"][1]["conductivities"]:
    for t, s in T51.items():
        check(v["set"].get(t) == s, f"{v['name']}: {t} at Table 5.1's {s} S/m, got {v['set'].get(t)}")
skin = {v["name"]: v["set"]["skin"] for v in spec["axes"][1]["conductivities"]}
check(skin == {"dry": 0.0002, "wet": 0.25}, f"dry and wet skin: {skin}")
vp("sweep", "colin27.vdb", "--landmarks", "auto", "--spec", os.path.join(EX, "colin27_c3fp2.json"), "-o", "colin_study")
R = {r["case"]: r for r in csv.DictReader(open("colin_study/sweep.csv"))}
J = {c["case"]: c for c in json.load(open("colin_study/sweep.json"))["cases"]}
check(sorted(R) == ["C3-Fp2/dry", "C3-Fp2/wet"], f"two cases: {sorted(R)}")
for name, r in R.items():
    check(r["ok"] == "1", f"{name} finished: {r['error']!r}")
    V0, P = float(r["V0_V"]), float(r["power_W"])
    check_near(V0 * 0.002, P, 1e-3 * P, f"{name}: V0 I equals the power dissipated in the faces")
    S = {k[7:-2]: float(v) for k, v in r.items() if k.startswith("tissue_") and k.endswith("_S") and v not in ("", "nan")}
    check_near(sum(S.values()), 1.0, 1e-6, f"{name}: the responses sum to 1")
    el = {e["position"]: e for e in J[name]["electrodes"]}
    x, y, z = el["C3"]["position_mm"]
    check(x < -40 and z > 40, f"{name}: C3 on the left, high on the head: {el['C3']['position_mm']}")
    x, y, z = el["Fp2"]["position_mm"]
    check(x > 10 and y > 60, f"{name}: Fp2 right frontal: {el['Fp2']['position_mm']}")
    for e in el.values():
        check(0.9 * 25 < e["contact_area_cm2"] < 1.2 * 25, f"{name}: {e['position']} contact {e['contact_area_cm2']:.1f} cm^2")
    print(f"Colin27 {name}: V0 {V0:.3f} V, S skin {S['skin']:.3f}, |J| grey {float(r['region_grey_matter_J_mean_A_per_m2']):.5f} "
          f"white {float(r['region_white_matter_J_mean_A_per_m2']):.5f} A/m^2")
d, w = R["C3-Fp2/dry"], R["C3-Fp2/wet"]
Sd = float(d["tissue_skin_S"])
check(Sd > 0.81, f"dry skin takes most of the power: S_skin {Sd:.3f}")
check(float(w["tissue_skin_S"]) < 0.5 * Sd, "wet skin carries a far smaller share")
# the skin under two 25 cm^2 pads: V = S_skin V0 is the voltage over the skin; it is the skin's
# through-resistance 2 t / (sigma A) I for an effective thickness t, which must be a real scalp's
# (less than t where the current also spreads along the skin)
t_eff = float(d["V0_V"]) * Sd / 0.002 * 0.0002 * 25e-4 / 2 * 1e3
print(f"dry skin: effective thickness under the pads {t_eff:.2f} mm")
check(0.5 < t_eff < 8, f"the dry-skin voltage is the two pads' through-skin resistance: t = {t_eff:.2f} mm")
vr = float(w["V0_V"]) / float(d["V0_V"])
jr = float(w["region_brain_J_mean_A_per_m2"]) / float(d["region_brain_J_mean_A_per_m2"])
check(vr < 0.1 and jr > 0.8, f"wet skin: V0 x {vr:.3f}, brain mean |J| x {jr:.3f}")
done()
