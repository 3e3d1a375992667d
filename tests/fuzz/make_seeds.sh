#!/usr/bin/env bash
# Regenerates the seed corpora in tests/fuzz/corpus/: small files written by voxphantom itself,
# by the real third-party writers (nibabel, VTK, oiiotool) and by hand (edge cases). The seeds
# are committed; rerun this after a writer changes. Files carry no extension (.gitignore hides
# *.vdb and *.nii). usage: tests/fuzz/make_seeds.sh [VOXPHANTOM]
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
vp=$(realpath "${1:-$src/build/cli/voxphantom}")
c="$src/tests/fuzz/corpus"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
for t in nifti nifti_gz nifti_json analyze mha mhd vti vdb stl nastran obj ply off asc tissue_tsv montage \
         seg_config polygons sweep vhp_raw png tiff stack_list; do
    rm -rf "${c:?}/$t"
    mkdir -p "$c/$t"
done

# Label volumes: a two-shell sphere (4 x 4 x 4 voxels of 4 mm) with landmarks, and a tiny head
# (regions, many tissues) in every format we write.
"$vp" phantom sphere --radii 5,8 --sigma 0.3,0.01 --res 4 -o sphere.vdb -q > /dev/null
"$vp" phantom head --res 40 -o head.vdb -q > /dev/null
for f in sphere head; do
    "$vp" convert $f.vdb $f.nii -q
    "$vp" convert $f.vdb $f.mha -q
    "$vp" convert $f.vdb $f.vti -q
    cp $f.vdb "$c/vdb/$f"
    cp $f.nii "$c/nifti/$f"
    cp $f.nii "$c/nifti_gz/$f"
    cp $f.mha "$c/mha/$f"
    cp $f.vti "$c/vti/$f"
done
[ -f head_regions.nii ] && cp head_regions.nii "$c/nifti/head_regions"
"$vp" convert sphere.vdb sphere.nii.gz -q
cp sphere.nii.gz "$c/nifti_gz/sphere_gz"

# The same geometry from the third-party writers: nibabel (NIfTI without our extension, scaled
# int16, float32; Analyze 7.5), VTK (ascii, inline base64, zlib-compressed appended data).
/usr/bin/python3 - "$c" <<'PY'
import sys, json, struct, zlib
import numpy as np, nibabel as nib
c = sys.argv[1]
lab = np.zeros((3, 4, 2), dtype=np.uint8); lab[1, 1:3, :] = 1; lab[2, 2, 1] = 2
aff = np.diag([2.0, 2.5, 3.0, 1.0]); aff[:3, 3] = [-2, -3, 1]
def raw(img, name, folder="nifti"):
    open(f"{c}/{folder}/{name}", "wb").write(img.to_bytes())
raw(nib.Nifti1Image(lab, aff), "nibabel_u8")
i16 = nib.Nifti1Image(lab.astype(np.int16), aff); i16.header.set_slope_inter(1.0, 0.0); raw(i16, "nibabel_i16")
raw(nib.Nifti1Image(lab.astype(np.float32), np.diag([-1.0, 1, 1, 1])), "nibabel_f32_flip")
raw(nib.Nifti1Image(lab.astype(np.uint16)[..., None], aff), "nibabel_4d")
for name in ("nibabel_u8", "nibabel_i16"):
    open(f"{c}/nifti_gz/{name}", "wb").write(open(f"{c}/nifti/{name}", "rb").read())
a = nib.AnalyzeImage(lab.astype(np.int16), np.diag([2.0, 2, 2, 1]))
hdr = a.header.binaryblock
assert len(hdr) == 348
open(f"{c}/analyze/nibabel_i16", "wb").write(hdr + lab.astype(np.int16).tobytes(order="F"))
sp = nib.Spm2AnalyzeImage(lab, np.diag([-2.0, 2, 2, 1]))
open(f"{c}/analyze/spm_u8", "wb").write(sp.header.binaryblock + lab.tobytes(order="F"))
# voxphantom JSON documents, as in a NIfTI extension or a .vdb's metadata
doc = {"voxphantom": 1, "role": "labels", "regions_file": "in_regions.nii",
       "grid": {"dims": [3, 4, 2], "spacing_mm": [2, 2.5, 3], "origin_mm": [-2, -3, 1]},
       "tissues": [{"id": 1, "name": "skin", "rgb": [255, 200, 180], "conductivity": 0.43, "gabriel": "SkinWet",
                    "priority": 5}, {"id": 2, "name": "csf", "rgb": [0, 0, 255], "conductivity": None,
                                     "gabriel": "", "priority": 1}],
       "regions": [{"id": 1, "name": "frontal lobe", "rgb": [1, 2, 3]}],
       "landmarks": [{"name": "nasion", "xyz_mm": [0, 90, 0]}], "provenance": "seed"}
json.dump(doc, open(f"{c}/nifti_json/full", "w"))
json.dump(doc["tissues"], open(f"{c}/nifti_json/tissues", "w"))
open(f"{c}/nifti_json/not_ours", "w").write('{"dims": [1, 2, 3]}')
# MetaImage header + data file (split at the NUL by the target)
for name, et, dt, comp in (("ushort", "MET_USHORT", "<u2", False), ("char_z", "MET_CHAR", "i1", True)):
    data = lab.transpose(2, 1, 0).astype(dt).tobytes()
    if comp: data = zlib.compress(data)
    h = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
         f"CompressedData = {comp}\n" + (f"CompressedDataSize = {len(data)}\n" if comp else "") +
         "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = 1 2 3\nElementSpacing = 2 2 2\nDimSize = 3 4 2\n"
         f"ElementType = {et}\nElementDataFile = in.raw\n")
    open(f"{c}/mhd/{name}", "wb").write(h.encode() + b"\0" + data)
PY
/usr/bin/python3 - "$c" <<'PY'
import sys, vtk
from vtk.util import numpy_support as ns
import numpy as np
c = sys.argv[1]
im = vtk.vtkImageData(); im.SetDimensions(3, 4, 2); im.SetSpacing(2, 2.5, 3); im.SetOrigin(-2, -3, 1)
lab = np.zeros((2, 4, 3), dtype=np.uint16); lab[:, 1:3, 1] = 1; lab[1, 2, 2] = 2
a = ns.numpy_to_vtk(lab.ravel(), deep=True, array_type=vtk.VTK_UNSIGNED_SHORT); a.SetName("labels")
im.GetPointData().SetScalars(a)
for name, mode, comp in (("vtk_ascii", "ascii", False), ("vtk_binary", "binary", False),
                         ("vtk_appended_zlib", "appended", True), ("vtk_appended_raw", "appended", False)):
    w = vtk.vtkXMLImageDataWriter(); w.SetFileName(f"{c}/vti/{name}"); w.SetInputData(im)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary, "appended": w.SetDataModeToAppended}[mode]()
    if mode == "appended" and not comp: w.EncodeAppendedDataOff()
    if comp: w.SetCompressorTypeToZLib()
    else: w.SetCompressorTypeToNone()
    w.Write()
PY

# Meshes: the sphere's two closed surfaces in every format we write, small/large/free NASTRAN,
# ASCII STL; hand-made PLY (binary, polygon list), OFF with colours, FreeSurfer .asc.
"$vp" surface sphere.vdb --out surf --format stl,nas,obj,ply,off --combined --target-triangles 48 -q > /dev/null
cp surf/tissues.stl "$c/stl/binary_two_solids"
cp surf/shell1.stl "$c/stl/binary" 2>/dev/null || cp "$(ls surf/*.stl | head -1)" "$c/stl/binary"
"$vp" surface sphere.vdb --out surfa --format stl --stl-ascii --combined --target-triangles 48 -q > /dev/null
cp surfa/tissues.stl "$c/stl/ascii_two_solids"
cp surf/tissues.nas "$c/nastran/small"
cp surf/tissues.obj "$c/obj/two_objects"
cp surf/tissues.ply "$c/ply/ascii"
cp surf/tissues.off "$c/off/two"
"$vp" surface sphere.vdb --out surfl --format nas --nas-field large --combined --target-triangles 48 -q > /dev/null
cp surfl/tissues.nas "$c/nastran/large"
"$vp" surface sphere.vdb --out surff --format nas --nas-field free --combined --target-triangles 48 -q > /dev/null
cp surff/tissues.nas "$c/nastran/free"
/usr/bin/python3 - "$c" <<'PY'
import sys, struct
c = sys.argv[1]
P = [(0, 0, 0), (10, 0, 0), (0, 10, 0), (0, 0, 10)]
T = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
hdr = ("ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
       "property float z\nproperty uchar red\nelement face 3\nproperty list uchar int vertex_indices\n"
       "end_header\n").encode()
body = b"".join(struct.pack("<fffB", *p, 7) for p in P)
body += struct.pack("<B3i", 3, *T[0]) + struct.pack("<B3i", 3, *T[1]) + struct.pack("<B4i", 4, 0, 3, 2, 1)
open(f"{c}/ply/binary_quad", "wb").write(hdr + body)
off = "OFF\n# tetrahedron\n4 4 6\n" + "".join(f"{x} {y} {z}\n" for x, y, z in P)
off += "".join(f"3 {a} {b} {d} 255 0 0\n" for a, b, d in T)
open(f"{c}/off/colours", "w").write(off)
asc = "#!ascii version of lh.white\n4 4\n" + "".join(f"{x:.6f} {y:.6f} {z:.6f} 0\n" for x, y, z in P)
asc += "".join(f"{a} {b} {d} 0\n" for a, b, d in T)
open(f"{c}/asc/tetra", "w").write(asc)
obj = "o tet\nv 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1/1/1 3//3 2\nf -4 -3 -1\nf 1 4 3\ng second\nf 2 3 4\n"
open(f"{c}/obj/slashes_negative", "w").write(obj)
nas = ("$ hand-made\nBEGIN BULK\nGRID    1               0.0     0.0     0.0\nGRID    2               10.0    0.0     0.0\n"
       "GRID    3               0.0     1.0+1   0.0\nGRID    4               0.0     0.0     1.0D1\n"
       "CTRIA3  1       1       1       3       2\nCQUAD4  2       2       1       2       4       3\nENDDATA\n")
open(f"{c}/nastran/exponents_quad", "w").write(nas)
PY

# Tables, montages, segmentation configs, polygons, stacks.
head -8 "$src/data/tissues_table51.tsv" > "$c/tissue_tsv/table51_head"
printf '# comment\nid\tname\tr\tg\tb\tconductivity\tgabriel\tpriority\n0\toutside\t0\t0\t0\t0\t-\t0\n1\tskin\t1\t2\t3\tnan\t\t-5\n' > "$c/tissue_tsv/edge"
cat > "$c/montage/two" <<'J'
{"bc": "voltage", "electrodes": [{"name": "anode", "position": "C3", "current": "2mA", "shape": "rect", "size": "50x50", "thickness": 3, "angle": 10},
 {"name": "cathode", "position": "-10,80,40", "current": -0.002, "shape": "disc", "size": "30"}]}
J
echo '{"bc": "current", "electrodes": [{"position": "Fp2", "current": "1mA"}, {"position": "O1", "current": "-1mA"}]}' > "$c/montage/current"
cp "$src/examples/vhp/avf1432a_seg.json" "$c/seg_config/avf1432a"
cat > "$c/seg_config/all_keys" <<'J'
{"images": "frames", "step": 2, "downsample": 2, "keyframes": 3, "fill_gaps": true, "register": true, "register_window": 5,
 "crop": [0, 0, 100, 80], "spacing_mm": [0.33, 0.33, 1], "origin_mm": [0, 0, 0], "reference_slice": "avf1152a",
 "background": {"vhp": true, "min_area_mm2": 100}, "polygons": "p.json",
 "classifier": {"context_mm": 5, "train": [{"slice": "a", "polygons": "t.json"}], "thresholds": []},
 "region_grow": [{"tissue": "skin", "slice": "a", "tol": 10, "seeds": [[1, 2]]}],
 "cleanup3d": {"min_voxels": 10, "keep_largest": ["skin"]},
 "cleanup": {"min_area_px": 4, "tissues": [{"tissue": "fat", "open_px": 1, "close_px": 2, "fill_holes": true, "keep_largest": true}]}}
J
cp "$src/examples/vhp/avf1432a_train.json" "$c/polygons/train"
echo '{"units": "mm", "spacing_mm": [0.33, 0.33], "image_size": [2048, 1216], "polygons": [{"tissue": "fat", "slice": "*", "rings": [[[0, 0], [10, 0], [10, 10]], [[2, 2], [3, 2], [3, 3]]]}]}' > "$c/polygons/mm_hole"
cp "$src/examples/tdcs_montages/study.json" "$c/sweep/study"
cat > "$c/sweep/voltage_axes" <<'J'
{"current": "2mA", "bc": "voltage", "pad": {"shape": "rect", "size": "50x50", "thickness": 3}, "axes": [{"name": "montage", "montages": [{"name": "C3-Fp2", "anode": "C3", "cathode": "Fp2"}, {"name": "off", "anode": "C3", "cathode": "0,0,900"}]}, {"name": "sigma", "conductivities": [{"name": "dry", "set": {"skin": 0.0002}}, {"each_tissue": "+-20%", "tissues": ["skull"]}, {"name": "hbrain", "homogeneous": ["grey_matter", "white_matter"]}]}], "fields": ["C3-Fp2/dry"], "field_list": "magE", "png": false, "tol": 1e-10}
J
cat > "$c/sweep/current_scale_res" <<'J'
{"current": "1mA", "bc": "current", "superposition": true, "pad": {"shape": "disc", "size": "40"}, "max_iter": 50, "axes": [{"name": "montage", "montages": [{"name": "three", "electrodes": [{"name": "a", "position": "C3", "current": "1mA"}, {"name": "b", "position": "-70,0,60", "current": "1mA"}, {"name": "c", "position": "Fp2", "current": "-2mA"}]}]}, {"name": "scale", "scale": [0.9, 1.0, 1.1]}, {"name": "res", "resolution_mm": [4, 2]}], "fields": {"max": 2}, "faces": "harmonic", "measure_cold": true}
J
printf '\001\002\003\004\005' > "$c/vhp_raw/tiled"
printf '\000\002\003\004' > "$c/vhp_raw/short"
oiiotool --pattern checker:width=2:height=2 6x4 3 -d uint8 -o "$c/png/rgb8.png" > /dev/null
oiiotool --pattern constant:color=0.5 5x3 1 -d uint16 -o "$c/png/grey16.png" > /dev/null
oiiotool --pattern checker 4x4 4 -d uint8 -o "$c/png/rgba.png" > /dev/null
oiiotool --pattern checker:width=2:height=2 6x4 3 -d uint8 -o "$c/tiff/rgb8.tif" > /dev/null
oiiotool --pattern constant:color=0.25 4x3 1 -d uint16 --compression lzw -o "$c/tiff/grey16_lzw.tif" > /dev/null
for f in "$c"/png/*.png "$c"/tiff/*.tif; do mv "$f" "${f%.*}"; done
printf '# slices\navf1432a.png\navf1433b.png\n\nsub/avf1434c.png\n' > "$c/stack_list/vhp"
printf 'slice_010.tif\nslice_002.tif\n' > "$c/stack_list/numbered"
echo "seeds: $(find "$c" -type f | wc -l) files, $(du -sk "$c" | cut -f1) KB in $c"
