"""voxphantom makes OpenMP's passive wait policy its default (core/vp_openmp.h): with neither
OMP_WAIT_POLICY nor GOMP_SPINCOUNT set it re-executes itself once with OMP_WAIT_POLICY=passive;
a user's setting is kept. Observed from outside, in /proc/PID/environ of the running command,
which reflects the environment of the last exec: the command is held open on a FIFO it reads
as its input volume, so it is inspected while it runs."""
import os
import subprocess
import tempfile
import time

from vptest import VP_BIN, check, done


def blocked(wchan):
    return any(w in wchan for w in ("fifo", "pipe", "wait_for_partner"))


def environ_while_blocked(extra, drop):
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(extra)
    with tempfile.TemporaryDirectory() as d:
        fifo = os.path.join(d, "held.nii")
        os.mkfifo(fifo)
        p = subprocess.Popen([VP_BIN, "info", fifo], env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        try:
            # opening a FIFO for reading blocks until a writer comes: wait for that, after any exec
            deadline = time.time() + 30
            wchan = ""
            while time.time() < deadline and p.poll() is None:
                with open(f"/proc/{p.pid}/wchan") as f:
                    wchan = f.read()
                if blocked(wchan):
                    break
                time.sleep(0.02)
            check(p.poll() is None and blocked(wchan),
                  f"voxphantom info waits on its FIFO input (wchan {wchan!r})")
            with open(f"/proc/{p.pid}/environ", "rb") as f:
                vars_ = dict(kv.split("=", 1) for kv in f.read().decode().split("\0") if "=" in kv)
            with open(f"/proc/{p.pid}/comm") as f:  # the name ps and top show, after any re-exec
                vars_["comm"] = f.read().strip()
        finally:
            p.kill()  # the command we started, by its pid
            p.wait(timeout=30)
    return vars_


both = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")
v = environ_while_blocked({}, both)
check(v.get("OMP_WAIT_POLICY") == "passive", f"nothing set: OMP_WAIT_POLICY=passive (got {v.get('OMP_WAIT_POLICY')})")
check("GOMP_SPINCOUNT" not in v, "nothing set: GOMP_SPINCOUNT stays unset")
check(v["comm"] == os.path.basename(VP_BIN)[:15], f"re-executed under its own name (comm {v['comm']!r})")
v = environ_while_blocked({"OMP_WAIT_POLICY": "active"}, both)
check(v.get("OMP_WAIT_POLICY") == "active", f"user's OMP_WAIT_POLICY=active kept (got {v.get('OMP_WAIT_POLICY')})")
v = environ_while_blocked({"GOMP_SPINCOUNT": "300000"}, both)
check("OMP_WAIT_POLICY" not in v and v.get("GOMP_SPINCOUNT") == "300000",
      "user's GOMP_SPINCOUNT kept, no wait policy added")
done()
