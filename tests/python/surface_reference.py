"""Independent references for surface-space displacement, in numpy.

read_glb_mesh: one mesh of a .glb (positions, normals, UVs, indices, its node's rotation and
translation applied), without the renderer's loader. height_bilinear: a height map sampled as
the definition says (glTF UVs: v = 0 is row 0, texel centres at (i + 0.5) / W; REPEAT).
displaced_reference_mesh: the base mesh subdivided n x n per triangle and displaced vertex by
vertex along the interpolated normal by (height - midlevel) * scale: renormalized, as Cycles'
Displacement node does after subdivision, or (renormalize=False) linear, as SDF Displace defines
it.
"""
import json
import struct

import numpy as np

_COMPONENTS = {5126: np.float32, 5123: np.uint16, 5125: np.uint32, 5121: np.uint8}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def _quaternion_matrix(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def read_glb_mesh(path):
    data = open(path, "rb").read()
    json_len = struct.unpack("<I", data[12:16])[0]
    doc = json.loads(data[20:20 + json_len])
    binary = data[20 + json_len + 8:]

    def accessor(i):
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        dtype, width = _COMPONENTS[a["componentType"]], _WIDTH[a["type"]]
        out = np.frombuffer(binary, dtype=dtype, count=a["count"] * width, offset=start)
        return out.reshape(a["count"], width) if width > 1 else out

    node = next(n for n in doc["nodes"] if "mesh" in n)
    prim = doc["meshes"][node["mesh"]]["primitives"][0]
    attrs = prim["attributes"]
    rot = _quaternion_matrix(node.get("rotation", [0, 0, 0, 1]))
    move = np.array(node.get("translation", [0, 0, 0]))
    positions = accessor(attrs["POSITION"]).astype(np.float64) @ rot.T + move
    normals = accessor(attrs["NORMAL"]).astype(np.float64) @ rot.T
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    uvs = accessor(attrs["TEXCOORD_0"]).astype(np.float64)
    indices = accessor(prim["indices"]).astype(np.int64).reshape(-1, 3)
    return positions, normals, uvs, indices


def height_bilinear(height, uv):
    """height: (H, W) map; uv: (N, 2). Bilinear, REPEAT."""
    h, w = height.shape
    x = uv[:, 0] * w - 0.5
    y = uv[:, 1] * h - 0.5
    i, j = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    a, b = x - i, y - j
    t = lambda ii, jj: height[jj % h, ii % w]
    return ((1 - a) * (1 - b) * t(i, j) + a * (1 - b) * t(i + 1, j) + (1 - a) * b * t(i, j + 1) +
            a * b * t(i + 1, j + 1))


def displaced_reference_mesh(positions, normals, uvs, indices, height, midlevel, scale, n, renormalize=True):
    """Each triangle cut into n * n, its grid vertices displaced: (vertices (V, 3), triangles (T, 3))."""
    # Barycentric grid of one triangle and its sub-triangles.
    grid = [(i, j) for i in range(n + 1) for j in range(n + 1 - i)]
    where = {g: k for k, g in enumerate(grid)}
    w = np.array([[1 - (i + j) / n, i / n, j / n] for i, j in grid])
    sub = []
    for i in range(n):
        for j in range(n - i):
            sub.append((where[(i, j)], where[(i + 1, j)], where[(i, j + 1)]))
            if i + j < n - 1:
                sub.append((where[(i + 1, j)], where[(i + 1, j + 1)], where[(i, j + 1)]))
    sub = np.array(sub)
    P = np.einsum("gk,tkc->tgc", w, positions[indices])
    N = np.einsum("gk,tkc->tgc", w, normals[indices])
    if renormalize:
        N /= np.linalg.norm(N, axis=2, keepdims=True)
    UV = np.einsum("gk,tkc->tgc", w, uvs[indices])
    d = (height_bilinear(height, UV.reshape(-1, 2)).reshape(UV.shape[:2]) - midlevel) * scale
    V = (P + N * d[:, :, None]).reshape(-1, 3)
    T = (np.arange(len(indices))[:, None, None] * len(grid) + sub[None, :, :]).reshape(-1, 3)
    return V.astype(np.float32), T.astype(np.int32)


def wave_map(size=256):
    """A smooth map with features of a few texels and one sharp-edged plateau."""
    v, u = np.mgrid[0:size, 0:size] / size
    h = 0.5 + 0.3 * np.sin(2 * np.pi * 6 * u) * np.sin(2 * np.pi * 5 * v) + 0.12 * np.sin(2 * np.pi * 17 * (u + v))
    h[(u > 0.6) & (u < 0.7) & (v > 0.2) & (v < 0.3)] = 0.85
    return np.clip(h, 0.0, 1.0).astype(np.float32)
