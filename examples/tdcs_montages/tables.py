#!/usr/bin/env python3
"""Prints the study's tables from sweep folders (docs/study.md): the V0 and responses of the six
cases of study.json, the Eq. 5.1 averages of Fig. 5.10 per lobe, and Table 5.3 from table53.json,
each beside the study's numbers.   Usage: tables.py STUDY_DIR [TABLE53_DIR]"""
import csv
import os
import sys

REGIONS = ("frontal", "parietal", "occipital", "temporal", "motor", "somatosensory")
MONTAGES = ("C3-Fp2", "C3-shoulder_right", "C3-shoulder_left")
# dissertation Table 5.3: V0 (V), V for +20% and S x 10^3 per tissue group
STUDY_V0 = {"C3-Fp2": 19.334, "C3-shoulder_right": 21.84, "C3-shoulder_left": 21.99}
STUDY_S = {"C3-Fp2": [813, 11, 0, 5, 3, 1], "C3-shoulder_right": [801, 18, 9, 2, 2, 0],
           "C3-shoulder_left": [802, 17, 10, 2, 3, 0]}
GROUPS = {"skin": ["skin"], "fat": ["fat"], "muscle": ["muscle"], "bone": ["skull", "jaw", "spine", "scapula", "humerus"],
          "csf": ["csf", "ventricles"], "brain": ["grey_matter", "white_matter", "cerebellum"]}


def rows(d):
    return {r["case"]: r for r in csv.DictReader(open(os.path.join(d, "sweep.csv")))}


def f(r, k):
    return float(r[k]) if r.get(k) not in (None, "", "nan") else float("nan")


R = rows(sys.argv[1])
print("Study cases (study.json): V0, exact voltage response S x 10^3 of the skin (study's S is the +20% difference)")
print(f"{'case':26s} {'V0 V':>8s} {'study':>7s} {'S skin':>7s} {'fat':>5s} {'muscle':>6s} {'|J| WM':>8s} {'|J| GM':>8s}  (A/m^2)")
for m in MONTAGES:
    for s in ("dry", "wet"):
        r = R.get(f"{m}/{s}")
        if not r:
            continue
        st = f"{STUDY_V0[m]:7.2f}" if s == "dry" else "      -"
        print(f"{m + '/' + s:26s} {f(r, 'V0_V'):8.3f} {st} {1e3 * f(r, 'tissue_skin_S'):7.0f} {1e3 * f(r, 'tissue_fat_S'):5.0f} "
              f"{1e3 * f(r, 'tissue_muscle_S'):6.0f} {f(r, 'tissue_white_matter_J_mean_A_per_m2'):8.5f} "
              f"{f(r, 'tissue_grey_matter_J_mean_A_per_m2'):8.5f}")
for comp in ("Jz", "Jxy"):
    print(f"\nFig. 5.10 ({comp}_avg / J_in, Eq. 5.1; J_in = 0.8 A/m^2)")
    print(f"{'case':26s} " + " ".join(f"{g[:9]:>9s}" for g in REGIONS) + f" {'grey':>9s} {'white':>9s}")
    for s in ("dry", "wet"):
        for m in MONTAGES:
            r = R.get(f"{m}/{s}")
            if not r:
                continue
            vals = [f(r, f"region_{g}_{comp}_avg_per_J_in") for g in REGIONS]
            vals += [f(r, f"tissue_{t}_{comp}_avg_per_J_in") for t in ("grey_matter", "white_matter")]
            print(f"{m + '/' + s:26s} " + " ".join(f"{v:9.4f}" for v in vals))
if len(sys.argv) > 2:
    T = rows(sys.argv[2])
    print("\nTable 5.3 (dry skin): V for +20% of one tissue group; S_fd = -(dV/V0)/0.2 as the study computes it,"
          " S exact (x 10^3), study's S in brackets")
    print(f"{'montage':20s} {'V0 V':>8s} " + " ".join(f"{g:>22s}" for g in GROUPS))
    for m in MONTAGES:
        b = T.get(f"{m}/table5.1")
        if not b:
            continue
        v0 = f(b, "V0_V")
        cells = []
        for i, (g, ts) in enumerate(GROUPS.items()):
            r = T.get(f"{m}/{g}+20%")
            v = f(r, "V0_V") if r else float("nan")
            s = sum(f(b, f"tissue_{t}_S") for t in ts)
            cells.append(f"{v:7.3f} {1e3 * (v0 - v) / v0 / 0.2:4.0f} {1e3 * s:4.0f} [{STUDY_S[m][i]:3d}]")
        print(f"{m:20s} {v0:8.3f} " + " ".join(f"{c:>22s}" for c in cells))
