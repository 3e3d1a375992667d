"""tests/vptest.py's skip rules, run on small scripts: a skip after a failed check fails (exit 1);
a skip alone is a skip (77); a module or program of a package that scripts/install-deps.sh
installs, when missing, fails in CI (VP_CI=1) and skips elsewhere; one of a package the script
does not install skips in CI too."""
import os
import subprocess
import sys

from vptest import check, done

TESTS = os.path.join(os.environ["VP_SRC"], "tests")


def run(body, ci):
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "VP_CI")}
    if ci:
        env["VP_CI"] = "1"
    env["PYTHONPATH"] = TESTS
    code = "import vptest\nfrom vptest import *\n" + body
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)


cases = [
    # (script, exit code outside CI, exit code in CI)
    ("check(False, 'x')\nskip('later')", 1, 1),
    ("check(True, 'x')\nskip('nothing to do')", 77, 77),
    ("need_data('no/such/file')", 77, 77),
    ("need_module('vp_no_such_module', 'python3-h5py')", 77, 1),
    ("need_program('vp-no-such-program', 'openems')", 77, 1),
    ("need_module('vp_no_such_module', 'python3-not-in-install-deps')", 77, 77),
    ("check(False, 'x')\nneed_module('vp_no_such_module', 'python3-not-in-install-deps')", 1, 1),
    ("np = need_module('numpy', 'python3-numpy')\ncheck(np.zeros(2).sum() == 0, 'numpy')\ndone()", 0, 0),
    ("check(False, 'x')\ndone()", 1, 1),
]
for body, plain, ci in cases:
    for in_ci, want in ((False, plain), (True, ci)):
        r = run(body, in_ci)
        check(r.returncode == want, f"{body!r} {'in CI' if in_ci else 'outside CI'}: exit {r.returncode}, want {want}\n"
                                    f"{r.stdout}{r.stderr}")
# CI as CI systems set it counts too
env = {**os.environ, "CI": "true", "PYTHONPATH": TESTS}
env.pop("VP_CI", None)
r = subprocess.run([sys.executable, "-c", "from vptest import *\nneed_program('vp-no-such-program', 'openems')"],
                   env=env, capture_output=True, text=True)
check(r.returncode == 1, f"CI=true: exit {r.returncode}")
done()
