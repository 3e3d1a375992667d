"""`voxphantom annotate` in its real HighGUI window, on a virtual X server (Xvfb) clicked and typed
at by xdotool: the window has the view's size plus the status line; an arrow key pan, clicks at
zoom 2, a right click undoing a node, c, Enter to the next image (first with the output folder
gone: the save fails, the work stays on screen; then again), - (zoom about the cursor), a WASD
pan, a number key tissue and Esc must give exactly the nodes the view transform predicts."""
import json
import os
import shutil
import subprocess
import tempfile
import time

from vptest import VP_BIN, check, done, skip, vp

if not shutil.which("Xvfb") or not shutil.which("xdotool"):
    skip("Xvfb or xdotool not installed (scripts/install-deps.sh installs them)")

TSV = os.path.join(os.environ.get("VP_SRC", "."), "data", "tissues_table51.tsv")
vp("phantom", "sphere", "--res", "2", "-o", "s.nii.gz", "-q")
shutil.rmtree("frames", ignore_errors=True)
vp("cryosim", "s.nii.gz", "-o", "frames", "--slices", "47:48", "-q")  # two 98 x 98 frames
shutil.rmtree("out", ignore_errors=True)
shutil.rmtree("out_gone", ignore_errors=True)
os.mkdir("out")

# a free display number (no lock file), then wait for the server's socket
num = next(n for n in range(99, 400) if not os.path.exists(f"/tmp/.X{n}-lock"))
display = str(num)
xvfb = subprocess.Popen(["Xvfb", ":" + display, "-screen", "0", "640x480x24", "-nolisten", "tcp"],
                        stdout=subprocess.DEVNULL, stderr=open("xvfb.log", "w"))
for _ in range(100):
    if os.path.exists(f"/tmp/.X11-unix/X{num}") or xvfb.poll() is not None:
        break
    time.sleep(0.1)
if xvfb.poll() is not None:
    skip(f"Xvfb could not start: {open('xvfb.log').read().strip()[-300:]}")
env = dict(os.environ, DISPLAY=":" + display, XDG_RUNTIME_DIR=tempfile.mkdtemp())
env.pop("WAYLAND_DISPLAY", None)
if os.environ.get("VP_SANITIZED") == "1":
    # full stacks for the window's allocations, so that tests/sanitizer/lsan.supp can name the Qt
    # GLX plugin they come from (the fast unwinder stops at Mesa's frames, which have no names)
    env["ASAN_OPTIONS"] = ":".join(o for o in (os.environ.get("ASAN_OPTIONS"), "fast_unwind_on_malloc=0") if o)


def xdo(*args):
    r = subprocess.run(["xdotool", *map(str, args)], env=env, capture_output=True, text=True, timeout=20)
    if r.returncode != 0:
        print(f"xdotool {args}: exit {r.returncode}: {r.stderr.strip()}")
    time.sleep(0.25)  # the editor polls HighGUI every 30 ms
    return r.stdout


log = open("gui.log", "w")
app = subprocess.Popen([VP_BIN, "annotate", "--images", "frames/slice_*.png", "--tissues", TSV, "-o", "out/gui.json",
                        "--zoom", "2", "-v", "-v"], env=env, stdout=log, stderr=log)
try:
    wid = xdo("search", "--sync", "--name", "voxphantom annotate").split()[0]
    geom = xdo("getwindowgeometry", wid)
    # the view is the 98 x 98 image at zoom 2, plus the 24-pixel status line, at least 480 wide
    check("480x220" in geom, f"window geometry {geom!r} should be 480x220")
    xdo("windowfocus", "--sync", wid)
    # image 0 at zoom 2; Right (before any click: Qt's scroll view takes arrow keys once it has
    # the focus) pans 64/2 = 32 image pixels: screen s -> image pixel 32 + floor((s + 0.5) / 2)
    xdo("key", "Right")
    for x, y in ((20, 20), (100, 20), (100, 80), (20, 80)):
        xdo("mousemove", "--window", wid, x, y, "click", 1)
    xdo("mousemove", "--window", wid, 120, 150, "click", 1)
    xdo("click", 3)  # removes the node (92, 75)
    xdo("key", "c")
    os.rename("out", "out_gone")  # the save fails: the window stays on image 0 with the work
    xdo("key", "Return")
    check(not os.path.exists("out_gone/gui.json"), "nothing saved while the folder was gone")
    os.rename("out_gone", "out")
    xdo("key", "Return")  # saved now, image 1
    saved = json.load(open("out/gui.json")) if os.path.exists("out/gui.json") else {}
    check(len(saved.get("polygons", [])) == 1, f"after Enter the file holds image 0's square: {saved}")
    # image 1, same view: '-' about screen (0, 0): pan = 32 + 0.5/2 - 0.5/1 = 31.75 (x), -0.25 (y);
    # 'a' pans 64 left: pan x -32.25; screen s -> image pixel floor(s + pan + 0.5)
    xdo("mousemove", "--window", wid, 0, 0)
    xdo("key", "minus")
    xdo("key", "a")
    xdo("key", "3")  # muscle
    for x, y in ((40, 10), (60, 10), (60, 30)):  # -> (8, 10), (28, 10), (28, 30)
        xdo("mousemove", "--window", wid, x, y, "click", 1)
    xdo("key", "Escape")  # closes the open ring, saves, quits
    rc = app.wait(timeout=20)
finally:
    if app.poll() is None:
        app.kill()
    xvfb.terminate()
    xvfb.wait()
log.close()
text = open("gui.log").read()
check(rc == 0, f"annotate exited {rc}: {text[-2000:]}")
check("out/gui.json: the output folder out does not exist" in text, f"the failed save is reported: {text[-1000:]}")
doc = json.load(open("out/gui.json"))
check(doc["units"] == "px" and doc["image_size"] == [98, 98], f"header {doc.get('units')} {doc.get('image_size')}")
got = [(p["tissue"], p["slice"], p["rings"]) for p in doc["polygons"]]
want = [("skin", "slice_0000", [[[42, 10], [82, 10], [82, 40], [42, 40]]]),
        ("muscle", "slice_0001", [[[8, 10], [28, 10], [28, 30]]])]
check(got == want, f"polygons {got} should be {want}\n{text[-3000:]}")
done()
