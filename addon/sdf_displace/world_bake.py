"""Worlds the renderer cannot read node by node (a Sky Texture, procedural textures) baked to
an equirectangular map by Cycles, once, and cached.

The World alone is written to a small .blend (bpy.data.libraries.write), and a background
Blender (world_bake_worker.py) renders it with Cycles through an equirectangular panoramic
camera turned as Blender's Environment Texture maps directions, so the image is read back as
one (export_world.BLENDER_TO_MAP). The cache key is a fingerprint of the world's node tree
(every node's settings and input values, the links, image files) with the Blender version and
the bake size; a changed world bakes again, an unchanged one costs a file read. Esc during a
bake kills the child within POLL_SECONDS.
"""
import hashlib
import os
import tempfile

import bpy

from . import compat, nodes
from .helpers import imageio

SIZE = (1024, 512)  # 0.35 degrees a pixel: the sun disc (0.545 degrees) spans a pixel or two
SAMPLES = 16
POLL_SECONDS = 0.05
TIMEOUT_SECONDS = 300.0


class BakeError(RuntimeError):
    pass


def fingerprint(world):
    """A text that changes whenever what the world renders can change."""
    parts = [bpy.app.version_string, str(SIZE), str(SAMPLES), world.name]
    return hashlib.sha1("\n".join(parts + nodes.tree_fingerprint_parts(compat.node_tree(world))).encode()).hexdigest()


def cache_dir():
    return os.path.join(tempfile.gettempdir(), "sdf_displace_world_cache")


def bake(world, should_stop=None):
    """(H, W, 3) float32 linear pixels, top row first, of the world as an equirectangular map."""
    path = os.path.join(cache_dir(), fingerprint(world) + ".exr")
    if not os.path.isfile(path):
        _bake_to(world, path, should_stop)
    exr = imageio.read_exr(path)
    import numpy as np

    return np.ascontiguousarray(np.stack([exr[c] for c in ("R", "G", "B")], axis=-1), dtype=np.float32)


def _bake_to(world, path, should_stop):
    os.makedirs(cache_dir(), exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="sdf_world_bake_") as tmp:
        library = os.path.join(tmp, "world.blend")
        bpy.data.libraries.write(library, {world}, fake_user=True)
        out = os.path.join(tmp, "world.exr")
        worker = os.path.join(os.path.dirname(os.path.abspath(__file__)), "world_bake_worker.py")
        cmd = compat.child_blender_command(None, worker, [library, world.name, out, str(SIZE[0]), str(SIZE[1]),
                                                          str(SAMPLES)])
        log_path = os.path.join(tmp, "bake.log")
        returncode = compat.run_child(cmd, log_path, should_stop, TIMEOUT_SECONDS, POLL_SECONDS)
        if returncode != 0 or not os.path.isfile(out):
            with open(log_path) as f:
                tail = f.read()[-1500:]
            raise BakeError("baking World '%s' with Cycles failed (exit code %d): %s" % (world.name, returncode,
                                                                                          tail))
        os.replace(out, path)
