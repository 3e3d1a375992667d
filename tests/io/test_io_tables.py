"""Every Gabriel key in the shipped tissue tables (data/tissues_*.tsv) names a tissue of the
Gabriel 1996 parameter table (compared as core/vp_dielectric.h does: ignoring case, spaces, '_'
and '-', or an alias listed in data/gabriel1996.tsv), and every conductivity is a number >= 0
(or nan for unknown)."""
import glob
import json
import os
import re

from vptest import VP_SRC, check, done, need_data


def norm(s):
    return re.sub(r"[\s_\-]", "", s).lower()


names = {norm(n) for n in json.load(open(need_data("tissue_properties/gabriel1996_parameters.json")))["dielectric_names"]}
gtab = os.path.join(VP_SRC, "data", "gabriel1996.tsv")
if os.path.exists(gtab):
    rows = [l.rstrip("\n").split("\t") for l in open(gtab) if l.strip() and not l.startswith("#")]
    col = rows[0].index("aliases") if "aliases" in rows[0] else None
    for r in rows[1:]:
        if col is not None and len(r) > col and r[col] != "-":
            names |= {norm(a) for a in r[col].split(",")}
tables = sorted(glob.glob(os.path.join(VP_SRC, "data", "tissues_*.tsv")))
check(any(t.endswith("tissues_colin27.tsv") for t in tables), f"tables {tables}")
for path in tables:
    rows = [l.rstrip("\n").split("\t") for l in open(path) if l.strip() and not l.startswith("#")]
    check(rows[0] == ["id", "name", "r", "g", "b", "conductivity", "gabriel", "priority"], f"{path}: header")
    for r in rows[1:]:
        check(len(r) == 8, f"{path}: row {r}")
        if len(r) != 8:
            continue
        check(r[6] == "-" or norm(r[6]) in names, f"{path}: gabriel key {r[6]!r} of {r[1]!r} not in the Gabriel table")
        check(r[5] == "nan" or float(r[5]) >= 0, f"{path}: conductivity {r[5]!r}")
done()
