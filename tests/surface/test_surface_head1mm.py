"""The surfaces' acceptance on the 1 mm head phantom, all 20 tissues through the bench's chain
(`surface --smooth hc:2 --target-triangles 5000`, STL and NASTRAN): zero defects and zero crossings,
in surface's own report and in `check` of all the STL and of all the NASTRAN files together; Gmsh
reads both formats of every tissue and tetrahedralises its volume; admesh finds nothing to repair
in any STL. (test_surface_cli checks the same at 2 mm, where TetGen fails on the decimated skin:
docs/surface.md, Known gaps.)"""
import json

from vpmesh import admesh_clean, decimated_report, gmsh_tetrahedralises
from vptest import check, done, vp

vp("phantom", "head", "--res", "1", "-o", "head.vdb")
r = vp("surface", "head.vdb", "--output", "all", "--format", "stl,nas", "--smooth", "hc:2", "--target-triangles", "5000",
       "--json", ok=False)
every = decimated_report(r, "surface at 1 mm")

# the independent check of all the files together: manifold, outward, no crossings between any pair
for ext in ("stl", "nas"):
    r = vp("check", *[f"all/{n}.{ext}" for n in every], "--json", ok=False)
    check(r.returncode == 0, f"check of the 1 mm {ext} files: exit {r.returncode}\n{r.stdout[-1500:]}")
    check(json.loads(r.stdout)["defects"] == 0, f"check: no defects, no crossings between the 20 {ext} surfaces")

for n in every:
    admesh_clean(f"all/{n}.stl")
    for ext in ("stl", "nas"):
        gmsh_tetrahedralises(f"all/{n}.{ext}", f"m_{n}_{ext}")
done()
