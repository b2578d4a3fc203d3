"""Height maps for surface-space displacement, without bpy: pixels to heights, cache keys.

A height map is a (H, W) float32 array, row 0 at the TOP (the renderer's glTF / OIIO
convention; Blender's pixel buffers are bottom row first). The renderer moves the base surface
along its normal by d = (height - midlevel) * scale, as Cycles' Displacement node does.
"""
import hashlib

import numpy as np

# Cycles turns a colour into a float (Image Texture Color -> Displacement Height) with the
# scene's luminance weights: Rec. 709 for Blender's default OpenColorIO configuration.
LUMINANCE = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)

# Colour spaces whose values Blender uses as they are stored (no transfer function).
RAW_SPACES = {"Non-Color", "Raw", "Linear", "Linear Rec.709", "Linear CIE-XYZ E", "Linear CIE-XYZ D65",
              "Generic Data", "Scene Linear"}


def srgb_to_linear(x):
    """The sRGB transfer function's inverse (IEC 61966-2-1), as OpenColorIO applies it."""
    x = np.asarray(x, dtype=np.float32)
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).astype(np.float32)


def decode(pixels, is_float, colorspace):
    """(values as Blender's shaders read them, warning or None). Float images are already
    scene linear in Blender's buffer; byte images are stored encoded and decoded when read."""
    if is_float or colorspace in RAW_SPACES:
        return pixels, None
    if colorspace == "sRGB":
        return srgb_to_linear(pixels), None
    return pixels, "colour space '%s' is not decoded (sRGB and Non-Color are): its values are used as stored" \
        % colorspace


def height_from_pixels(pixels, output="Color"):
    """(H, W) heights, top row first, from (H, W, C) pixels bottom row first (Blender's
    image.pixels reshaped), already decoded. output: the Image Texture socket feeding the
    Height ("Color": luminance of RGB, as Cycles converts a colour to a float; "Alpha")."""
    px = np.asarray(pixels, dtype=np.float32)
    if px.ndim == 2:
        px = px[..., None]
    c = px.shape[-1]
    if output == "Alpha":
        h = px[..., 3] if c == 4 else (px[..., 1] if c == 2 else np.ones(px.shape[:2], np.float32))
    elif c >= 3 and not (np.array_equal(px[..., 0], px[..., 1]) and np.array_equal(px[..., 1], px[..., 2])):
        h = px[..., :3] @ LUMINANCE
    else:
        h = px[..., 0]  # grey images (R = G = B): the weights sum to 1 but not exactly so in floats
    return np.ascontiguousarray(h[::-1], dtype=np.float32)


def uniform_scale(matrix):
    """(s, is_uniform): the object's scale as one factor (cube root of |det|) and whether its
    three axes agree within 1e-4. An object-space displacement of d becomes s * d in the world."""
    m = np.asarray(matrix, dtype=np.float64)[:3, :3]
    axes = np.linalg.norm(m, axis=0)
    s = float(abs(np.linalg.det(m)) ** (1.0 / 3.0))
    return s, bool(np.all(np.abs(axes - s) <= 1e-4 * max(s, 1e-30)))


def array_digest(*arrays):
    """A hex digest of arrays' shapes, types and bytes (None entries count as such)."""
    h = hashlib.sha1()
    for a in arrays:
        if a is None:
            h.update(b"none;")
            continue
        a = np.ascontiguousarray(a)
        h.update(("%s%s;" % (a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def bake_key(tree_fingerprint, mesh_digest, resolution, margin, version, extra=""):
    """The cache key of one baked height map: what the baked values can depend on."""
    text = "\n".join([tree_fingerprint, mesh_digest, "%dx%d" % (resolution, resolution), "margin=%d" % margin,
                      version, extra])
    return hashlib.sha1(text.encode()).hexdigest()


def sample_bilinear(height, u, v):
    """The height at Blender UVs (u, v), bilinear between texel centres with repeat wrapping,
    as Cycles' Linear interpolation reads an image (tests compare maps through it)."""
    h, w = height.shape
    x = np.asarray(u, np.float64) * w - 0.5
    y = (1.0 - np.asarray(v, np.float64)) * h - 0.5  # rows go down from the top
    x0, y0 = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    fx, fy = x - x0, y - y0

    def at(yy, xx):
        return height[np.mod(yy, h), np.mod(xx, w)]

    return ((1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1))
            + fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1)))
