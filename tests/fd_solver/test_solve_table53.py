"""The study's Table 5.3 case on the head phantom: C3-Fp2, 2 mA, dry skin (0.0002 S/m), 5 x 5 cm
saline pads, at 2 mm to keep the suite fast (docs/validation.md has 1 mm; the study had 19.3 V).
Bounds come from physics and the phantom's definition, not from earlier runs:
- V0: the dry skin (2 mm shell, docs/phantoms.md) is in series under both pads and 190 times
  more resistive than any tissue beneath, so V0 is the skin's Ohm's-law voltage
  V_skin = I * 2 t / (sigma A) = 16 V plus the rest of the path, which the wet-skin solve
  measures (its skin adds only 16 V * 0.0002/0.25 = 0.013 V). On a voxel grid the pad's contact
  area and the path through the skin are the staircase's, each between 1 and sqrt(3) times the
  smooth values, so V_skin / sqrt(3) <= V0 - V0_wet <= sqrt(3) V_skin. Checked with
  --faces harmonic: the default sub-voxel faces are being reworked for one-voxel layers such
  as this skin (at 2 mm they give less than half of V_skin today).
- S: the exact responses (one adjoint solve) against finite-difference re-solves,
  S_k = -d ln V0 / d ln sigma_k, for the four tissues of largest S, within 2 %. Both come from the
  same discretisation, so the check holds whatever the face scheme; it runs on the 4 mm head
  (default faces) to keep the suite fast. That S sums to 1 holds by construction (scaling every
  conductivity by s scales V0 by 1/s) and proves nothing, so it is not checked.
- wet skin (0.25 S/m) lowers V0 and the skin's share."""
import json
import math

from vptest import check, done, vp

I_A, T_SKIN_M, SIGMA_SKIN, PAD_M2 = 0.002, 0.002, 0.0002, 0.05 * 0.05
V_SKIN = I_A * 2 * T_SKIN_M / (SIGMA_SKIN * PAD_M2)


def solve(vol, out, *extra):
    vp("solve", vol, "--anode", "C3", "--cathode", "Fp2", "--current", "2mA", "--no-png", "--output", out, *extra)
    r = json.load(open(f"{out}/results.json"))
    return r, {t["name"]: t["S"] for t in r["tissues"]}


vp("phantom", "head", "--res", "2", "-o", "head2.vdb")
r, S = solve("head2.vdb", "dry")
print(f"dry skin: V0 {r['V0_V']:.3f} V, S = " + ", ".join(f"{k} {v:.4f}" for k, v in S.items() if v > 1e-4))
check(r["input"]["conductivities_S_per_m"]["skin"] == SIGMA_SKIN, "dry skin from Table 5.1")
check(S["skin"] > 0.5, f"skin dominates S: {S['skin']}")
check(all(v < 0.1 * S["skin"] for k, v in S.items() if k != "skin"), "every other tissue below a tenth of the skin")
check(S.get("muscle", 0) < S["fat"], "C3-Fp2: muscle below fat (little muscle in the current path)")
w, Sw = solve("head2.vdb", "wet", "--sigma", "skin=0.25")
print(f"wet skin: V0 {w['V0_V']:.3f} V, S_skin {Sw['skin']:.4f}")
check(w["V0_V"] < 0.5 * r["V0_V"], f"wet skin lowers V0: {w['V0_V']} vs {r['V0_V']}")
check(Sw["skin"] < S["skin"], "wet skin carries a smaller share of the response")

h, _ = solve("head2.vdb", "dry_harmonic", "--faces", "harmonic")
skin_part = h["V0_V"] - w["V0_V"]
print(f"harmonic faces: V0 {h['V0_V']:.3f} V; V0 - V0_wet = {skin_part:.3f} V against the skin's "
      f"Ohm's-law {V_SKIN:.1f} V (bracket {V_SKIN / math.sqrt(3):.2f} to {V_SKIN * math.sqrt(3):.2f} V)")
check(V_SKIN / math.sqrt(3) <= skin_part <= V_SKIN * math.sqrt(3),
      f"V0 - V0_wet = {skin_part:.3f} V outside the skin's bracket around {V_SKIN:.1f} V")

# S against finite differences: forward re-solves with sigma_k * 1.01 (the log-log secant over 1%
# differs from the derivative by about 0.5% of S (1 - S), far inside the 2% asked for).
vp("phantom", "head", "--res", "4", "-o", "head4.vdb")
b, Sb = solve("head4.vdb", "fd_base")
sig = b["input"]["conductivities_S_per_m"]
top = sorted((k for k in Sb if k != "saline" and sig.get(k, 0) > 0), key=lambda k: -Sb[k])[:4]
H = 0.01
for k in top:
    p, _ = solve("head4.vdb", f"fd_{k}", "--sigma", f"{k}={sig[k] * (1 + H):.17g}")
    s_fd = -math.log(p["V0_V"] / b["V0_V"]) / math.log(1 + H)
    print(f"4 mm: S_{k} exact {Sb[k]:.5f}, finite difference {s_fd:.5f}")
    check(abs(s_fd - Sb[k]) <= 0.02 * abs(Sb[k]), f"S_{k}: exact {Sb[k]:.5f} vs re-solve {s_fd:.5f} (2%)")
check(Sb[top[0]] > 0.1, f"the largest response {top[0]} {Sb[top[0]]:.3f} is a real share")
done()
