"""The demo report (voxphantom report) on a reduced pipeline at 4 mm, opened in headless Chromium.

scripts/demo.sh runs at 4 mm (phantom, cryosim, segment, Dice, surfaces, voxel phantom, the
study's six tDCS cases, report) into this test's folder. Then, with our own code not the judge:
- every <img> is a data URI whose bytes Python decodes as a PNG (signature, IHDR size, CRC of
  every chunk, zlib stream of the IDAT data inflates to the size the header implies);
- Chromium (Debian's) loads a copy of the page with a check script appended, and the DOM it dumps
  after load says every image is complete with naturalWidth > 0; a screenshot is kept in the build
  folder (tests/work/report/report.png);
- the numbers of Table 5.3, Fig. 5.10's table and the Dice table equal sweep.json's / dice.json's
  (to the digits shown), and the study's numbers stand beside ours.
Skips with a message when chromium is absent (the decoding and number checks still run first).
"""
import base64
import html.parser
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

import vptest
from vptest import check, check_near

SRC = os.environ["VP_SRC"]
work = os.getcwd()
out = os.path.join(work, "demo4")

r = subprocess.run(["bash", os.path.join(SRC, "scripts/demo.sh"), os.path.dirname(os.path.dirname(vptest.VP_BIN)), out, "4"],
                   capture_output=True, text=True)
if r.returncode != 0:
    print(r.stdout, r.stderr)
    sys.exit(1)
page = os.path.join(out, "report.html")
check(f"demo: open {out}/report.html" in r.stdout, "demo.sh prints the report's path")
text = open(page, encoding="utf-8").read()
check("<script" not in text.lower(), "the page has no scripts")
check("http://" not in text.replace('xmlns="http://www.w3.org/2000/svg"', "") and "https://" not in text,
      "the page loads nothing from the network")


class Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.cells, self.svgs, self.rects = [], [], 0, 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a)
        elif tag == "td" and "data-key" in a:
            self.cells.append(a)
            self._cell = a
        elif tag == "svg":
            self.svgs += 1
        elif tag == "rect":
            self.rects += 1

    def handle_data(self, data):
        c = getattr(self, "_cell", None)
        if c is not None:
            c["text"] = c.get("text", "") + data

    def handle_endtag(self, tag):
        if tag == "td":
            self._cell = None


p = Page()
p.feed(text)


def png_ok(data):
    """A strict PNG check written from the specification (not our writer): signature, chunk CRCs,
    IHDR, and the inflated IDAT size for non-interlaced 8/16-bit images."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return "no PNG signature"
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        crc = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])[0]
        if zlib.crc32(kind + body) & 0xffffffff != crc:
            return f"bad CRC in {kind}"
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
        pos += 12 + n
    if not ihdr:
        return "no IHDR"
    w, h, depth, ctype, _, _, interlace = ihdr
    chans = {0: 1, 2: 3, 4: 2, 6: 4}.get(ctype)
    if w <= 0 or h <= 0 or chans is None or depth not in (8, 16) or interlace:
        return f"unexpected IHDR {ihdr}"
    raw = zlib.decompress(idat)
    want = h * (1 + w * chans * depth // 8)
    return None if len(raw) == want else f"IDAT inflates to {len(raw)} bytes, expected {want}"


check(len(p.imgs) >= 3 * 4 + 2, f"{len(p.imgs)} images: 4 planes x 3 montages + overlay + surfaces")
for im in p.imgs:
    src = im.get("src", "")
    m = re.match(r"data:image/png;base64,([A-Za-z0-9+/=]+)$", src)
    check(m is not None, f"image {im.get('alt')!r} is a base64 PNG data URI")
    if m:
        err = png_ok(base64.b64decode(m.group(1), validate=True))
        check(err is None, f"image {im.get('alt')!r} decodes as PNG ({err})")
check(p.svgs == 4, f"Fig. 5.10: 4 SVG charts (Jz, Jxy x dry, wet), found {p.svgs}")

# the tables against sweep.json and dice.json
sweep = json.load(open(os.path.join(out, "sweep/sweep.json")))
cases = {c["case"]: c for c in sweep["cases"]}
check(len(cases) == 6 and sweep["cases_ok"] == 6, "six cases, all finished")


def lookup(case, key):
    c = cases[case]
    if key == "V0_V":
        return c["V0_V"]
    kind, name, field = key.split(".")
    for e in c[kind]:
        if e["name"] == name:
            return e[field]
    return None


n_v0 = n_s = n_reg = 0
for cell in p.cells:
    key = cell["data-key"]
    if key.startswith("time.") or key.startswith("dice."):
        continue
    want = lookup(cell["data-case"], key)
    shown = float(cell["text"])
    factor = float(cell.get("data-factor", "1"))
    check(want is not None, f"{cell['data-case']} {key} exists in sweep.json")
    if want is None:
        continue
    check(float(cell["data-value"]) == want, f"{cell['data-case']} {key}: data-value equals sweep.json")
    # shown to 2 decimals (V0), 1 decimal (S x 10^3) or 4 significant digits
    tol = 0.005 if key == "V0_V" else 0.05 if key.endswith(".S") else abs(want) * 5e-4
    check_near(shown, want * factor, tol * (1 + 1e-9), f"{cell['data-case']} {key} as shown")
    n_v0 += key == "V0_V"
    n_s += key.endswith(".S")
    n_reg += key.startswith("regions.")
check(n_v0 == 6, f"Table 5.3 has V0 for the six cases ({n_v0})")
check(n_s >= 6 * 3, f"Table 5.3 has S for several tissues ({n_s} cells)")
check(n_reg == 6 * 6 * 3, f"Fig. 5.10's table: 6 cases x 6 regions x 3 numbers ({n_reg})")
for study in ("19.33", "21.99", "21.84", "813", "802", "801"):
    check(f">{study}</td>" in text, f"the study's {study} stands in Table 5.3")
dice = json.load(open(os.path.join(out, "dice.json")))
ref = {e["name"]: e["dice"] for e in dice["tissues"] + dice.get("groups", [])}
dcells = [c for c in p.cells if c["data-key"].startswith("dice.")]
check(len(dcells) == len(ref), f"Dice table: {len(dcells)} rows, dice.json {len(ref)}")
for c in dcells:
    name = c["data-key"][5:]
    check_near(float(c["text"]), ref[name], 5e-4 + 1e-12, f"Dice of {name}")
tcells = [c for c in p.cells if c["data-key"].startswith("time.")]
stages = [l.split("\t")[0] for l in open(os.path.join(out, "timings.tsv"))]
check([c["data-key"][5:] for c in tcells] == stages and len(stages) >= 8, f"timings of every stage: {stages}")

# Chromium: every image loads
chromium = shutil.which("chromium") or shutil.which("chromium-browser")
if not chromium:
    if vptest._failures:
        vptest.done()  # report the failures above first
    vptest.skip("chromium not installed (Debian package chromium; scripts/install-deps.sh installs it)")
probe = os.path.join(out, "report_check.html")
js = ("<script>window.addEventListener('load',function(){var im=document.images,bad=[];"
      "for(var i=0;i<im.length;i++)if(!im[i].complete||!(im[i].naturalWidth>0))bad.push(im[i].alt);"
      "var d=document.createElement('pre');d.id='vp-check';"
      "d.textContent='VPCHECK images='+im.length+' bad='+JSON.stringify(bad);document.body.appendChild(d);});</script>")
open(probe, "w", encoding="utf-8").write(text.replace("</body>", js + "</body>"))
flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--no-first-run", "--hide-scrollbars", "--virtual-time-budget=10000"]
with tempfile.TemporaryDirectory() as prof:
    d = subprocess.run([chromium, *flags, f"--user-data-dir={prof}", "--dump-dom", "file://" + probe],
                       capture_output=True, text=True, timeout=120)
    m = re.search(r"VPCHECK images=(\d+) bad=(\[.*?\])", d.stdout)
    check(m is not None, f"Chromium ran the check ({d.stderr[-400:]!r})")
    if m:
        check(int(m.group(1)) == len(p.imgs), f"Chromium sees {m.group(1)} images, the page has {len(p.imgs)}")
        check(m.group(2) == "[]", f"every image loads in Chromium (not: {m.group(2)})")
    shot = os.path.join(work, "report.png")
    s = subprocess.run([chromium, *flags, f"--user-data-dir={prof}", f"--screenshot={shot}", "--window-size=1280,4000",
                        "file://" + page], capture_output=True, text=True, timeout=120)
    check(os.path.exists(shot) and png_ok(open(shot, "rb").read()) is None, f"screenshot {shot} ({s.stderr[-300:]!r})")
    print(f"report: screenshot {shot}")
os.remove(probe)
vptest.done()
