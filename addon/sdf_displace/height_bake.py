"""Procedural displacement heights baked to height maps by Cycles, once, and cached.

A material whose Displacement node's Height comes from anything but a plain Image Texture (a
Noise Texture, Math nodes, a Mapping into an image, a node group) is baked per mesh: the object
(with its mesh, modifiers and materials) is written to a small .blend, and a background Blender
(height_bake_worker.py) replaces each such material's surface by an Emission shader of the
Height expression (through a Math node, so a colour becomes a float as the Height socket makes
it) and bakes it with Cycles' Emit bake into a float image, one sample at each texel centre.
That is Cycles' own evaluation of the same nodes at the same base-surface points (UV, position,
normal, generated coordinates) that its true displacement reads, which is why it is preferred
to evaluating the nodes ourselves.

The cache key (helpers/heightmap.bake_key) covers the nodes that feed the Height (every node,
value, link, image file and node group; not the Midlevel or Scale, which the map does not hold), the mesh SDF Displace exports (positions in object space,
triangles, UVs, material indices), the resolution, the margin and the Blender version; and the
object's world matrix when the tree reads world-space data (Geometry, Object Info, ...). Files
are .npy in cache_dir(); an unchanged scene costs a file read per map.
"""
import os
import tempfile

import bpy
import numpy as np

from . import compat, nodes
from .helpers import heightmap

BAKE_FORMAT = 2  # bumped when the worker's output changes, so older cached maps are not read
MARGIN = 16  # texels the bake extends past UV islands, so bilinear reads at seams stay inside
POLL_SECONDS = 0.05
TIMEOUT_SECONDS = 600.0
# Node types whose output depends on where the object is, not only on its mesh.
_WORLD_DEPENDENT = {"NEW_GEOMETRY", "OBJECT_INFO", "CAMERA", "LIGHT_PATH", "TEX_COORD", "PARTICLE_INFO"}
# How many bakes ran in this Blender session (the tests check that a second render reads the cache).
bake_count = 0


class BakeError(RuntimeError):
    pass


def cache_dir():
    return os.environ.get("SDF_DISPLACE_HEIGHT_CACHE") or os.path.join(tempfile.gettempdir(),
                                                                        "sdf_displace_height_cache")


def _trees(tree, seen):
    if tree is None or tree.name_full in seen:
        return
    seen.add(tree.name_full)
    yield tree
    for node in tree.nodes:
        if getattr(node, "node_tree", None) is not None:
            yield from _trees(node.node_tree, seen)


def _reads_world(tree, names):
    """Whether the nodes `names` of `tree` (with the node groups among them) read world-space data."""
    seen = set()
    for node in tree.nodes:
        if node.name not in names:
            continue
        if node.type in _WORLD_DEPENDENT:
            return True
        if any(n.type in _WORLD_DEPENDENT for t in _trees(getattr(node, "node_tree", None), seen) for n in t.nodes):
            return True
    return False


def cache_key(mat, ob, mesh_digest, resolution, uv_name):
    """Only the nodes feeding the Height count: a new Midlevel or Scale reuses the map."""
    tree = compat.node_tree(mat)
    disp = nodes.linked_node(nodes.active_output(tree, "OUTPUT_MATERIAL").inputs["Displacement"])
    height = disp.inputs["Height"]
    upstream = nodes.upstream_nodes(height)
    extra = "uv=%s;format=%d" % (uv_name, BAKE_FORMAT)
    if _reads_world(tree, upstream):
        extra += ";matrix=%r" % (np.round(np.array(ob.matrix_world), 7).tolist(),)
    parts = nodes.tree_fingerprint_parts(tree, only=upstream)
    return heightmap.bake_key("\n".join(parts), mesh_digest, resolution, MARGIN, bpy.app.version_string, extra)


def _render_uv_name(ob):
    layers = getattr(ob.data, "uv_layers", None)
    if not layers:
        return ""
    layer = next((l for l in layers if l.active_render), layers.active)
    return layer.name if layer is not None else ""


def bake(ob, materials, mesh_digest, resolution, should_stop=None):
    """{material name: (H, W) float32 height map, top row first} of the object's `materials`
    (bpy Materials whose displacement is baked), from the cache or baked together in one child."""
    ob = ob.original
    uv_name = _render_uv_name(ob)
    keys = {m.name: cache_key(m, ob, mesh_digest, resolution, uv_name) for m in materials}
    paths = {name: os.path.join(cache_dir(), key + ".npy") for name, key in keys.items()}
    missing = [name for name, path in paths.items() if not os.path.isfile(path)]
    if missing:
        _bake_to(ob, missing, {n: paths[n] for n in missing}, resolution, uv_name, should_stop)
    return {name: np.ascontiguousarray(np.load(path)[::-1], dtype=np.float32) for name, path in paths.items()}


def _bake_to(ob, names, paths, resolution, uv_name, should_stop):
    global bake_count
    if ob.type != "MESH":
        raise BakeError("object '%s' is a %s: baking the displacement of material '%s' needs a mesh object "
                        "(convert it to a mesh)" % (ob.name, ob.type.lower(), names[0]))
    bake_count += 1
    os.makedirs(cache_dir(), exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="sdf_height_bake_") as tmp:
        library = os.path.join(tmp, "object.blend")
        # Absolute paths: relative ones would point next to the temporary file.
        bpy.data.libraries.write(library, {ob}, path_remap="ABSOLUTE", fake_user=True)
        worker = os.path.join(os.path.dirname(os.path.abspath(__file__)), "height_bake_worker.py")
        args = [library, ob.name, tmp, str(int(resolution)), str(MARGIN), uv_name] + list(names)
        cmd = compat.child_blender_command(None, worker, args)
        log_path = os.path.join(tmp, "bake.log")
        returncode = compat.run_child(cmd, log_path, should_stop, TIMEOUT_SECONDS, POLL_SECONDS)
        outs = [os.path.join(tmp, "%d.npy" % i) for i in range(len(names))]
        if returncode != 0 or not all(os.path.isfile(p) for p in outs):
            with open(log_path) as f:
                tail = f.read()[-1500:]
            raise BakeError("baking the displacement of material '%s' on object '%s' with Cycles failed (exit "
                            "code %d): %s" % ("', '".join(names), ob.name, returncode, tail))
        for name, out in zip(names, outs):
            os.replace(out, paths[name])
