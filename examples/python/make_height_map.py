"""Writes a smooth, tileable height map for surface-space displacement tests (float EXR, R=G=B).

    python3 examples/python/make_height_map.py --out height.exr [--size 1024] [--waves 8]

height(u, v) = 0.5 + 0.25 (sin(2 pi n u) + cos(2 pi n v)) * (0.75 + 0.25 sin(2 pi u)), in [0, 1],
periodic in u and v (so repeat wrapping has no seam), with n = waves. Row 0 is the top (v = 1),
as in every image file. No third-party module: the add-on's own EXR writer.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "addon"))
from sdf_displace.helpers import imageio  # noqa: E402


def height(u, v, waves):
    return 0.5 + 0.25 * (np.sin(2 * np.pi * waves * u) + np.cos(2 * np.pi * waves * v)) * \
        (0.75 + 0.25 * np.sin(2 * np.pi * u))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True)
    p.add_argument("--size", type=int, default=1024)
    p.add_argument("--waves", type=float, default=8.0)
    a = p.parse_args()
    c = (np.arange(a.size) + 0.5) / a.size
    h = height(c[None, :], (1.0 - c)[:, None], a.waves).astype(np.float32)
    imageio.write_exr(a.out, {"R": h, "G": h, "B": h})
    print("make_height_map.py: wrote %s (%dx%d, %.3f..%.3f)" % (a.out, a.size, a.size, h.min(), h.max()))


main()
