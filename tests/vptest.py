"""Helpers for the Python tests: run the voxphantom command, skip cleanly, compare values.

Tests run with Debian's /usr/bin/python3 so that the real readers from Debian packages
(nibabel, h5py, vtk, openvdb, meep) are importable. ctest sets VP_BIN, VP_DATA and VP_SRC.

Skips: a skip after a failed check fails the test (what was checked before stays checked).
A reader or program from a package that scripts/install-deps.sh installs (need_module,
need_program) is a skip on a developer's machine but a failure in CI (VP_CI=1, set by .ci/run,
or CI set by the CI system): there every such package must be present, so its test must run.
Missing ../shared/data (need_data) stays a skip everywhere.
"""
import importlib
import os
import re
import shutil
import subprocess
import sys

VP_BIN = os.environ.get("VP_BIN", "voxphantom")
VP_DATA = os.environ.get("VP_DATA", "")
VP_SRC = os.environ.get("VP_SRC", "")

_failures = 0


def skip(why):
    """Ends the test as skipped (exit 77), or as failed when a check failed before."""
    if _failures:
        print(f"{_failures} check(s) failed before the skip ({why})")
        sys.exit(1)
    print(f"SKIP: {why}")
    sys.exit(77)


def in_ci():
    """True in CI: .ci/run exports VP_CI=1; CI systems set CI (GitHub, GitLab, ...)."""
    ci = os.environ.get("CI", "").lower()
    return os.environ.get("VP_CI") == "1" or ci not in ("", "0", "false", "no")


def install_script_packages():
    """The Debian packages scripts/install-deps.sh installs (empty when the script is not found)."""
    path = os.path.join(VP_SRC, "scripts", "install-deps.sh")
    if not VP_SRC or not os.path.exists(path):
        return set()
    text = open(path).read()
    pkgs = set()
    for block in re.findall(r"_pkgs=\((.*?)\n\)", text, re.S):
        for line in block.splitlines():
            pkgs.update(line.split("#", 1)[0].split())
    return pkgs


def skip_missing(pkg, why):
    """`why`: something from Debian package pkg is missing. In CI, when scripts/install-deps.sh
    installs pkg, that is a failure; otherwise a skip."""
    if in_ci() and pkg in install_script_packages():
        print(f"FAIL: {why}; {pkg} is installed by scripts/install-deps.sh, so in CI its absence fails the test")
        sys.exit(1)
    skip(f"{why} (apt-get install {pkg}, or scripts/install-deps.sh)")


def need_module(name, pkg):
    """Imports Python module `name` (from Debian package pkg), or skip_missing."""
    try:
        return importlib.import_module(name)
    except ImportError as e:
        skip_missing(pkg, f"Python module {name} is not importable ({e})")


def need_program(name, pkg):
    """Path of program `name` (from Debian package pkg) on PATH, or skip_missing."""
    exe = shutil.which(name)
    if not exe:
        skip_missing(pkg, f"{name} is not installed")
    return exe


def need_data(rel):
    """Path of a file under ../shared/data, or skip the test when it is absent."""
    p = os.path.join(VP_DATA, rel)
    if not VP_DATA or not os.path.exists(p):
        skip(f"{rel} not found under ../shared/data ({VP_DATA or 'VP_DATA unset'})")
    return p


def vp(*args, ok=True, env=None, **kw):
    """Runs `voxphantom args...`; with ok=True a non-zero exit fails the test at once. env: extra
    environment variables."""
    if env is not None:
        env = {**os.environ, **env}
    r = subprocess.run([VP_BIN, *map(str, args)], capture_output=True, text=True, env=env, **kw)
    if ok and r.returncode != 0:
        print(f"voxphantom {' '.join(map(str, args))} exited {r.returncode}\n{r.stdout}\n{r.stderr}")
        sys.exit(1)
    return r


def check(cond, what):
    global _failures
    if not cond:
        _failures += 1
        print(f"check failed: {what}")


def check_near(a, b, tol, what):
    check(abs(a - b) <= tol, f"{what}: {a!r} vs {b!r} (tol {tol})")


def fails_cleanly(args, outputs, must_say=None, env=None):
    """The command must exit non-zero with a one-line error and leave none of `outputs`."""
    r = vp(*args, ok=False, env=env)
    check(r.returncode != 0, f"{args}: exit code {r.returncode} should be non-zero")
    err = r.stderr.strip()
    check(err != "" and len(err.splitlines()) == 1, f"{args}: expected one error line, got {err!r}")
    if must_say:
        check(must_say in err, f"{args}: error {err!r} should mention {must_say!r}")
    for o in outputs:
        check(not os.path.exists(o), f"{args}: partial output {o} left behind")
    leftovers = [f for f in os.listdir(".") if f.startswith(".vp-tmp-")]
    check(not leftovers, f"{args}: temporary files left: {leftovers}")
    return r


def loaded_objects(cmd, env=None):
    """Runs cmd (a list) under LD_DEBUG=files: the process and the shared objects the dynamic
    loader opened for it, at start-up and by dlopen (set of paths as the loader names them; a
    path it only tried, which does not exist, is left out). env: extra environment variables."""
    import glob
    import re
    out = os.path.abspath(".ld-debug")
    for f in glob.glob(out + ".*"):
        os.remove(f)
    e = {**os.environ, **(env or {}), "LD_DEBUG": "files", "LD_DEBUG_OUTPUT": out}
    p = subprocess.run(list(map(str, cmd)), capture_output=True, text=True, env=e)
    text = ""
    for f in glob.glob(out + ".*"):
        text += open(f).read()
        os.remove(f)
    objs = set(re.findall(r"file=(\S+)\s+\[\d+\];\s+(?:dynamically\s+)?loaded by", text)) | \
        set(re.findall(r"calling init: (\S+)", text))
    return p, {o for o in objs if os.path.exists(o)}


def write_two_blocks(nii="two.nii", tsv="two.tsv"):
    """Two conducting 32 mm blocks of muscle 8 mm apart in air (no conducting path between them,
    2 mm voxels) and their tissue table: the electrodes at (-20,0,17) and (20,0,17) mm sit on
    one block each. Needs nibabel and numpy (the caller imports them first, need_module)."""
    import nibabel as nib
    import numpy as np
    lab = np.zeros((40, 20, 20), dtype=np.int16)
    lab[2:18, 2:18, 2:18] = 1
    lab[22:38, 2:18, 2:18] = 1
    aff = np.diag([2.0, 2.0, 2.0, 1.0])
    aff[:3, 3] = [-39, -19, -19]
    nib.save(nib.Nifti1Image(lab, aff), nii)
    with open(tsv, "w") as f:
        f.write("id\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n1\tmuscle\t200\t50\t50\t0.2\tMuscle\t1\n")


def done():
    if _failures:
        print(f"{_failures} check(s) failed")
        sys.exit(1)
    print("all checks passed")
    sys.exit(0)
