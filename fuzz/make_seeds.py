#!/usr/bin/env python3
"""Writes the seed corpora (fuzz/corpus/<target>/) and dictionaries (fuzz/<target>.dict).

The seeds are tiny hand-made inputs: valid files (named ok_*, which the regression tests require
to be accepted) and near-valid ones (truncated, wrong sizes, wrong fields) that a parser must
refuse with its own error. The JSON targets also get the example recipes and scenes of
examples/phantom/. Dictionary words come from the formats and from the JSON Schemas. Run it from
anywhere; it rewrites the files it owns and nothing else:  python3 fuzz/make_seeds.py
"""
import gzip
import json
import pathlib
import struct
import zlib

FUZZ = pathlib.Path(__file__).resolve().parent
ROOT = FUZZ.parent
MARK = b"\n--data--\n"  # fuzz/harness/scratch.h kDataMarker


def put(target, name, data):
    d = FUZZ / "corpus" / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def gz(b):
    return gzip.compress(b, compresslevel=9, mtime=0)


# ---- NRRD ----
def nrrd(fields, data=b"", magic="NRRD0004", keyvalues=()):
    return (magic + "\n" + "".join(f"{k}: {v}\n" for k, v in fields) +
            "".join(f"{k}:={v}\n" for k, v in keyvalues) + "\n").encode() + data


u8 = bytes(range(8))
nrrd_seeds = {
    "ok_u8_spacings.nrrd": nrrd([("type", "uchar"), ("dimension", "3"), ("sizes", "2 2 2"),
                                 ("encoding", "raw"), ("spacings", "1 1 1.5")], u8),
    "ok_rgb_gzip.nrrd": nrrd([("type", "uint8"), ("dimension", "4"), ("space", "left-posterior-superior"),
                              ("sizes", "3 2 2 1"), ("kinds", "RGB-color domain domain domain"),
                              ("space directions", "none (0.5,0,0) (0,0.5,0) (0,0,1)"),
                              ("space origin", "(-10,20.5,3)"), ("endian", "little"),
                              ("encoding", "gzip")], gz(bytes(range(12)))),
    "ok_short_big_2d.nrrd": nrrd([("type", "short"), ("dimension", "2"), ("sizes", "2 3"),
                                  ("endian", "big"), ("encoding", "raw"),
                                  ("space dimension", "2"), ("space directions", "(1,0) (0,2)")],
                                 struct.pack(">6h", -1024, 0, 1, 300, -5, 3071)),
    "ok_float_byteskip.nrrd": nrrd([("type", "float"), ("dimension", "3"), ("sizes", "2 1 1"),
                                    ("endian", "little"), ("encoding", "raw"), ("byte skip", "-1"),
                                    ("# comment", "x")],
                                   b"junk" + struct.pack("<2f", 1.5, -2.0), keyvalues=[("key", "value")]),
    "ok_detached.nhdr": nrrd([("type", "ushort"), ("dimension", "3"), ("sizes", "2 2 1"),
                              ("endian", "little"), ("encoding", "raw"), ("data file", "data.raw")],
                             magic="NRRD0005") + MARK + struct.pack("<4H", 1, 2, 3, 65535),
    "ok_detached_gzip.nhdr": nrrd([("type", "int"), ("dimension", "3"), ("sizes", "1 1 2"),
                                   ("endian", "little"), ("encoding", "gz"),
                                   ("datafile", "data.raw")]) + MARK + gz(struct.pack("<2i", -7, 9)),
    "truncated.nrrd": nrrd([("type", "uchar"), ("dimension", "3"), ("sizes", "4 4 4"),
                            ("encoding", "raw")], u8),
    "gzip_corrupt.nrrd": nrrd([("type", "uchar"), ("dimension", "3"), ("sizes", "2 2 2"),
                               ("encoding", "gzip")], gz(u8)[:-6]),
    "huge_sizes.nrrd": nrrd([("type", "double"), ("dimension", "3"), ("sizes", "1099511627776 2 2"),
                             ("endian", "little"), ("encoding", "raw")], u8),
    "no_blank_line.nrrd": b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n",
}
for k, v in nrrd_seeds.items():
    put("nrrd", k, v)

# ---- MetaImage ----
def mhd(fields, data=b""):
    return "".join(f"{k} = {v}\n" for k, v in fields).encode() + data


common = [("ObjectType", "Image"), ("NDims", "3"), ("DimSize", "2 2 2"), ("BinaryData", "True")]
mha_seeds = {
    "ok_local.mha": mhd(common + [("ElementType", "MET_UCHAR"), ("ElementSpacing", "1 1 1.5"),
                                  ("Offset", "-1 2 3.25"), ("TransformMatrix", "0 1 0 1 0 0 0 0 1"),
                                  ("ElementDataFile", "LOCAL")], u8),
    "ok_zraw.mhd": mhd(common + [("ElementType", "MET_UCHAR"), ("CompressedData", "True"),
                                 ("CompressedDataSize", "3"), ("ElementDataFile", "data.zraw")])
                   + MARK + zlib.compress(u8, 9),
    "ok_zraw_local.mha": mhd(common + [("ElementType", "MET_FLOAT"), ("CompressedData", "true"),
                                       ("ElementDataFile", "LOCAL")])
                         + zlib.compress(struct.pack("<8f", *range(8)), 9),
    "ok_short_msb.mhd": mhd([("NDims", "2"), ("DimSize", "2 2"), ("ElementType", "MET_SHORT"),
                             ("BinaryDataByteOrderMSB", "True"), ("ElementSize", "0.5 0.5"),
                             ("ElementDataFile", "data.raw")])
                        + MARK + struct.pack(">4h", -1000, 0, 40, 1000),
    "ok_rgb_headersize.mhd": mhd([("NDims", "2"), ("DimSize", "2,1"),
                                  ("ElementType", "MET_UCHAR_ARRAY"),
                                  ("ElementNumberOfChannels", "3"), ("HeaderSize", "-1"),
                                  ("ElementDataFile", "data.raw")])
                             + MARK + b"hdr" + bytes(range(6)),
    "truncated.mha": mhd(common + [("ElementType", "MET_DOUBLE"), ("ElementDataFile", "LOCAL")], u8),
    "zraw_bomb.mhd": mhd([("NDims", "3"), ("DimSize", "4096 4096 4096"),
                          ("ElementType", "MET_UCHAR"), ("CompressedData", "True"),
                          ("ElementDataFile", "data.zraw")]) + MARK + zlib.compress(bytes(4096)),
    "list.mhd": mhd(common + [("ElementType", "MET_UCHAR"), ("ElementDataFile", "LIST 2D")]),
}
for k, v in mha_seeds.items():
    put("metaimage", k, v)

# ---- NIfTI-1 ----
def nifti(dims, datatype, bitpix, data, big=False, pixdim=(1, 1, 1, 1), slope=0.0, inter=0.0,
          qform=0, sform=0, quatern=(0, 0, 0), qoffset=(0, 0, 0), srow=None, units=2,
          vox_offset=352.0):
    e = ">" if big else "<"
    h = bytearray(352)
    struct.pack_into(e + "i", h, 0, 348)
    d = [len(dims)] + list(dims) + [1] * (7 - len(dims))
    struct.pack_into(e + "8h", h, 40, *d)
    struct.pack_into(e + "hh", h, 70, datatype, bitpix)
    struct.pack_into(e + "8f", h, 76, *([pixdim[0]] + list(pixdim[1:]) + [0] * (8 - len(pixdim))))
    struct.pack_into(e + "fff", h, 108, vox_offset, slope, inter)
    h[123] = units
    struct.pack_into(e + "hh", h, 252, qform, sform)
    struct.pack_into(e + "3f", h, 256, *quatern)
    struct.pack_into(e + "3f", h, 268, *qoffset)
    if srow:
        struct.pack_into(e + "12f", h, 280, *[v for row in srow for v in row])
    h[344:348] = b"n+1\0"
    return bytes(h) + data


nii_u8 = nifti((2, 2, 2), 2, 8, u8)
nii_seeds = {
    "ok_u8.nii": nii_u8,
    "ok_u8.nii.gz": gz(nii_u8),
    "ok_i16_big_scaled.nii": nifti((2, 2), 4, 16, struct.pack(">4h", -3, 0, 7, 32767), big=True,
                                   slope=2.0, inter=-1024.0, pixdim=(1, 0.5, 0.5)),
    "ok_f32_sform.nii": nifti((2, 1, 2), 16, 32, struct.pack("<4f", 0, 1, 2, 3), sform=1,
                              srow=[(0, -0.8, 0, 10), (0.8, 0, 0, -4), (0, 0, 1.5, 2)]),
    "ok_rgb24_qform.nii": nifti((2, 1, 1), 128, 24, bytes(range(6)), qform=1,
                                pixdim=(-1, 0.3, 0.3, 1), quatern=(0, 0, 1), qoffset=(1, 2, 3),
                                units=10),
    "nifti2.nii": struct.pack("<i", 540) + bytes(400),
    "truncated.nii": nifti((4, 4, 4), 64, 64, u8),
    "pair.nii": nii_u8[:344] + b"ni1\0" + nii_u8[348:],
}
for k, v in nii_seeds.items():
    put("nifti", k, v)

# ---- the volume-file dispatch: byte 0 picks the name (fuzz/harness/ingest_inputs.h) ----
names = ["in.nrrd", "in.nhdr", "in.mhd", "in.mha", "in.nii", "in.nii.gz", "IN.NRRD", "in.gz",
         "in.txt", ".nrrd"]
put("volume_file", "ok_nrrd", bytes([0]) + nrrd_seeds["ok_u8_spacings.nrrd"])
put("volume_file", "ok_nhdr", bytes([1]) + nrrd_seeds["ok_detached.nhdr"])
put("volume_file", "ok_mhd", bytes([2]) + mha_seeds["ok_zraw.mhd"])
put("volume_file", "ok_mha", bytes([3]) + mha_seeds["ok_local.mha"])
put("volume_file", "ok_nii", bytes([4]) + nii_seeds["ok_f32_sform.nii"])
put("volume_file", "ok_nii_gz", bytes([5]) + nii_seeds["ok_u8.nii.gz"])
put("volume_file", "ok_upper_case", bytes([6]) + nrrd_seeds["ok_rgb_gzip.nrrd"])
put("volume_file", "unknown_gz", bytes([7]) + nii_seeds["ok_u8.nii.gz"])
put("volume_file", "nifti_as_nrrd", bytes([0]) + nii_u8)

# ---- Visible Human raw: width byte, height byte, count byte, then the slices ----
put("vh_raw", "ok_2x2x2", bytes([1, 1, 1]) + bytes(range(1, 13)) + bytes(12))
put("vh_raw", "ok_3x1x1_threaded", bytes([2, 0, 0x10]) + bytes(range(9)))
put("vh_raw", "short_slice", bytes([3, 3, 2]) + bytes(range(40)))
put("vh_raw", "bad_layout", bytes([0x85, 1, 0]) + bytes(12))

# ---- landmarks ----
def landmarks(units, pairs):
    return json.dumps({"units": units, "pairs": [
        {"name": f"p{i}", "moving": m, "fixed": f} for i, (m, f) in enumerate(pairs)]})


tet = [([0, 0, 0], [1, 2, 3]), ([10, 0, 0], [21, 2, 3]), ([0, 10, 0], [1, 22, 3]),
       ([0, 0, 10], [1, 2, 13]), ([5, 5, 5], [11, 12, 8])]
put("landmarks", "ok_voxel.json", landmarks("voxel", tet))
put("landmarks", "ok_mm.json", landmarks("mm", [([0.5, 1, 2], [0.5, 1, 2]), ([3, 1, 2], [3, 1, 2.5])]))
put("landmarks", "ok_empty.json", '{"pairs": []}')
put("landmarks", "coplanar.json", landmarks("mm", [(p[0], p[1]) for p in
                                                    [([0, 0, 0], [0, 0, 0]), ([1, 0, 0], [1, 0, 0]),
                                                     ([0, 1, 0], [0, 1, 0]), ([1, 1, 0], [1, 1, 0])]]))
put("landmarks", "bad_units.json", '{"units": "inch", "pairs": []}')
put("landmarks", "bad_point.json", '{"pairs": [{"moving": [1, 2], "fixed": [1, 2, 3]}]}')
put("landmarks", "huge.json", '{"pairs": [{"moving": [1e308, 2, 3], "fixed": [1, 2, 3]}]}')

# ---- zoom-segment landmark files ----
def zoom(segments):
    return json.dumps({"units": "pixel", "segments": [
        {"name": n, "slices": sl, "pairs": [{"name": f"{n}{i}", "slice": k, "moving": m, "fixed": f}
                                            for i, (k, m, f) in enumerate(pairs)]}
        for n, sl, pairs in segments]})


square = [([0, 0], [85, 12]), ([100, 0], [185, 12]), ([100, 100], [185, 112]), ([0, 100], [85, 112])]
put("zoom_segments", "ok_two_segments.json", zoom([
    ("a", [1, 40], [(1 + i * 10, m, f) for i, (m, f) in enumerate(square)]),
    ("b", [41, 136], [(60, m, [f[0] * 0.66, f[1] * 0.66]) for m, f in square])]))
put("zoom_segments", "mirror.json", zoom([("m", [0, 9], [(0, m, [-f[0], f[1]]) for m, f in square])]))
put("zoom_segments", "collinear.json", zoom([("c", [0, 9], [(0, [i, i], [i, i]) for i in range(4)])]))
put("zoom_segments", "overlap.json", zoom([("a", [0, 9], []), ("b", [5, 20], [])]))
put("zoom_segments", "outside.json", zoom([("a", [0, 9], [(10, [0, 0], [0, 0])])]))

# ---- recipes and scenes: the examples, compacted, and a few near-valid variants ----
# Format 2 (the examples) and format 1 (tests/data/recipe-format1, migrated on load).
for f in sorted((ROOT / "examples" / "phantom").glob("*.recipe.json")):
    put("recipe", "ok_" + f.name, json.dumps(json.loads(f.read_text()), separators=(",", ":")))
for f in sorted((ROOT / "tests" / "data" / "recipe-format1").glob("*.recipe.json")):
    put("recipe", "ok_format1_" + f.name, json.dumps(json.loads(f.read_text()), separators=(",", ":")))
liver = json.loads((ROOT / "examples" / "phantom" / "liver.recipe.json").read_text())
variant = json.loads(json.dumps(liver))
variant["steps"][1]["box"]["max"] = [9223372036854775806, 1, 1]
put("recipe", "box_max.json", json.dumps(variant))
h = "0" * 64
put("recipe", "ok_every_step.json", json.dumps({
    "format": "cryoatlas-recipe-2", "source": {"name": "ct", "hash": h},
    "sources": [{"name": "full", "hash": "1" * 64}],
    "steps": [
        {"op": "classify", "threshold": {"lo": 550, "hi": 3071}},
        {"op": "classify", "mode": "union", "imported": {"file": "/x.seg.nrrd", "hash": h, "label": 2, "layer": 1}},
        {"op": "region", "inside": {"name": "body", "version": 2}},
        {"op": "region", "box": {"min": [-1.5, 0, 2], "max": [10, 20, 30], "unit": "mm"}},
        {"op": "region", "sphere": {"centre": [1, 2, 3], "radius": 4}},
        {"op": "region", "cylinder": {"from": [0, 0, 0], "to": [0, 0, 9], "radius": 2}},
        {"op": "close", "radius": 1.5, "unit": "mm", "element": "18"},
        {"op": "margin", "distance": -2},
        {"op": "hollow", "thickness": 1, "side": "centred"},
        {"op": "fill-holes", "axis": "y", "connectivity": 26},
        {"op": "components", "select": "n-largest", "count": 2, "connectivity": 6},
        {"op": "components", "select": "remove-seeds", "seedUnits": "mm", "seeds": [[1.5, 2, 3]]},
        {"op": "components", "select": "min-size", "minSize": 2.5, "minSizeUnit": "mm3"},
        {"op": "smooth", "method": "median", "radius": 1},
        {"op": "smooth", "method": "gaussian", "sigma": 0.8},
        {"op": "logical", "operation": "subtract", "entry": {"name": "vessels", "version": 1}},
        {"op": "edit", "mode": "remove", "polygon": {"axis": "x", "slice": 3, "points": [[0, 0], [4, 0], [4, 4]]}},
        {"op": "edit", "mode": "add", "brush": {"radius": 2, "points": [[1, 2, 3], [4, 5, 6]], "axis": "z"}},
        {"op": "fill-between-slices", "axis": "z", "outlines": [
            {"slice": 1, "polygon": [[0, 0], [4, 0], [4, 4]]}, {"slice": 9, "polygon": [[1, 1], [3, 1], [3, 3]]}]}]}))
put("recipe", "ok_outline_on_other_source.json", json.dumps({
    "format": "cryoatlas-recipe-2", "source": {"name": "rgb", "hash": h},
    "sources": [{"name": "full", "hash": "1" * 64}],
    "steps": [{"op": "classify", "ellipsoids": {"classes": [{"f": 3, "outlines": [
        {"axis": "y", "slice": 4, "polygon": [[0, 0], [9, 0], [9, 9]], "source": "full"}]}]}}]}))
put("recipe", "unpinned_outline_source.json", json.dumps({
    "format": "cryoatlas-recipe-2", "source": {"name": "rgb", "hash": h},
    "steps": [{"op": "classify", "ellipsoids": {"classes": [{"f": 3, "outlines": [
        {"axis": "y", "slice": 4, "polygon": [[0, 0], [9, 0], [9, 9]], "source": "full"}]}]}}]}))
put("recipe", "format1_fields_in_format2.json", json.dumps({
    "format": "cryoatlas-recipe-2", "source": {"name": "ct", "hash": h},
    "classifier": {"kind": "threshold", "lo": 1, "hi": 2}, "steps": [{"op": "close", "radius": 1}]}))
put("recipe", "ok_threshold_inside.json", json.dumps({
    "format": "cryoatlas-recipe-1", "source": {"name": "ct", "hash": "0" * 64},
    "classifier": {"kind": "threshold", "lo": 550, "hi": 3071},
    "region": {"inside": {"name": "body", "version": 2}},
    "morphology": [{"op": "close", "radius": 1.5, "unit": "mm", "element": "18"}],
    "components": {"select": "seeds", "connectivity": 6, "seedUnits": "mm", "seeds": [[1.5, 2, 3]]},
    "logical": [{"op": "subtract", "entry": {"name": "vessels", "version": 1}}],
    "edits": [{"z": 3, "mode": "remove", "polygon": [[0, 0], [4, 0], [4, 4]]}]}))
put("recipe", "not_json.json", '{"format": "cryoatlas-recipe-2", ')
put("recipe", "lo_above_hi.json", json.dumps({
    "format": "cryoatlas-recipe-2", "source": {"name": "ct", "hash": "0" * 64},
    "steps": [{"op": "classify", "threshold": {"lo": 10, "hi": -10}}]}))

for f in sorted((ROOT / "examples" / "phantom").glob("*.scene.json")):
    put("scene", "ok_" + f.name, json.dumps(json.loads(f.read_text()), separators=(",", ":")))
put("scene", "ok_minimal.json", '{"format": "cryoatlas-scene-1", "entries": [{"name": "liver", "version": 3}]}')
put("scene", "ok_view_flag", "superior")
put("scene", "cut_flag", "x<-10.5")
put("scene", "zero_normal.json", json.dumps({"format": "cryoatlas-scene-1", "entries": [{"name": "a"}],
                                             "cuts": [{"point": [0, 0, 0], "normal": [0, 0, 0]}]}))
put("scene", "eye_at_look.json", json.dumps({"format": "cryoatlas-scene-1", "entries": [{"name": "a"}],
                                             "camera": {"eye": [1, 2, 3], "look_at": [1, 2, 3]}}))


# ---- interop: label files (byte 0 picks the name, fuzz/harness/interop_inputs.h) and STL ----
label_names = ["in.seg.nrrd", "in.nrrd", "in.nhdr", "in.nii", "in.nii.gz", "in.mha", "IN.SEG.NRRD",
               "in.png"]
seg = nrrd([("type", "uchar"), ("dimension", "4"), ("space", "left-posterior-superior"),
            ("sizes", "2 2 2 1"), ("kinds", "list domain domain domain"),
            ("space directions", "none (1,0,0) (0,1,0) (0,0,2)"), ("space origin", "(0,0,0)"),
            ("encoding", "gzip")], gz(bytes([1, 0, 1, 1, 0, 0, 0, 1])),
           keyvalues=[("Segment0_ID", "s0"), ("Segment0_Name", "liver"),
                      ("Segment0_LabelValue", "1"), ("Segment0_Layer", "0"),
                      ("Segment0_Color", "0.8 0.3 0.2"), ("Segment1_Name", "medulla"),
                      ("Segment1_LabelValue", "1"), ("Segment1_Layer", "1"),
                      ("Segment1_Tags", "TerminologyEntry:x")])
put("label_file", "ok_seg_nrrd", bytes([0]) + seg)
put("label_file", "ok_plain_nrrd_ras", bytes([1]) + nrrd(
    [("type", "ushort"), ("dimension", "3"), ("space", "right-anterior-superior"),
     ("sizes", "2 1 1"), ("endian", "little"), ("encoding", "raw"),
     ("space directions", "(1,0,0) (0,1,0) (0,0,1)")], struct.pack("<2H", 0, 300)))
put("label_file", "ok_nii", bytes([3]) + nii_u8)
put("label_file", "ok_nii_gz", bytes([4]) + gz(nii_u8))
put("label_file", "colour", bytes([1]) + nrrd_seeds["ok_rgb_gzip.nrrd"])
put("label_file", "float_labels", bytes([2]) + nrrd_seeds["ok_float_byteskip.nrrd"])
put("label_file", "ok_mha", bytes([5]) + mha_seeds["ok_local.mha"])
put("label_file", "not_a_label_file", bytes([7]) + nii_u8)
put("label_file", "segment_without_label", bytes([0]) + seg.replace(b"Segment1_LabelValue:=1\n", b""))


def stl(triangles):
    out = b"cryoatlas fuzz seed".ljust(80, b" ") + struct.pack("<I", len(triangles))
    for t in triangles:
        out += struct.pack("<12fH", 0, 0, 1, *[c for v in t for c in v], 0)
    return out


put("stl", "ok_tetrahedron.stl", stl([((0, 0, 0), (1, 0, 0), (0, 1, 0)), ((0, 0, 0), (0, 0, 1), (1, 0, 0)),
                                      ((0, 0, 0), (0, 1, 0), (0, 0, 1)), ((1, 0, 0), (0, 0, 1), (0, 1, 0))]))
put("stl", "ok_empty.stl", stl([]))
put("stl", "count_too_large.stl", stl([((0, 0, 0), (1, 0, 0), (0, 1, 0))])[:80] + struct.pack("<I", 0xFFFFFFFF))
put("stl", "truncated.stl", b"solid ascii\n")

# ---- dictionaries ----
def schema_words(name):
    d = json.loads((ROOT / "schema" / f"{name}.schema.json").read_text())
    words = set()

    def walk(x):
        if isinstance(x, dict):
            for k, v in x.items():
                if k == "properties" and isinstance(v, dict):
                    words.update(f'"{p}":' for p in v)
                if k in ("enum", "const"):
                    words.update(f'"{e}"' for e in (v if isinstance(v, list) else [v])
                                 if isinstance(e, str))
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)
    walk(d)
    return sorted(words)


def esc(w):
    return "".join(c if 32 <= ord(c) < 127 and c not in '"\\' else "\\x%02x" % ord(c) for c in w)


def write_dict(target, words):
    lines = [f"# libFuzzer dictionary for fuzz_{target} (written by fuzz/make_seeds.py)"]
    lines += [f'"{esc(w)}"' for w in dict.fromkeys(words)]
    (FUZZ / f"{target}.dict").write_text("\n".join(lines) + "\n")


json_words = ["{", "}", "[", "]", ",", ":", "null", "true", "false", "-0", "1e308", "-1e308",
              "1e-320", "9223372036854775807", "-9223372036854775808", "18446744073709551615",
              "0.5"]
nrrd_words = ["NRRD0004", "NRRD0005", "NRRD0001", "type: ", "dimension: ", "sizes: ",
              "encoding: ", "endian: ", "spacings: ", "space: ", "space dimension: ",
              "space directions: ", "space origin: ", "kinds: ", "data file: ", "datafile: ",
              "byte skip: ", "line skip: ", "raw", "gzip", "gz", "little", "big", "none", "LIST",
              "uchar", "short", "ushort", "int", "uint", "float", "double", "int64", "uint64",
              "signed char", "RGB-color", "domain", "space", "3D-vector", "???", "(1,0,0)",
              "left-posterior-superior", "right-anterior-superior", "scanner-xyz", "3D-right-handed",
              "scanner-xyzt", "data.raw", "%d", ":=", "\n\n", "\r\n", "-1", "1099511627776",
              "\x1f\x8b\x08", MARK.decode()]
write_dict("nrrd", nrrd_words)
meta_words = ["ObjectType = Image", "NDims = ", "DimSize = ", "ElementType = ",
              "ElementSpacing = ", "ElementSize = ", "Offset = ", "Origin = ", "Position = ",
              "TransformMatrix = ", "Rotation = ", "Orientation = ", "BinaryData = ",
              "BinaryDataByteOrderMSB = ", "ElementByteOrderMSB = ", "CompressedData = ",
              "CompressedDataSize = ", "HeaderSize = ", "ElementNumberOfChannels = ",
              "ElementDataFile = ", "LOCAL", "LIST", "data.raw", "data.zraw", "True", "False",
              "MET_UCHAR", "MET_CHAR", "MET_USHORT", "MET_SHORT", "MET_UINT", "MET_INT",
              "MET_LONG", "MET_ULONG", "MET_LONG_LONG", "MET_ULONG_LONG", "MET_FLOAT",
              "MET_DOUBLE", "_ARRAY", "%d", "-1", "\x78\xda", "\x78\x9c", MARK.decode()]
write_dict("metaimage", meta_words)
write_dict("nifti", ["\x5c\x01\x00\x00", "\x00\x00\x01\x5c", "\x1c\x02\x00\x00", "n+1\x00",
                     "ni1\x00", "\x00\x00\xb0\x43", "\x43\xb0\x00\x00", "\x1f\x8b\x08",
                     "\x00\x00\x80\x7f", "\x00\x00\xc0\x7f", "\xff\x7f", "\x00\x80"])
write_dict("volume_file", nrrd_words + meta_words + ["n+1\x00", "\x5c\x01\x00\x00"])
write_dict("landmarks", json_words + ['"units":', '"pairs":', '"name":', '"moving":', '"fixed":',
                                      '"voxel"', '"mm"'])
write_dict("recipe", json_words + schema_words("recipe") + schema_words("recipe-1"))
write_dict("label_file", nrrd_words + ["Segment0_", "Segment1_", "_ID:=", "_Name:=",
                                       "_LabelValue:=", "_Layer:=", "_Color:=",
                                       "_ColorAutoGenerated:=", "_Tags:=", "list", ":=",
                                       "n+1\x00", "\x5c\x01\x00\x00"])
write_dict("zoom_segments", json_words + ['"units":', '"pixel"', '"segments":', '"slices":',
                                          '"pairs":', '"name":', '"slice":', '"moving":',
                                          '"fixed":'])
write_dict("scene", json_words + schema_words("scene") + ["x>", "y<", "z>", "anterior"])
