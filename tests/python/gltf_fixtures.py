"""Small glTF files written by the tests themselves: PNG images (zlib, no imaging library)
and quads with UVs, so that a test states its scene in full."""
import base64
import json
import struct
import zlib

import numpy as np


def png_bytes(pixels):
    """An 8-bit PNG of pixels: (H, W) grey or (H, W, 4) RGBA, floats in [0, 1] or uint8."""
    a = np.asarray(pixels)
    if a.dtype != np.uint8:
        a = (np.clip(a, 0.0, 1.0) * 255 + 0.5).astype(np.uint8)
    h, w = a.shape[:2]
    colour_type = 0 if a.ndim == 2 else 6
    raw = b"".join(b"\x00" + a[j].tobytes() for j in range(h))

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour_type, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def quads_gltf(path, quads, materials, images=(), samplers=()):
    """Writes path (.gltf, buffers embedded): quads = [(z, material index)], each the unit square
    x, y in [0, 1] at height z facing +z with UV = (x, y); materials, images, samplers as glTF
    dicts (textures: one per image, with sampler 0 when samplers are given)."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    nrm = np.tile(np.array([0, 0, 1], dtype=np.float32), (4, 1))
    uv = pos[:, :2].copy()
    idx = np.array([0, 1, 2, 0, 2, 3], dtype=np.uint16)
    blob = nrm.tobytes() + uv.tobytes() + idx.tobytes()
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
             {"buffer": 0, "byteOffset": 80, "byteLength": 12}]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
                 {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                 {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}]
    meshes = []
    for z, material in quads:
        p = pos.copy()
        p[:, 2] = z
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": 48})
        blob += p.tobytes()
        accessors.append({"bufferView": len(views) - 1, "componentType": 5126, "count": 4, "type": "VEC3",
                          "min": p.min(0).tolist(), "max": p.max(0).tolist()})
        meshes.append({"primitives": [{"attributes": {"POSITION": len(accessors) - 1, "NORMAL": 0, "TEXCOORD_0": 1},
                                       "indices": 2, "material": material}]})
    doc = {"asset": {"version": "2.0"},
           "buffers": [{"uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode(),
                        "byteLength": len(blob)}],
           "bufferViews": views, "accessors": accessors, "materials": list(materials), "meshes": meshes,
           "nodes": [{"mesh": i} for i in range(len(meshes))], "scenes": [{"nodes": list(range(len(meshes)))}],
           "scene": 0}
    if images:
        doc["images"] = list(images)
        doc["textures"] = [dict({"source": i}, **({"sampler": 0} if samplers else {})) for i in range(len(images))]
    if samplers:
        doc["samplers"] = list(samplers)
    path.write_text(json.dumps(doc))
    return path
