"""One option vocabulary across every `voxphantom` command, read from the commands' --help with
Python (not from our sources): each short letter means one long option everywhere, every command
that writes names its output -o/--output, --tissues always takes a tissue table, `voxphantom help
CMD` is `CMD --help`, and each command's help states the required options and the documented
defaults, which the parser enforces. The spellings of the previous release (--out, surface
--tissues LIST, -t, -f, props --table) still work for one release, give the same files, and say
so in one line on stderr."""
import filecmp
import os
import re

from vptest import check, done, vp

# The contract (docs/cli.md): options every user may rely on.
REQUIRED = {
    "solve": ["output"], "surface": ["output"], "resample": ["res", "output"], "voxelize": ["output"],
    "phantom": ["output"], "export": ["to", "output"], "cryosim": ["output"], "segment": ["output"],
    "annotate": ["images", "tissues", "output"], "sweep": ["spec", "output"], "leadfield": ["output"],
    "leadfield-eval": ["montage"],
}
DEFAULTS = {
    ("solve", "current"): "2mA", ("solve", "tol"): "1e-8", ("solve", "max-iter"): "200",
    ("solve", "pad-thickness"): "3", ("solve", "pad-shape"): "rect", ("solve", "fields"): "magE,phi",
    ("solve", "crop"): "body", ("surface", "format"): "stl", ("surface", "precision"): "3",
    ("surface", "nas-field"): "small", ("phantom", "res"): "1", ("phantom", "radii"): "85,90,95",
    ("voxelize", "res"): "1", ("cryosim", "noise"): "6", ("cryosim", "seed"): "1",
    ("landmarks", "method"): "geometry", ("sweep", "res"): "2", ("leadfield", "reference"): "Cz",
    ("leadfield", "pad-shape"): "disc", ("solve", "backend"): "native",
}
WRITERS = ["solve", "sweep", "surface", "resample", "voxelize", "phantom", "export", "cryosim", "segment", "annotate",
           "landmarks", "leadfield", "leadfield-eval", "report"]


def commands():
    out = vp("--help").stdout.splitlines()
    i = out.index("commands:")
    return [l.split()[0] for l in out[i + 1:] if l.startswith("  ") and l.strip()]


def options(help_text):
    """{long: (short or None, ARG or None, help)} from the 'options:' section of a --help."""
    lines = help_text.splitlines()
    i = lines.index("options:")
    opts = {}
    for l in lines[i + 1:]:
        if not l.startswith("  "):
            break
        left, text = l[2:32].strip(), l[33:].strip()
        m = re.fullmatch(r"(?:-(\w), )?--([a-z0-9-]+)(?: (\S+))?", left)
        check(m is not None, f"help line not in the table's format: {l!r}")
        if m:
            opts[m.group(2)] = (m.group(1), m.group(3), text)
    return opts


cmds = commands()
check(len(cmds) >= 15, f"commands listed: {cmds}")
helps = {}
letters = {}
for c in cmds:
    r = vp(c, "--help")
    h = vp("help", c)
    check(r.stdout == h.stdout and r.stdout.startswith(f"usage: voxphantom {c}"), f"`help {c}` is `{c} --help`")
    helps[c] = opts = options(r.stdout)
    check("help" in opts and "verbose" in opts and "quiet" in opts, f"{c}: -h -v -q listed")
    check("out" not in opts and "tissue-table" not in opts and "table" not in opts, f"{c}: no old spelling listed")
    for name, (short, arg, text) in opts.items():
        if short:
            letters.setdefault(short, set()).add(name)
        if name == "tissues":
            check(arg == "TSV" and short == "T", f"{c}: --tissues takes a tissue table (-T TSV), got -{short} {arg}")
        if name == "output":
            check(short == "o", f"{c}: --output is -o")
    if c in WRITERS:
        check("output" in opts, f"{c}: writes files and names them with -o/--output")
for short, names in sorted(letters.items()):
    check(len(names) == 1, f"-{short} means one option in every command, not {sorted(names)}")
check("t" not in letters, "-t (four meanings in 0.1) is retired for one release")

# Required options: stated in --help, and a missing one is a usage error naming it.
for c, req in REQUIRED.items():
    opts = helps.get(c, {})
    for name in req:
        check(name in opts and "(required)" in opts[name][2], f"{c} --help: --{name} marked (required)")
        args = [c, "x.vdb"]
        for other in req:
            if other != name:
                args += [f"--{other}", "x"]
        r = vp(*args, ok=False)
        err = r.stderr.strip()
        check(r.returncode == 2 and f"--{name}" in err and "required" in err and len(err.splitlines()) == 1,
              f"{args}: exit 2 and one line naming --{name} as required, got {r.returncode} {err!r}")
# Defaults: stated in --help as "(default X)".
for (c, name), value in DEFAULTS.items():
    text = helps.get(c, {}).get(name, (None, None, ""))[2]
    check(text.endswith(f"(default {value})"), f"{c} --{name}: help {text!r} should end with (default {value})")


def deprecated_once(r, old, new, what):
    notes = [l for l in r.stderr.splitlines() if "deprecated" in l]
    check(any(old in l and new in l for l in notes), f"{what}: a deprecation note naming {old} and {new}: {r.stderr!r}")


# The old spellings: same results, one note each.
vp("phantom", "sphere", "--res", "4", "-o", "s4.vdb")
new = vp("solve", "s4.vdb", "--anode", "C3", "--cathode", "Fp2", "--no-png", "--fields", "none", "-o", "new")
old = vp("solve", "s4.vdb", "--anode", "C3", "--cathode", "Fp2", "--no-png", "--fields", "none", "--out", "old")
check("deprecated" not in new.stderr, f"solve -o: no deprecation note: {new.stderr!r}")
deprecated_once(old, "--out", "--output", "solve --out")
check(os.path.exists("old/regions.csv") and filecmp.cmp("old/regions.csv", "new/regions.csv", shallow=False),
      "solve --out and -o write the same regions.csv")

new = vp("surface", "s4.vdb", "-o", "snew", "--only", "scalp,skull", "--format", "stl,off")
old = vp("surface", "s4.vdb", "--out", "sold", "--tissues", "scalp,skull", "-f", "stl,off")
for old_spelling, now in [("--out", "--output"), ("--tissues", "--only"), ("-f", "--format")]:
    deprecated_once(old, old_spelling, now, f"surface {old_spelling}")
check(len([l for l in old.stderr.splitlines() if "deprecated" in l]) == 3, f"surface: three notes, {old.stderr!r}")
for f in ["scalp.stl", "skull.stl", "scalp.off", "skull.off"]:
    check(os.path.exists(f"sold/{f}") and filecmp.cmp(f"sold/{f}", f"snew/{f}", shallow=False), f"surface {f}: same bytes")
check(not os.path.exists("snew/brain.stl") and not os.path.exists("sold/brain.stl"), "surface --only: only those")
old = vp("surface", "s4.vdb", "-o", "sold2", "-t", "scalp")
deprecated_once(old, "-t", "--only", "surface -t")
check(filecmp.cmp("sold2/scalp.stl", "snew/scalp.stl", shallow=False), "surface -t LIST is --only")

new = vp("props", "--tissue", "muscle", "--freq", "1kHz", "--json")
old = vp("props", "-t", "muscle", "-f", "1kHz", "--json")
check(old.stdout == new.stdout and old.stdout.strip(), "props -t NAME is --tissue NAME")
deprecated_once(old, "-t", "--tissue", "props -t")
table = os.path.join(os.environ.get("VP_SRC", ""), "data", "tissues_table51.tsv")
if os.path.exists(table):
    new = vp("props", "--tissues", table, "--freq", "1kHz", "--csv")
    old = vp("props", "--table", table, "--freq", "1kHz", "--csv")
    check(old.stdout == new.stdout and new.stdout.count("\n") > 5, "props --table is --tissues")
    deprecated_once(old, "--table", "--tissues", "props --table")

vp("export", "s4.vdb", "--to", "vpop", "-o", "enew")
old = vp("export", "s4.vdb", "-t", "vpop", "-o", "eold")
deprecated_once(old, "-t", "--to", "export -t")
check(filecmp.cmp("eold.raw", "enew.raw", shallow=False), "export -t FORMAT is --to FORMAT")

r = vp("solve", "--help")
check("deprecated spellings" in r.stdout and "--out (use -o/--output)" in r.stdout, "solve --help names --out as deprecated")
done()
