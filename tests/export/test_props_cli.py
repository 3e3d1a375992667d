"""`voxphantom props`: published Gabriel 1996 values at 900 MHz (muscle 55.0 / 0.943 S/m, blood
61.4 / 1.54 S/m, within 0.5%), sweeps against an independent NumPy evaluation of the model, the
tissue list, and every row of the shipped tissue tables mapped to a Gabriel tissue."""
import csv
import io
import json
import os

from exportlib import cole_cole, gabriel_table, norm
from vptest import check, check_near, done, fails_cleanly, vp

for tissue, eps, sig in (("muscle", 55.0, 0.943), ("blood", 61.4, 1.54)):
    r = json.loads(vp("props", "--tissue", tissue, "--freq", "900MHz", "--json").stdout)
    check_near(r["eps_r"], eps, 0.005 * eps, f"{tissue} eps_r at 900 MHz")
    check_near(r["sigma_S_per_m"], sig, 0.005 * sig, f"{tissue} sigma at 900 MHz")
    check_near(r["frequency_Hz"], 900e6, 0, "frequency echoed in Hz")

tab = gabriel_table()
rows = list(csv.DictReader(io.StringIO(vp("props", "--tissue", "grey_matter", "--tissue", "SkinDry", "--sweep",
                                          "10Hz:100GHz:41", "--csv").stdout)))
check(len(rows) == 82, f"{len(rows)} sweep rows, want 2 x 41")
check_near(float(rows[0]["frequency_Hz"]), 10, 1e-9, "sweep starts at 10 Hz")
check_near(float(rows[40]["frequency_Hz"]), 100e9, 1, "sweep ends at 100 GHz")
for r in rows:
    e, s = cole_cole(tab[norm(r["gabriel"])], float(r["frequency_Hz"]))
    check_near(float(r["eps_r"]), e, 1e-6 * e, f"{r['tissue']} eps_r at {r['frequency_Hz']} Hz")
    check_near(float(r["sigma_S_per_m"]), s, 1e-6 * s, f"{r['tissue']} sigma at {r['frequency_Hz']} Hz")
    check(float(r["eps_r"]) > 0 and float(r["sigma_S_per_m"]) > 0, "positive")

lst = json.loads(vp("props", "--list", "--json").stdout)
names = {norm(t["name"]) for t in lst}
check(len(lst) == 61 and {"muscle", "blood", "skindry", "braingreymatter"} <= names, f"{len(lst)} tissues listed")
check(len(vp("props", "--list").stdout.splitlines()) == 61, "plain list: one line per tissue")

# Every row of the shipped tissue tables maps to a Gabriel tissue. The only row allowed without
# one is the electrode saline of table 5.1 (sponges, not body tissue; the table says so).
NOT_TISSUE = {"saline"}
data_dir = os.path.join(os.environ["VP_SRC"], "data")
tables = sorted(f for f in os.listdir(data_dir) if f.startswith("tissues_") and f.endswith(".tsv"))
check(len(tables) >= 1, f"shipped tissue tables: {tables}")
for name in tables:
    path = os.path.join(data_dir, name)
    lines = [l.rstrip("\n").split("\t") for l in open(path) if not l.startswith("#") and l.strip()]
    hdr, body = lines[0], lines[1:]
    g = hdr.index("gabriel")
    unmapped = [(r[0], r[1], r[g]) for r in body if norm(r[g]) not in tab]
    for row in unmapped:
        print(f"{name}: tissue {row[0]} '{row[1]}' has no Gabriel mapping ('{row[2]}')")
    check(all(r[1] in NOT_TISSUE for r in unmapped), f"{name}: body tissues without a Gabriel mapping")
    # props --tissues: one row per tissue, values of the mapped ones, '-' and no values for the rest.
    out = list(csv.DictReader(io.StringIO(vp("props", "--tissues", path, "--freq", "1kHz", "--csv").stdout)))
    check(len(out) == len(body), f"{name}: props --tissues gives one row per tissue")
    for r in out:
        if r["gabriel"] == "-":
            check(r["tissue"] in {u[1] for u in unmapped} and r["sigma_S_per_m"] == "", f"{name}: {r}")
            continue
        e, s = cole_cole(tab[norm(r["gabriel"])], 1e3)
        check_near(float(r["sigma_S_per_m"]), s, 1e-6 * max(s, 1e-6), f"{name} {r['tissue']} sigma at 1 kHz")

with open("bad_table.tsv", "w") as f:
    f.write("id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n1\tgoo\t1\t2\t3\t0.1\tUnobtainium\t0\n")
fails_cleanly(["props", "--tissues", "bad_table.tsv", "--freq", "1kHz"], [], "Unobtainium")
fails_cleanly(["props", "--tissue", "muscle", "--freq", "5Hz"], [], "10 Hz to 100 GHz")
fails_cleanly(["props", "--tissue", "unobtainium", "--freq", "1MHz"], [], "unobtainium")
fails_cleanly(["props", "--tissue", "muscle", "--freq", "9 parsecs"], [], "--freq")
done()
