"""The outside mesh tools the surface tests hold our files to: admesh (Debian's STL checker) and
Gmsh (reads STL and NASTRAN, tetrahedralises the enclosed volume with its default 3D algorithm).
"""
import json
import re
import subprocess

from vptest import check

# admesh's counts of what it had to repair; each must be 0 for a clean closed STL
ADMESH_REPAIRS = ("Degenerate facets", "Edges fixed", "Facets removed", "Facets added", "Facets reversed",
                  "Backwards edges")


def admesh_clean(path):
    """admesh finds nothing to repair in the STL file at path."""
    out = subprocess.run(["admesh", path], capture_output=True, text=True).stdout
    for key in ADMESH_REPAIRS:
        m = re.search(key + r"\s*:\s*(\d+)", out)
        check(m is not None and int(m.group(1)) == 0, f"admesh {path}: {key} = {m.group(1) if m else '?'}")


def gmsh_tetrahedralises(path, stem):
    """`gmsh -3` reads the surface file at path (STL or NASTRAN), closes it into one volume and fills
    it with tetrahedra, without an error; stem names the .geo and .msh files it leaves."""
    geo = f"{stem}.geo"
    with open(geo, "w") as f:
        f.write(f'Merge "{path}";\nSurface Loop(1) = Surface{{:}};\nVolume(1) = {{1}};\n')
    g = subprocess.run(["gmsh", "-3", "-nt", "1", geo, "-o", f"{stem}.msh"], capture_output=True, text=True)
    ok = g.returncode == 0 and "Error" not in g.stdout + g.stderr
    check(ok, f"gmsh -3 {path}: rc {g.returncode} {(g.stdout + g.stderr)[-600:]}")
    m = re.search(r"(\d+) tetrahedra", g.stdout)
    check(m is not None and int(m.group(1)) > 10, f"gmsh made tetrahedra for {path}")


def decimated_report(r, what, count=20):
    """The report of a `surface ... --json` run r that decimates every tissue: exit 0, zero defects and
    no crossings in all and in each of the count tissue surfaces, each with fewer triangles than it
    was extracted with. Prints the counts; returns the tissues' names."""
    check(r.returncode == 0, f"{what}: exit {r.returncode}\n{r.stderr[-1500:]}")
    sj = json.loads(r.stdout)
    check(sj["defects"] == 0 and sj["crossings"] == [], f"{what}: defects {sj['defects']}, crossings {sj['crossings']}")
    names = [m["name"] for m in sj["surfaces"]]
    check(len(names) == count, f"{what}: {count} tissue surfaces, got {len(names)}")
    for m in sj["surfaces"]:
        check(m["defects"] == 0, f"{what}: {m['name']}: {m['defects']} defects")
        check(m["triangles"] < m["triangles_extracted"], f"{what}: {m['name']} decimated")
        print(f"{what}: {m['name']}: {m['triangles_extracted']} -> {m['triangles']} triangles")
    return names
