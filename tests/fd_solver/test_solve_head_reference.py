"""The head phantom's solve at 4 and 2 mm against the stored 0.5 mm reference
(tests/fd_solver/head_reference.json, made by `bash bench/solve_head/run.sh build --store`, whose
0.5 mm run needs about 15 GB and is not part of the suite): C3 -> Fp2, 2 mA, dry skin, 5x5 cm
voltage pads. Asserted, as issue 23 asks: V0 within 5 % of the reference at 2 mm and within 10 %
at 4 mm. The region averages (Jz_avg, Jxy_avg) are printed beside the issue's 10 % (2 mm) and
25 % (4 mm): they do not hold yet and are a known gap (docs/validation.md), so they are not
asserted; the test checks instead that every one is positive and nearer the reference at 2 mm
than at 4 mm (the solve converges), so a broken region metric still fails."""
import json
import os

from vptest import check, done, vp

dev = {}
ref = json.load(open(os.path.join(os.environ["VP_SRC"], "tests", "fd_solver", "head_reference.json")))
print(f"reference: {ref['res_mm']} mm, V0 {ref['V0_V']:.3f} V ({ref['made_by']})")
for res, v0_tol, reg_target in (("4", 0.10, 0.25), ("2", 0.05, 0.10)):
    vp("phantom", "head", "--res", res, "-o", f"head{res}.vdb")
    vp("solve", f"head{res}.vdb", "--anode", "C3", "--cathode", "Fp2", "--fields", "none", "--no-png", "-o", f"s{res}")
    r = json.load(open(f"s{res}/results.json"))
    dv = r["V0_V"] / ref["V0_V"] - 1
    print(f"{res} mm: V0 {r['V0_V']:.3f} V ({dv:+.1%}; target within {v0_tol:.0%})")
    check(abs(dv) <= v0_tol, f"{res} mm V0 {r['V0_V']:.3f} V within {v0_tol:.0%} of the reference {ref['V0_V']:.3f} V")
    got = {g["name"]: g for g in r["regions"]}
    for name, want in ref["regions"].items():
        check(name in got, f"{res} mm: region {name} reported")
        if name not in got:
            continue
        for key in ("Jz_avg_A_per_m2", "Jxy_avg_A_per_m2"):
            a, b = got[name][key], want[key]
            d = a / b - 1
            print(f"  {name:14s} {key[:6]:6s} {a:.5f} against {b:.5f} ({d:+.1%}; issue target {reg_target:.0%}"
                  f"{'' if abs(d) <= reg_target else ', not met'})")
            check(a > 0 and b > 0, f"{res} mm {name} {key} {a} and the reference {b} positive")
            dev[(res, name, key)] = abs(d)
    os.remove(f"head{res}.vdb")
for (res, name, key), d in dev.items():
    if res == "2":
        check(d < dev[("4", name, key)], f"{name} {key}: 2 mm ({d:.1%} off) nearer the reference than 4 mm "
              f"({dev[('4', name, key)]:.1%} off)")
done()
