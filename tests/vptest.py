"""Helpers for the Python tests: run the voxphantom command, skip cleanly, compare values.

Tests run with Debian's /usr/bin/python3 so that the real readers from Debian packages
(nibabel, h5py, vtk, openvdb, meep) are importable. ctest sets VP_BIN, VP_DATA and VP_SRC.
"""
import os
import subprocess
import sys

VP_BIN = os.environ.get("VP_BIN", "voxphantom")
VP_DATA = os.environ.get("VP_DATA", "")
VP_SRC = os.environ.get("VP_SRC", "")

_failures = 0


def skip(why):
    print(f"SKIP: {why}")
    sys.exit(77)


def need_data(rel):
    """Path of a file under ../shared/data, or skip the test when it is absent."""
    p = os.path.join(VP_DATA, rel)
    if not VP_DATA or not os.path.exists(p):
        skip(f"{rel} not found under ../shared/data ({VP_DATA or 'VP_DATA unset'})")
    return p


def vp(*args, ok=True, **kw):
    """Runs `voxphantom args...`; with ok=True a non-zero exit fails the test at once."""
    r = subprocess.run([VP_BIN, *map(str, args)], capture_output=True, text=True, **kw)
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


def fails_cleanly(args, outputs, must_say=None):
    """The command must exit non-zero with a one-line error and leave none of `outputs`."""
    r = vp(*args, ok=False)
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


def done():
    if _failures:
        print(f"{_failures} check(s) failed")
        sys.exit(1)
    print("all checks passed")
    sys.exit(0)
