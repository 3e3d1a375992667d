"""A broken "shells" value in the geometry metadata of a .vdb (io/geometry_json.c reads it, the
head phantom writes it): not a list, a shell that is no object, a tissue id that is missing, not
an integer, out of range or not in the file's tissue table, an "inside" list that is missing,
holds such an id or is too long. (Nine shells, one too many, do not fit in the
phantom's four's place.) info, convert and resample (which closes the
shells) each stop with one error line naming the file and the shells, a non-zero exit and no
output. The file is the phantom's own with the shells' JSON replaced in place, padded with
spaces to the same length (OpenVDB stores a string metadata with its length before it)."""
import os

from vptest import check, done, fails_cleanly, vp

vp("phantom", "head", "--res", "6", "-o", "head.vdb")
data = open("head.vdb", "rb").read()
key = b'"shells":'
start = data.find(key) + len(key)
end = data.find(b"]}]", start) + 3  # the shells list closes the geometry's JSON object
check(start > len(key) and data[end:end + 1] == b"}", "head.vdb carries the shells in its geometry metadata")
original = data[start:end]
long_inside = '[{"tissue":1,"inside":[' + ",".join(["2"] * 65) + "]}]"  # one more than VP_GEOM_MAX_INSIDE
cases = {
    "not_list": '"skin"',
    "not_object": "[1,2]",
    "no_tissue": '[{"inside":[2,3]}]',
    "tissue_name": '[{"tissue":"skin","inside":[2]}]',
    "tissue_frac": '[{"tissue":1.5,"inside":[2]}]',
    "tissue_zero": '[{"tissue":0,"inside":[2]}]',
    "tissue_big": '[{"tissue":70000,"inside":[2]}]',
    "tissue_unknown": '[{"tissue":999,"inside":[2]}]',
    "no_inside": '[{"tissue":1}]',
    "inside_number": '[{"tissue":1,"inside":2}]',
    "inside_unknown": '[{"tissue":1,"inside":[2,999]}]',
    "inside_negative": '[{"tissue":1,"inside":[-2]}]',
    "inside_long": long_inside,
}
outs = ["out.nii", "out_regions.nii", "out.tissues.tsv", "out.vdb"]
for name, value in cases.items():
    v = value.encode()
    check(len(v) <= len(original), f"{name}: the broken value fits in place of the shells")
    path = f"bad_{name}.vdb"
    open(path, "wb").write(data[:start] + v + b" " * (len(original) - len(v)) + data[end:])
    for o in outs:
        if os.path.exists(o):
            os.remove(o)
    fails_cleanly(["info", path], [], must_say=path)
    r = fails_cleanly(["convert", path, "out.nii"], outs, must_say=path)
    check("shell" in r.stderr, f"{name}: the error names the shells: {r.stderr!r}")
    fails_cleanly(["resample", path, "--res", "8", "-o", "out.vdb"], outs, must_say=path)
# The same file with its shells as written reads, so the failures above were the shells'.
open("good.vdb", "wb").write(data[:start] + original + data[end:])
vp("convert", "good.vdb", "out.nii")
done()
