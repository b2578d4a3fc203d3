"""The final render's build cache: an F12 or animation frame that changes neither the geometry
nor the displacement (another camera, frame, light, world, material colour or sample count)
reuses the packed scene and BVH of an earlier render (sdfdisplace.Renderer) and only updates
its shading (Renderer.update_shading).

The key is a hash of what the build reads: every exported mesh's positions, indices, UVs,
normals, material slots and flags, the height maps of its materials, the displacement and the
render settings' build fields. Entries are kept most recent first within a memory limit (the
scene's "Build Cache" setting, in MB: the built primitives and BVH as the render reports them);
0 keeps none. A render whose geometry the cache got wrong cannot happen silently:
update_shading compares the triangles again and refuses a scene whose triangles differ, which
rebuilds.
"""
import collections
import hashlib
import threading

import numpy as np

# Settings the build reads (Renderer.render refuses a change of them).
BUILD_FIELDS = ("mode", "de", "strategy", "smooth_shading", "max_edge", "compact_shell", "lazy_build", "device",
                "texture_mode")

_MESH_ARRAYS = ("positions", "indices", "uvs", "normals", "material_ids", "instances")
_MESH_FIELDS = ("name", "materials", "displaced", "visibility")


def _feed_array(h, a):
    if a is None:
        h.update(b"none")
        return
    a = np.ascontiguousarray(a, dtype=np.float64) if isinstance(a, list) else np.ascontiguousarray(a)
    h.update(repr((a.dtype.str, a.shape)).encode())
    h.update(memoryview(a).cast("B"))


def build_key(desc, displacement_kwargs, settings):
    """The hash of everything the build of `desc` reads (a hex string)."""
    h = hashlib.blake2b(digest_size=20)
    for mesh in desc["meshes"]:
        for name in _MESH_ARRAYS:
            _feed_array(h, mesh.get(name))
        h.update(repr([mesh.get(name) for name in _MESH_FIELDS]).encode())
    # Height maps displace: they are geometry. Other material fields are shading.
    for key in sorted(desc["materials"]):
        height = desc["materials"][key].get("height")
        if height is not None:
            h.update(repr((key, float(height["midlevel"]), float(height["scale"]))).encode())
            _feed_array(h, height["pixels"])
    h.update(repr(sorted(displacement_kwargs.items())).encode())
    h.update(repr([str(getattr(settings, f)) for f in BUILD_FIELDS]).encode())
    return h.hexdigest()


def built_bytes(stats):
    """What a built scene holds, from a render's stats: primitives (with pieces and prisms) and BVH."""
    return int(stats.get("primitive_bytes", 0)) + int(stats.get("bvh_bytes", 0))


class BuildCache:
    """Renderers by build key, most recent first, within a byte limit."""

    def __init__(self):
        self._entries = collections.OrderedDict()  # key -> (renderer, bytes)
        self._lock = threading.Lock()

    def take(self, key):
        """The Renderer built for `key`, removed from the cache while in use; or None."""
        with self._lock:
            entry = self._entries.pop(key, None)
        return entry[0] if entry else None

    def put(self, key, renderer, nbytes, limit_bytes):
        """Keeps `renderer` (most recent), then drops the oldest entries over `limit_bytes`. One
        larger than the limit alone is not kept."""
        with self._lock:
            self._entries.pop(key, None)
            if nbytes <= limit_bytes:
                self._entries[key] = (renderer, nbytes)
                self._entries.move_to_end(key, last=False)
            self._trim(limit_bytes)

    def trim(self, limit_bytes):
        with self._lock:
            self._trim(limit_bytes)

    def _trim(self, limit_bytes):
        total = sum(n for _, n in self._entries.values())
        while self._entries and total > limit_bytes:
            _, (_, n) = self._entries.popitem(last=True)
            total -= n

    def clear(self):
        with self._lock:
            self._entries.clear()

    def __len__(self):
        return len(self._entries)

    def held_bytes(self):
        with self._lock:
            return sum(n for _, n in self._entries.values())


CACHE = BuildCache()
