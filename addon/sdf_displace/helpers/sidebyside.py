"""The comparison picture: SDF Displace | Cycles | difference x4, labelled, without bpy."""
import numpy as np

from . import units

# A 5x7 bitmap font for the labels: one string of 7 rows of 5 bits per glyph.
_GLYPHS = {
    "A": "01110 10001 10001 11111 10001 10001 10001", "B": "11110 10001 10001 11110 10001 10001 11110",
    "C": "01110 10001 10000 10000 10000 10001 01110", "D": "11110 10001 10001 10001 10001 10001 11110",
    "E": "11111 10000 10000 11110 10000 10000 11111", "F": "11111 10000 10000 11110 10000 10000 10000",
    "G": "01110 10001 10000 10111 10001 10001 01111", "H": "10001 10001 10001 11111 10001 10001 10001",
    "I": "01110 00100 00100 00100 00100 00100 01110", "J": "00111 00010 00010 00010 00010 10010 01100",
    "K": "10001 10010 10100 11000 10100 10010 10001", "L": "10000 10000 10000 10000 10000 10000 11111",
    "M": "10001 11011 10101 10101 10001 10001 10001", "N": "10001 10001 11001 10101 10011 10001 10001",
    "O": "01110 10001 10001 10001 10001 10001 01110", "P": "11110 10001 10001 11110 10000 10000 10000",
    "Q": "01110 10001 10001 10001 10101 10010 01101", "R": "11110 10001 10001 11110 10100 10010 10001",
    "S": "01111 10000 10000 01110 00001 00001 11110", "T": "11111 00100 00100 00100 00100 00100 00100",
    "U": "10001 10001 10001 10001 10001 10001 01110", "V": "10001 10001 10001 10001 10001 01010 00100",
    "W": "10001 10001 10001 10101 10101 10101 01010", "X": "10001 10001 01010 00100 01010 10001 10001",
    "Y": "10001 10001 01010 00100 00100 00100 00100", "Z": "11111 00001 00010 00100 01000 10000 11111",
    "0": "01110 10001 10011 10101 11001 10001 01110", "1": "00100 01100 00100 00100 00100 00100 01110",
    "2": "01110 10001 00001 00010 00100 01000 11111", "3": "11110 00001 00001 01110 00001 00001 11110",
    "4": "00010 00110 01010 10010 11111 00010 00010", "5": "11111 10000 11110 00001 00001 10001 01110",
    "6": "00110 01000 10000 11110 10001 10001 01110", "7": "11111 00001 00010 00100 01000 01000 01000",
    "8": "01110 10001 10001 01110 10001 10001 01110", "9": "01110 10001 10001 01111 00001 00010 01100",
    " ": "00000 00000 00000 00000 00000 00000 00000", ".": "00000 00000 00000 00000 00000 01100 01100",
    "-": "00000 00000 00000 11111 00000 00000 00000", ":": "00000 01100 01100 00000 01100 01100 00000",
    "(": "00010 00100 01000 01000 01000 00100 00010", ")": "01000 00100 00010 00010 00010 00100 01000",
    "/": "00001 00010 00010 00100 01000 01000 10000", "%": "11001 11010 00010 00100 01000 01011 10011",
    "=": "00000 00000 11111 00000 11111 00000 00000", "?": "01110 10001 00001 00010 00100 00000 00100",
}


def text_mask(text, scale=1):
    """(7 * scale, 6 * len(text) * scale) boolean mask of `text` (upper-cased; unknown
    characters print as '?')."""
    cols = []
    for ch in text.upper():
        rows = _GLYPHS.get(ch, _GLYPHS["?"]).split()
        g = np.array([[c == "1" for c in r] for r in rows], dtype=bool)
        cols.append(np.pad(g, ((0, 0), (0, 1))))
    m = np.concatenate(cols, axis=1) if cols else np.zeros((7, 0), dtype=bool)
    return np.kron(m, np.ones((scale, scale), dtype=bool)).astype(bool)


def draw_label(img, text, x, y, scale=1, color=(255, 255, 255), background=(0, 0, 0)):
    """Draws `text` into the uint8 image `img` (H, W, 3) at top-left (x, y), on a box."""
    m = text_mask(text, scale)
    pad = scale
    h, w = m.shape
    y0, x0 = max(y - pad, 0), max(x - pad, 0)
    y1, x1 = min(y + h + pad, img.shape[0]), min(x + w + pad, img.shape[1])
    img[y0:y1, x0:x1] = background
    sub = m[: max(0, min(h, img.shape[0] - y)), : max(0, min(w, img.shape[1] - x))]
    region = img[y:y + sub.shape[0], x:x + sub.shape[1]]
    region[sub] = color
    return img


def to_display(rgb_linear):
    """Linear RGB -> uint8 sRGB ('Standard' view transform)."""
    return np.round(units.linear_to_srgb(rgb_linear[..., :3]) * 255.0).astype(np.uint8)


def difference(rgb_a, rgb_b, gain=4.0):
    """|a - b| * gain on linear RGB, as an image of the same shape (clipped later)."""
    return np.abs(np.asarray(rgb_a[..., :3], np.float32) - np.asarray(rgb_b[..., :3], np.float32)) * gain


def side_by_side(rgb_sdf, rgb_cycles, labels=("SDF DISPLACE", "CYCLES", "DIFFERENCE X4"), gap=4):
    """(H, 3W + 2 gap, 3) uint8: the two renders and |difference| x4, each labelled.

    Inputs are linear (H, W, 3|4), row 0 at the top.
    """
    h, w = rgb_sdf.shape[:2]
    panels = [to_display(rgb_sdf), to_display(rgb_cycles), to_display(difference(rgb_sdf, rgb_cycles))]
    out = np.full((h, 3 * w + 2 * gap, 3), 40, dtype=np.uint8)
    scale = max(1, min(h, w) // 160)
    for i, (panel, label) in enumerate(zip(panels, labels)):
        x = i * (w + gap)
        out[:, x:x + w] = panel
        draw_label(out[:, x:x + w], label, 3 * scale, 3 * scale, scale)
    return out
