"""No leak across 100 renders in one Python process: resident memory after 100
tiny renders (each building and freeing a scene, the Embree BVH and the image)
stays within a small bound of what it was after the first 10."""
import gc
import os

import numpy as np

import sdfdisplace as sd
from conftest import quad_arrays


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def one_render(i):
    scene = sd.Scene()
    positions, indices = quad_arrays()
    scene.add_mesh(positions, indices)
    settings = sd.RenderSettings(width=24, height=16, spp=1, bounces=1, seed=i)
    image = sd.render(scene, settings)
    assert np.isfinite(np.asarray(image.color)).all()
    return image


def test_rss_bounded_across_100_renders():
    for i in range(10):  # warm-up: thread pools, allocator arenas, caches
        one_render(i)
    gc.collect()
    before = rss_bytes()
    for i in range(100):
        one_render(i)
    gc.collect()
    growth = rss_bytes() - before
    # A leak of even the image alone (24x16 layers, ~6 KiB) or the BVH per
    # render would add well over 1 MiB over 100 renders; allow 8 MiB of noise.
    assert growth < 8 * 2**20, f"RSS grew by {growth / 2**20:.1f} MiB over 100 renders"
