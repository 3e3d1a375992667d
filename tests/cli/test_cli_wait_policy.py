"""voxphantom makes OpenMP's passive wait policy its default (core/vp_openmp.h): with neither
OMP_WAIT_POLICY nor GOMP_SPINCOUNT set, libgomp's constructor, which runs before main, reads
OMP_WAIT_POLICY as "passive" through the executable's getenv; a user's setting is kept. Judged
by libgomp itself: OMP_DISPLAY_ENV=verbose makes it print, as it starts, the policy and the spin
count it will use (0 under the passive policy: an idle thread sleeps at once; libgomp's own
default spins 300000 times, the active policy 3e10)."""
import os
import re
import subprocess

from vptest import VP_BIN, check, done


def gomp_settings(extra):
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
    env.update(extra, OMP_DISPLAY_ENV="verbose")
    # any subcommand: libgomp starts with the process; `info` of a missing file exits at once
    p = subprocess.run([VP_BIN, "info", "/nonexistent/x.nii"], env=env, capture_output=True, text=True, timeout=60)
    got = dict(re.findall(r"^\s*(OMP_WAIT_POLICY|GOMP_SPINCOUNT) = '([^']*)'", p.stderr, re.M))
    check(len(got) == 2, f"libgomp printed its policy and spin count (stderr: {p.stderr[:300]!r})")
    check("x.nii" in p.stderr and p.returncode != 0, "the command itself ran (its error names the file)")
    return got


g = gomp_settings({})
check(g.get("OMP_WAIT_POLICY") == "PASSIVE" and g.get("GOMP_SPINCOUNT") == "0",
      f"nothing set: passive, spin count 0 (got {g})")
g = gomp_settings({"OMP_WAIT_POLICY": "active"})
check(g.get("OMP_WAIT_POLICY") == "ACTIVE" and int(g.get("GOMP_SPINCOUNT", "0")) > 300000,
      f"user's OMP_WAIT_POLICY=active kept (got {g})")
g = gomp_settings({"OMP_WAIT_POLICY": "passive"})
check(g.get("GOMP_SPINCOUNT") == "0", f"user's OMP_WAIT_POLICY=passive: spin count 0 (got {g})")
g = gomp_settings({"GOMP_SPINCOUNT": "300000"})
check(g.get("GOMP_SPINCOUNT") == "300000", f"user's GOMP_SPINCOUNT kept, no wait policy added (got {g})")
done()
