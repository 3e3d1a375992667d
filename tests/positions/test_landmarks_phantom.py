"""Landmarks found on the skin of the built-in head phantom (1 mm) lie within 3 mm of the phantom's
own landmarks (placed by bisection on its continuous anatomy, voxelize/phantom_head.c), on both
sides alike; the distances `detect` reports against the stored landmarks agree with ours. The
2 mm errors are printed for docs/positions.md. A volume without a face, and a non-MNI volume
given --method mni, fail with one line."""
import json
import math

from vptest import check, check_near, done, fails_cleanly, vp

NAMES = ["nasion", "inion", "preauricular_left", "preauricular_right", "vertex"]


def run(res):
    f = f"head{res}.vdb"
    vp("phantom", "head", "--res", res, "-o", f)
    builtin = {l["name"]: l["xyz_mm"] for l in json.loads(vp("info", f, "--json").stdout)["landmarks"]}
    found = json.loads(vp("landmarks", "detect", f, "--json").stdout)
    errs = {}
    for l in found["landmarks"]:
        e = math.dist(l["xyz_mm"], builtin[l["name"]])
        errs[l["name"]] = e
        check_near(l["distance_to_user_mm"], e, 1e-6, f"{res} mm: {l['name']} distance reported")
    print(f"head phantom {res} mm: " + ", ".join(f"{n} {errs[n]:.1f} mm" for n in NAMES))
    return found, errs


found, errs = run("1")
check(sorted(errs) == sorted(NAMES), f"landmarks found: {sorted(errs)}")
for n in NAMES:
    check(errs[n] <= 3.0, f"1 mm: {n} is {errs[n]:.2f} mm from the built-in one (limit 3 mm)")
lm = {l["name"]: l["xyz_mm"] for l in found["landmarks"]}
# the phantom is mirror-symmetric: so are the preauricular points, and the midsagittal plane is x = 0
check_near(lm["preauricular_left"][0], -lm["preauricular_right"][0], 0.01, "left/right x")
check_near(lm["preauricular_left"][1], lm["preauricular_right"][1], 0.01, "left/right y")
plane = found["midsagittal_plane"]
check(abs(plane[0] - 1) < 1e-6 and abs(plane[3]) < 0.01, f"midsagittal plane {plane}")
run("2")  # printed, not asserted: docs/positions.md gives both

# no face: a sphere; not MNI: a small sphere far from the published fiducials
vp("phantom", "sphere", "--radii", "40,45,50", "--sigma", "1,0.01,1", "--res", "2", "-o", "s.vdb")
fails_cleanly(["landmarks", "detect", "s.vdb", "-o", "x.vdb"], ["x.vdb"], "landmark detection")
fails_cleanly(["landmarks", "detect", "s.vdb", "--method", "mni"], [], "not in MNI space")
fails_cleanly(["landmarks", "detect", "s.vdb", "--method", "magic"], [], "--method")
done()
