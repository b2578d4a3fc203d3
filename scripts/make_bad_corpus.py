#!/usr/bin/env python3
"""Writes the malformed-scene regression corpus tests/data/bad/ (and its
expected.json) from the recipes below, or checks the CLI against it.

  scripts/make_bad_corpus.py [--out DIR]          regenerate the corpus
  scripts/make_bad_corpus.py --verify             fail if the committed corpus
      differs from what the recipes make
  scripts/make_bad_corpus.py --jpeg-seeds DIR     write fuzzer seeds (GLBs with a
      JPEG texture in the BIN chunk) to DIR
  scripts/make_bad_corpus.py --check-cli BINARY   run `BINARY render` on every
      file: errors must exit 2 with a one-line message naming the file and
      containing the expected text; warning cases must render (exit 0) and
      print the expected warning.

Every file is small and made here, never by hand. Fuzzer findings are added as
recipes too (the `fuzz_*` entries), with the bytes the fuzzer found.
"""
import argparse
import base64
import copy
import json
import os
import struct
import subprocess
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
FINDINGS = os.path.join(HERE, "..", "fuzz", "findings")  # fuzzer inputs, kept byte for byte
DEFAULT_OUT = os.path.join(HERE, "..", "tests", "data", "bad")

POS = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
IDX = struct.pack("<3H", 0, 1, 2) + b"\0\0"
BUF = POS + IDX  # 44 bytes


def data_uri(b, mime="application/octet-stream"):
    return "data:%s;base64,%s" % (mime, base64.b64encode(b).decode())


def triangle(buf=BUF, uri=None):
    """A valid one-triangle glTF (as a dict) with an embedded buffer."""
    return {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.2, 1]}}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 6},
        ],
        "buffers": [{"byteLength": len(buf), "uri": uri if uri is not None else data_uri(buf)}],
    }


def edit(fn, buf=BUF):
    g = triangle(buf)
    fn(g)
    return json.dumps(g).encode()


def glb(gltf_dict=None, json_bytes=None, bin_bytes=BUF, version=2, length=None, json_type=b"JSON",
        bin_type=b"BIN\0", bin_length=None):
    if json_bytes is None:
        g = copy.deepcopy(gltf_dict or triangle())
        g["buffers"] = [{"byteLength": len(bin_bytes)}]
        json_bytes = json.dumps(g).encode()
    json_bytes += b" " * ((4 - len(json_bytes) % 4) % 4)
    body = struct.pack("<I", len(json_bytes)) + json_type + json_bytes
    if bin_bytes is not None:
        padded = bin_bytes + b"\0" * ((4 - len(bin_bytes) % 4) % 4)
        body += struct.pack("<I", len(padded) if bin_length is None else bin_length) + bin_type + padded
    total = 12 + len(body)
    return b"glTF" + struct.pack("<II", version, total if length is None else length) + body


def png_chunk(kind, payload):
    return struct.pack(">I", len(payload)) + kind + payload + struct.pack(">I", zlib.crc32(kind + payload))


def png_header(width, height):
    """A PNG (valid chunk CRCs) claiming width x height, with one tiny IDAT:
    the header decodes, the pixels do not (a decompression-bomb stand-in)."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + png_chunk(b"IDAT", zlib.compress(b"\0" * 64))
            + png_chunk(b"IEND", b""))


def jpeg_segment(marker, payload, length=None):
    return b"\xff" + bytes([marker]) + struct.pack(">H", len(payload) + 2 if length is None else length) + payload


def jpeg(width=8, height=8, sof_length=None, dqt_length=None, dht_counts=b"\x01" + b"\x00" * 15, frame=True):
    """A baseline greyscale JPEG, made by hand: one quantization table, one
    one-code Huffman table each for DC (category 0) and AC (EOB), every block
    DC 0 and EOB. It decodes to a uniform grey 128 (checked with oiiotool)."""
    dqt = jpeg_segment(0xDB, b"\x00" + b"\x01" * 64, dqt_length)
    sof = jpeg_segment(0xC0, struct.pack(">BHHB", 8, height, width, 1) + b"\x01\x11\x00", sof_length)
    dht = jpeg_segment(0xC4, b"\x00" + dht_counts + b"\x00") + jpeg_segment(0xC4, b"\x10" + dht_counts + b"\x00")
    sos = jpeg_segment(0xDA, b"\x01\x01\x00\x00\x3f\x00")
    blocks = ((min(width, 64) + 7) // 8) * ((min(height, 64) + 7) // 8)
    bits = "00" * blocks
    bits += "1" * (-len(bits) % 8)
    scan = bytes(int(bits[i:i + 8], 2) for i in range(0, len(bits), 8)).replace(b"\xff", b"\xff\x00")
    return b"\xff\xd8" + dqt + (sof if frame else b"") + dht + sos + scan + b"\xff\xd9"


def jpeg_in_glb(jpg, view_extra=0):
    """A GLB whose texture is a JPEG in the BIN chunk (a bufferView image), so
    a fuzzer mutates the JPEG bytes themselves rather than base64 text. The
    image's bufferView claims `view_extra` more bytes than the JPEG has."""
    g = json.loads(with_image("x.jpg"))
    g["images"] = [{"bufferView": 2, "mimeType": "image/jpeg"}]
    g["bufferViews"].append({"buffer": 0, "byteOffset": len(BUF), "byteLength": len(jpg) + view_extra})
    return glb(g, bin_bytes=BUF + jpg)


def with_image(uri):
    def fn(g):
        g["images"] = [{"uri": uri}]
        g["textures"] = [{"source": 0}]
        g["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
        g["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = 2
        g["accessors"].append({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC2"})
    return edit(fn)


def buffer_uri(uri):
    return edit(lambda g: g["buffers"][0].update(uri=uri))


def chain(n):
    g = triangle()
    g["nodes"] = [{"children": [i + 1]} for i in range(n)] + [{"mesh": 0}]
    return json.dumps(g).encode()


def dag(n):
    g = triangle()
    g["nodes"] = [{"children": [i + 1, i + 1]} for i in range(n)] + [{"mesh": 0}]
    return json.dumps(g).encode()


def many_copies(indices=40002):
    """A small GLB whose one mesh (3 vertices, `indices` ubyte indices) is
    drawn by enough nodes with a singular transform (scale 0: no instance,
    each reads a copy) to go over the loader's geometry budget: the 256 MiB
    floor of max(256 MiB, 64 x file size), charged at 32 bytes a vertex and
    8 an index per copy. (Nodes with invertible transforms would be
    instances of one stored copy, which the budget does not charge.)"""
    nodes = (256 << 20) // (3 * 32 + 8 * indices) + 2
    g = triangle()
    g["meshes"][0]["primitives"][0].pop("material")
    g.pop("materials")
    g["accessors"][1].update(componentType=5121, count=indices)
    g["bufferViews"][1].update(byteLength=indices)
    g["nodes"] = [{"mesh": 0, "scale": [0, 0, 0]} for _ in range(nodes)]
    g["scenes"] = [{"nodes": list(range(nodes))}]
    return glb(g, bin_bytes=POS + bytes(i % 3 for i in range(indices)))


def set_path(path, value):
    def fn(g):
        obj = g
        for k in path[:-1]:
            obj = obj[k]
        obj[path[-1]] = value
    return fn


NAN_POS = struct.pack("<9f", float("nan"), 0, 0, 1, 0, 0, 0, 1, 0)
INF_POS = struct.pack("<9f", float("inf"), 0, 0, 1, 0, 0, 0, 1, 0)
DEGENERATE_POS = struct.pack("<9f", 0, 0, 0, 1, 1, 1, 2, 2, 2)  # collinear
# Two triangles: one with a NaN vertex, one valid (vertices 3..5).
MIXED_POS = struct.pack("<18f", float("nan"), 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0)
MIXED_IDX = struct.pack("<6H", 0, 1, 2, 3, 4, 5)


def mixed(g):
    g["accessors"][0]["count"] = 6
    g["accessors"][1]["count"] = 6
    g["bufferViews"] = [{"buffer": 0, "byteOffset": 0, "byteLength": 72},
                        {"buffer": 0, "byteOffset": 72, "byteLength": 12}]


def cases():
    """(file name, bytes, {"error": text} or {"warning": text})."""
    E = lambda t: {"error": t}
    W = lambda t: {"warning": t}
    valid_glb = glb()
    yield "empty.glb", b"", E("empty file")
    yield "whitespace.gltf", b"  \n\t ", E("empty file")
    yield "garbage.gltf", b"hello, world", E("neither a glTF binary")
    yield "wrong_magic.glb", b"glTX" + valid_glb[4:], E("neither a glTF binary")
    yield "truncated_header.glb", valid_glb[:8], E("truncated GLB header")
    yield "truncated_half.glb", valid_glb[: len(valid_glb) // 2], E("truncated: the GLB header declares")
    yield "glb_version1.glb", glb(version=1), E("GLB container version 1")
    yield "glb_length_too_small.glb", glb(length=16), E("leaves no room for the JSON chunk")
    yield "glb_json_past_end.glb", valid_glb[:12] + struct.pack("<I", 100000) + valid_glb[16:], E(
        "JSON chunk (100000 bytes) runs past the end")
    yield "glb_first_chunk_not_json.glb", glb(json_type=b"JSOX"), E("first GLB chunk is not JSON")
    yield "glb_second_chunk_not_bin.glb", glb(bin_type=b"XYZ\0"), E("second GLB chunk is not BIN")
    yield "glb_bin_past_end.glb", glb(bin_length=4096), E("BIN chunk (4096 bytes) runs past the end")
    yield "glb_bin_unaligned.glb", glb(bin_length=42), E("not a positive multiple of 4")
    yield "glb_buffer_longer_than_bin.glb", glb(json_bytes=json.dumps(
        dict(triangle(), buffers=[{"byteLength": 4096}])).encode()), E("byteLength")
    yield "invalid_json.gltf", b'{"asset": {"version": "2.0"}, "nodes": [', E("not a valid glTF file")
    yield "json_not_object.gltf", b"[1, 2, 3]", E("neither a glTF binary")
    yield "no_asset.gltf", edit(lambda g: g.pop("asset")), E("not a valid glTF file")
    yield "version_1.gltf", edit(set_path(["asset", "version"], "1.0")), E("unsupported glTF version '1.0'")
    yield "version_3.gltf", edit(set_path(["asset", "version"], "3.0")), E("unsupported glTF version '3.0'")
    yield "min_version_2_1.gltf", edit(set_path(["asset", "minVersion"], "2.1")), E("requires glTF 2.1")
    yield "required_extension.gltf", edit(set_path(["extensionsRequired"], ["KHR_draco_mesh_compression"])), E(
        "requires the unsupported extension KHR_draco_mesh_compression")
    # References out of range.
    yield "accessor_missing.gltf", edit(set_path(["meshes", 0, "primitives", 0, "attributes", "POSITION"], 7)), E(
        "POSITION accessor 7 does not exist")
    yield "index_accessor_missing.gltf", edit(set_path(["meshes", 0, "primitives", 0, "indices"], 9)), E("primitive indices accessor out of bounds")
    yield "bufferview_missing.gltf", edit(set_path(["accessors", 0, "bufferView"], 5)), E(
        "references bufferView 5, which does not exist")
    yield "buffer_missing.gltf", edit(set_path(["bufferViews", 0, "buffer"], 3)), E("buffer 3")
    yield "index_out_of_range.gltf", edit(lambda g: None, buf=POS + struct.pack("<3H", 0, 1, 9) + b"\0\0"), E(
        "index 9 out of range (3 vertices)")
    yield "material_missing.gltf", edit(set_path(["meshes", 0, "primitives", 0, "material"], 4)), E(
        "material 4 does not exist")
    yield "mesh_missing.gltf", edit(set_path(["nodes", 0, "mesh"], 6)), E("mesh 6 does not exist")
    yield "camera_missing.gltf", edit(set_path(["nodes", 0, "camera"], 2)), E("camera 2 does not exist")
    yield "node_missing.gltf", edit(set_path(["scenes", 0, "nodes"], [0, 5])), E("node 5 does not exist")
    yield "child_missing.gltf", edit(set_path(["nodes", 0, "children"], [12])), E("node 12 does not exist")
    yield "scene_missing.gltf", edit(set_path(["scene"], 3)), E("default scene 3 does not exist")
    # Counts and offsets that overflow or run past their buffer.
    yield "count_past_view.gltf", edit(set_path(["accessors", 0, "count"], 1000)), E(
        "1000 elements at offset 0 run past the end of bufferView 0")
    yield "count_overflow.gltf", edit(set_path(["accessors", 0, "count"], 2 ** 62)), E("run past the end")
    yield "count_u64_max.gltf", edit(set_path(["accessors", 0, "count"], 2 ** 64 - 1)), E("18446744073709551615 elements at offset 0 run past the end")
    yield "accessor_offset_past_view.gltf", edit(set_path(["accessors", 0, "byteOffset"], 40)), E(
        "run past the end of bufferView 0")
    yield "view_past_buffer.gltf", edit(set_path(["bufferViews", 0, "byteLength"], 4000)), E(
        "bufferView 0 (offset 0, length 4000) runs past the end of buffer 0 (44 bytes)")
    yield "view_offset_overflow.gltf", edit(set_path(["bufferViews", 0, "byteOffset"], 2 ** 63)), E(
        "bufferView 0 (offset 9223372036854775808, length 36) runs past the end")
    yield "stride_too_small.gltf", edit(set_path(["bufferViews", 0, "byteStride"], 4)), E(
        "byteStride 4 is smaller than an element (12 bytes)")
    yield "buffer_shorter_than_declared.gltf", edit(set_path(["buffers", 0, "byteLength"], 4000)), E(
        "Failed to decode 'uri'")
    yield "count_negative.gltf", edit(set_path(["accessors", 0, "count"], -3)), E("glTF")
    yield "count_not_number.gltf", edit(set_path(["accessors", 0, "count"], "three")), E("glTF")
    # Primitives that are not triangles.
    yield "points_only.gltf", edit(set_path(["meshes", 0, "primitives", 0, "mode"], 0)), E(
        "no triangle meshes (1 non-triangle primitives skipped)")
    yield "lines_only.gltf", edit(set_path(["meshes", 0, "primitives", 0, "mode"], 1)), E("no triangle meshes")
    yield "invalid_mode.gltf", edit(set_path(["meshes", 0, "primitives", 0, "mode"], 42)), E(
        "invalid primitive mode 42")
    yield "position_vec2.gltf", edit(set_path(["accessors", 0, "type"], "VEC2")), E(
        "POSITION accessor 0 has 2 components, expected 3")
    yield "position_ushort.gltf", edit(set_path(["accessors", 0, "componentType"], 5123)), E(
        "POSITION accessor 0 has unsupported component type 5123")
    yield "no_position.gltf", edit(set_path(["meshes", 0, "primitives", 0, "attributes"], {"NORMAL": 0})), E(
        "no triangle meshes")
    yield "no_meshes.gltf", edit(lambda g: (g.pop("meshes"), g["nodes"][0].pop("mesh"))), E("no triangle meshes")
    # Node graphs with cycles, shared nodes, depth.
    yield "cycle.gltf", edit(set_path(["nodes"], [{"mesh": 0, "children": [1]}, {"children": [0]}])), E(
        "the node graph has a cycle")
    yield "self_child.gltf", edit(set_path(["nodes"], [{"mesh": 0, "children": [0]}])), E(
        "the node graph has a cycle")
    yield "shared_child.gltf", edit(lambda g: (
        set_path(["nodes"], [{"children": [2]}, {"children": [2]}, {"mesh": 0}])(g),
        set_path(["scenes", 0, "nodes"], [0, 1])(g))), E("more than one parent")
    yield "scene_lists_node_twice.gltf", edit(set_path(["scenes", 0, "nodes"], [0, 0])), E("listed twice")
    yield "exponential_dag.gltf", dag(64), E("more than one parent")
    yield "deep_hierarchy.gltf", chain(1100), E("deeper than 1000 levels")
    # Resource limits: one mesh copied past the geometry budget.
    yield "many_copies.glb", many_copies(), E(
        "reads more geometry than its size allows (over 256 MiB of vertices and indices)")
    # External references.
    yield "uri_absolute.gltf", buffer_uri("/etc/passwd"), E("'/etc/passwd' refused: absolute path")
    yield "uri_dotdot.gltf", buffer_uri("../secret.bin"), E("'../secret.bin' refused: '..' leaves")
    yield "uri_dotdot_inner.gltf", buffer_uri("sub/../../secret.bin"), E("refused: '..' leaves")
    yield "uri_percent_dotdot.gltf", buffer_uri("%2e%2e/secret.bin"), E("refused: '..' leaves")
    yield "uri_url.gltf", buffer_uri("http://example.com/x.bin"), E("refused: URLs are not supported")
    yield "uri_file_url.gltf", buffer_uri("file:///etc/passwd"), E("refused: URLs are not supported")
    yield "uri_shell_subst.gltf", buffer_uri("$(touch pwned).bin"), E("refused: looks like shell syntax")
    yield "uri_backtick.gltf", buffer_uri("`id`.bin"), E("refused: looks like shell syntax")
    yield "uri_semicolon.gltf", buffer_uri("a.bin; rm -rf x"), E("refused: looks like shell syntax")
    yield "uri_glob.gltf", buffer_uri("*.bin"), E("refused: looks like shell syntax")
    yield "uri_tilde.gltf", buffer_uri("~/x.bin"), E("refused: home-directory expansion")
    yield "uri_env.gltf", buffer_uri("${HOME}/x.bin"), E("refused: looks like shell syntax")
    yield "uri_missing_file.gltf", buffer_uri("no_such_file.bin"), E("'no_such_file.bin' refused: no such file")
    yield "uri_directory.gltf", buffer_uri("subdir"), E("'subdir' refused: not a regular file")
    yield "uri_ok_external.gltf", buffer_uri("subdir/ok.bin"), {}
    yield "subdir/ok.bin", BUF, None
    yield "image_uri_absolute.gltf", with_image("/etc/passwd"), W("'/etc/passwd' refused: absolute path")
    yield "image_uri_dotdot.gltf", with_image("../x.png"), W("'../x.png' refused: '..' leaves")
    yield "image_uri_url.gltf", with_image("https://example.com/x.png"), W("refused: URLs are not supported")
    yield "image_uri_shell.gltf", with_image("$(id).png"), W("refused: looks like shell syntax")
    yield "image_not_png.gltf", with_image(data_uri(b"GIF89a not really", "image/png")), W("not a PNG or JPEG")
    yield "image_too_large.gltf", with_image(data_uri(png_header(100000, 100000), "image/png")), W(
        "above the texture size limit")
    yield "image_truncated_png.gltf", with_image(data_uri(png_header(4, 4), "image/png")), W("image 0")
    # JPEG structure, checked before OpenImageIO decodes it (image_check.h).
    jpg = jpeg()
    jpg_uri = lambda b: with_image(data_uri(b, "image/jpeg"))
    yield "image_jpeg_ok.gltf", jpg_uri(jpg), {}
    yield "image_jpeg_ok_in_glb.glb", jpeg_in_glb(jpg), {}
    yield "jpeg_truncated_header.gltf", jpg_uri(jpg[:40]), W("segment FFDB (67 bytes) runs past the end of the data")
    yield "jpeg_truncated_scan.gltf", jpg_uri(jpg[:-3]), W("truncated: no EOI marker")
    yield "jpeg_truncated_in_glb.glb", jpeg_in_glb(jpg[:100]), W("malformed JPEG")
    yield "jpeg_bad_marker_length.gltf", jpg_uri(jpeg(dqt_length=0xFFFF)), W(
        "segment FFDB (65535 bytes) runs past the end of the data")
    yield "jpeg_marker_length_below_2.gltf", jpg_uri(jpeg(sof_length=1)), W("segment FFC0: length 1 is below 2")
    yield "jpeg_huge_sof.gltf", jpg_uri(jpeg(60000, 60000)), W("60000x60000 is above the texture size limit")
    yield "jpeg_too_many_pixels.gltf", jpg_uri(jpeg(16000, 16000)), W("16000x16000 is above the texture size limit")
    yield "jpeg_zero_width.gltf", jpg_uri(jpeg(0, 8)), W("frame size 0x8")
    yield "jpeg_no_frame.gltf", jpg_uri(jpeg(frame=False)), W("scan before the frame header")
    yield "jpeg_bad_huffman_counts.gltf", jpg_uri(jpeg(dht_counts=b"\xc8" + b"\x00" * 15)), W(
        "malformed Huffman table")
    # Fuzzer findings (fuzz/findings, byte for byte) and their distilled form.
    # A PNG whose IDAT chunk runs past the end of the data: OpenImageIO 2.4
    # leaked a string when libpng longjmp'd out of its read callback.
    with open(os.path.join(FINDINGS, "leak-b5fd3b2fc4246be221d5097fcfb2c406c5510f4e"), "rb") as f:
        raw = f.read()
    yield "fuzz_png_leak_raw.gltf", raw, E("no triangle meshes")
    # A GLB image whose bufferView runs past its buffer: tinygltf 2.7 passed
    # the out-of-bounds span to the image decoder: a JPEG without EOI there
    # was scanned past the buffer (heap overflow under ASan).
    with open(os.path.join(FINDINGS, "crash-05fa69478446cb755ac43035350ea63f8dca671f"), "rb") as f:
        raw = f.read()
    yield "fuzz_jpeg_view_past_buffer_raw.glb", raw, E("no triangle meshes")
    yield "fuzz_jpeg_view_past_buffer.glb", jpeg_in_glb(jpeg()[:-2], view_extra=4096), W(
        "image 0: bufferView 2 runs past the end of buffer 0")
    png = png_header(4, 4)
    yield "fuzz_png_chunk_past_end.gltf", with_image(data_uri(png[:40], "image/png")), W("malformed PNG")
    yield "fuzz_png_bad_crc.gltf", with_image(data_uri(png[:29] + b"\0" + png[30:], "image/png")), W(
        "malformed PNG")
    # Geometry hygiene.
    yield "nan_vertex_only.gltf", edit(lambda g: None, buf=NAN_POS + IDX), E("nothing left to render")
    yield "inf_vertex_only.gltf", edit(lambda g: None, buf=INF_POS + IDX), E("nothing left to render")
    yield "degenerate_only.gltf", edit(lambda g: None, buf=DEGENERATE_POS + IDX), E("nothing left to render")
    yield "nan_and_valid.gltf", edit(mixed, buf=MIXED_POS + MIXED_IDX), W(
        "1 triangles dropped (non-finite vertices or zero area)")


def jpeg_seeds(out):
    """Fuzzer seeds: GLBs whose texture is a JPEG in the BIN chunk. The
    hand-made JPEG and its corpus variants, plus (when oiiotool is installed)
    libjpeg-turbo output: baseline, progressive, greyscale, 4:2:0."""
    import shutil
    os.makedirs(out, exist_ok=True)
    jpegs = {"handmade": jpeg(), "handmade_wide": jpeg(64, 16), "handmade_huge_sof": jpeg(60000, 60000)}
    oiiotool = shutil.which("oiiotool")
    variants = {"baseline": [], "progressive": ["--attrib", "jpeg:progressive", "1"],
                "grey": ["--ch", "R"], "sub420": ["--attrib", "jpeg:subsampling", "4:2:0"]}
    with tempfile.TemporaryDirectory() as tmp:
        for name, extra in variants.items() if oiiotool else []:
            path = os.path.join(tmp, name + ".jpg")
            subprocess.run([oiiotool, "--pattern", "checker:width=4:height=4:color1=0.9,0.2,0.1", "24x16", "3"]
                           + extra + ["--attrib", "ImageDescription", "seed", "-o", path], check=True)
            with open(path, "rb") as f:
                jpegs["oiio_" + name] = f.read()
    for name, data in jpegs.items():
        with open(os.path.join(out, "jpeg_%s.glb" % name), "wb") as f:
            f.write(jpeg_in_glb(data))
    print("wrote %d JPEG seeds to %s" % (len(jpegs), out))


def write(out):
    expected = {}
    os.makedirs(os.path.join(out, "subdir"), exist_ok=True)
    for name, data, expect in cases():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)
        if expect is not None:
            expected[name] = expect
    with open(os.path.join(out, "expected.json"), "w") as f:
        json.dump(expected, f, indent=1, sort_keys=True)
        f.write("\n")
    print("wrote %d files to %s" % (len(expected), out))


def check_cli(binary, corpus, only=None, timeout=120):
    with open(os.path.join(corpus, "expected.json")) as f:
        expected = json.load(f)
    if only is not None:
        expected = {n: e for n, e in expected.items() if n in only}
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name, expect in sorted(expected.items()):
            path = os.path.join(corpus, name)
            cmd = [binary, "render", path, "--size", "8x8", "--spp", "1", "--out", os.path.join(tmp, "o.png")]
            try:
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
            except subprocess.TimeoutExpired:
                failures += 1
                print("FAIL %s: still running after %d s, expected %s" % (name, timeout, expect))
                continue
            err_lines = [l for l in r.stderr.splitlines() if l.startswith("error: ")]
            ok = True
            if "error" in expect:
                ok = (r.returncode == 2 and len(err_lines) == 1 and path in err_lines[0]
                      and expect["error"] in err_lines[0])
            else:
                ok = r.returncode == 0 and (expect.get("warning", "") in r.stderr)
            if not ok:
                failures += 1
                print("FAIL %s: exit %d, expected %s\n  stderr: %s" % (name, r.returncode, expect, r.stderr.strip()))
    print("%d of %d corpus files behave as expected" % (len(expected) - failures, len(expected)))
    return 1 if failures else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=DEFAULT_OUT)
    ap.add_argument("--check-cli", metavar="BINARY")
    ap.add_argument("--verify", action="store_true")
    ap.add_argument("--jpeg-seeds", metavar="DIR", help="write JPEG-heavy fuzzer seeds to DIR and exit")
    args = ap.parse_args()
    if args.jpeg_seeds:
        jpeg_seeds(args.jpeg_seeds)
        return
    if args.verify:
        import filecmp
        with tempfile.TemporaryDirectory() as tmp:
            write(tmp)
            stale = [n for n, _, _ in cases() if not os.path.exists(os.path.join(args.out, n))
                     or not filecmp.cmp(os.path.join(tmp, n), os.path.join(args.out, n), shallow=False)]
            if not filecmp.cmp(os.path.join(tmp, "expected.json"), os.path.join(args.out, "expected.json"), False):
                stale.append("expected.json")
        if stale:
            print("stale corpus files (run scripts/make_bad_corpus.py):", " ".join(stale))
            sys.exit(1)
        sys.exit(0)
    if args.check_cli:
        sys.exit(check_cli(args.check_cli, args.out))
    write(args.out)


if __name__ == "__main__":
    main()
