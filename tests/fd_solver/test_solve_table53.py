"""The study's Table 5.3 case on the head phantom: C3-Fp2, 2 mA, dry skin (0.0002 S/m), 5 x 5 cm
saline pads: V0 is reported (the study had 19.3 V), the exact voltage responses sum to one and
the skin dominates them (study: S_skin 0.81, every other tissue below 0.02); wet skin (0.25 S/m)
lowers V0 and the skin's share. At 2 mm to keep the suite fast; docs/validation.md has 1 mm."""
import json

from vptest import check, done, vp

vp("phantom", "head", "--res", "2", "-o", "head2.vdb")
vp("solve", "head2.vdb", "--anode", "C3", "--cathode", "Fp2", "--current", "2mA", "--no-png", "--output", "dry")
r = json.load(open("dry/results.json"))
S = {t["name"]: t["S"] for t in r["tissues"]}
print(f"dry skin: V0 {r['V0_V']:.3f} V, S = " + ", ".join(f"{k} {v:.4f}" for k, v in S.items() if v > 1e-4))
check(r["input"]["conductivities_S_per_m"]["skin"] == 0.0002, "dry skin from Table 5.1")
check(5 < r["V0_V"] < 60, f"V0 {r['V0_V']} V in the range of the study's 19.3 V")
check(abs(sum(S.values()) - 1) < 1e-6, f"responses sum to 1: {sum(S.values())}")
check(S["skin"] > 0.5, f"skin dominates S: {S['skin']}")
check(all(v < 0.1 * S["skin"] for k, v in S.items() if k != "skin"), "every other tissue below a tenth of the skin")
check(S.get("muscle", 0) < S["fat"], "C3-Fp2: muscle below fat (little muscle in the current path)")
vp("solve", "head2.vdb", "--anode", "C3", "--cathode", "Fp2", "--sigma", "skin=0.25", "--no-png", "--output", "wet")
w = json.load(open("wet/results.json"))
Sw = {t["name"]: t["S"] for t in w["tissues"]}
print(f"wet skin: V0 {w['V0_V']:.3f} V, S_skin {Sw['skin']:.4f}")
check(w["V0_V"] < 0.5 * r["V0_V"], f"wet skin lowers V0: {w['V0_V']} vs {r['V0_V']}")
check(Sw["skin"] < S["skin"], "wet skin carries a smaller share of the response")
done()
