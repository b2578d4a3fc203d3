"""Blender mesh corners -> the renderer's indexed vertices, without bpy.

Blender keeps UVs and custom (split) normals per face corner ("loop"); the
renderer keeps them per vertex. Vertices are split only where their corners
disagree (UV seams, sharp edges, flat faces), so smooth regions stay shared.
"""
import numpy as np


def _bits(a):
    a = np.ascontiguousarray(a, dtype=np.float32) + np.float32(0.0)  # -0.0 -> 0.0
    return a.view(np.uint32).reshape(a.shape[0], -1)


def split_corners(loop_vertex, loop_uv=None, loop_normal=None):
    """Unique (vertex, uv, normal) corners.

    loop_vertex (L,) int: the vertex of each corner; loop_uv (L, 2), loop_normal (L, 3).
    Returns (source_vertex (N,), first_loop (N,), loop_to_new (L,)): the new vertex i
    copies vertex source_vertex[i] and takes the UV and normal of corner first_loop[i];
    corner l becomes new vertex loop_to_new[l].

    Corners are sorted by one 64-bit key, the vertex above a 32-bit hash of the attribute
    bits (a sort of integers: a million triangles in a fraction of a second, where a unique
    over whole rows took 1.5 s), and neighbours in that order merge only when their attributes
    are equal bit for bit: a hash collision can leave a duplicate vertex, never a wrong one.
    """
    loop_vertex = np.asarray(loop_vertex, dtype=np.int64)
    n = loop_vertex.shape[0]
    if n == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    cols = [_bits(a) for a in (loop_uv, loop_normal) if a is not None]
    attrs = np.concatenate(cols, axis=1) if cols else np.zeros((n, 0), dtype=np.uint32)
    h = np.zeros(n, dtype=np.uint64)
    for col in attrs.T:  # FNV-1a style mixing, wrapping in 64 bits
        h = (h ^ col.astype(np.uint64)) * np.uint64(0x100000001B3)
    key = (loop_vertex.astype(np.uint64) << np.uint64(32)) | (h >> np.uint64(32))
    order = np.argsort(key, kind="stable")
    k, a = key[order], attrs[order]
    starts = np.ones(n, dtype=bool)
    starts[1:] = (k[1:] != k[:-1]) | np.any(a[1:] != a[:-1], axis=1)
    first = order[starts]
    inverse = np.empty(n, dtype=np.int64)
    inverse[order] = np.cumsum(starts) - 1
    return loop_vertex[first], first, inverse


def build_vertices(co, loop_vertex, tri_loops, loop_uv=None, loop_normal=None):
    """Indexed arrays from Blender's flat buffers.

    co (V, 3) vertex positions; loop_vertex (L,); tri_loops (T, 3) the corners of each loop
    triangle; loop_uv (L, 2) in Blender's convention (v = 0 at the bottom); loop_normal (L, 3).
    Returns dict positions (N, 3) float32, indices (T, 3) int32, uvs (N, 2) float32 in glTF's
    convention (v = 0 at the top) or None, normals (N, 3) float32 or None.
    """
    co = np.asarray(co, dtype=np.float32).reshape(-1, 3)
    tri_loops = np.asarray(tri_loops, dtype=np.int64).reshape(-1, 3)
    source, first, loop_to_new = split_corners(loop_vertex, loop_uv, loop_normal)
    out = {
        "positions": np.ascontiguousarray(co[source]),
        "indices": np.ascontiguousarray(loop_to_new[tri_loops].astype(np.int32)),
        "uvs": None,
        "normals": None,
    }
    if loop_uv is not None:
        uv = np.asarray(loop_uv, dtype=np.float32).reshape(-1, 2)[first]
        out["uvs"] = np.ascontiguousarray(np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=1), dtype=np.float32)
    if loop_normal is not None:
        out["normals"] = np.ascontiguousarray(np.asarray(loop_normal, dtype=np.float32).reshape(-1, 3)[first])
    return out


def transform_points(m, p):
    """(N, 3) points through the 4x4 affine matrix m (column vectors)."""
    m = np.asarray(m, dtype=np.float64)
    return (np.asarray(p, dtype=np.float64) @ m[:3, :3].T + m[:3, 3]).astype(np.float32)


def transform_normals(m, n):
    """(N, 3) normals through the inverse transpose of m's linear part, renormalised."""
    m = np.asarray(m, dtype=np.float64)
    inv_t = np.linalg.inv(m[:3, :3]).T
    out = np.asarray(n, dtype=np.float64) @ inv_t.T
    out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-30)
    return out.astype(np.float32)
