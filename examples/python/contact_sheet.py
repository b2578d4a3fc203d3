"""Sweep the displacement scale and frequency on a real model and write one labelled
contact-sheet PNG.

    PYTHONPATH=build/python python3 examples/python/contact_sheet.py \
        --model ../shared/data/models/suzanne.glb --out sheet.png

Scale and frequency are given relative to the model's bounding-box diagonal, because the test
models differ in size by almost 100x: scale 0.01 is 1% of the diagonal, frequency 40 means 40
radians per diagonal (sinxyz) or 40 noise cells per diagonal (the noise operators). Each tile is
labelled with the absolute values used.
"""
import argparse
import pathlib
import sys
import time

import numpy as np

import sdfdisplace as sd

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_MODEL = REPO.parent / "shared" / "data" / "models" / "suzanne.glb"

# A 3x5 pixel font, enough for the labels ('S=0.012 F=34'): each glyph is 5 rows of 3 bits.
FONT = {
    "0": "111101101101111", "1": "010110010010111", "2": "111001111100111", "3": "111001111001111",
    "4": "101101111001001", "5": "111100111001111", "6": "111100111101111", "7": "111001010010010",
    "8": "111101111101111", "9": "111101111001111", ".": "000000000000010", "=": "000111000111000",
    "-": "000000111000000", " ": "000000000000000", "S": "111100111001111", "F": "111100110100100",
    "R": "110101110101101", "E": "111100110100111", "Q": "111101101111001", "C": "111100100100111",
    "A": "010101111101101", "L": "100100100100111", "H": "101101111101101", "O": "111101101101111",
    "P": "111101111100100", "N": "101111111111101", "I": "111010010010111", "D": "110101101101110",
    "B": "110101110101110", "G": "111100101101111", "M": "101111111101101", "X": "101101010101101",
}


def draw_text(image, text, x, y, pixel=2, value=1.0):
    """Draws text into an (H, W, 4) float image, top-left at (x, y), each font pixel pixel x pixel."""
    for ch in text.upper():
        glyph = FONT.get(ch, FONT[" "])
        for row in range(5):
            for col in range(3):
                if glyph[row * 3 + col] == "1":
                    y0, x0 = y + row * pixel, x + col * pixel
                    image[y0:y0 + pixel, x0:x0 + pixel, :3] = value
        x += 4 * pixel


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default=str(DEFAULT_MODEL), help="glTF model (default: suzanne.glb)")
    ap.add_argument("--out", default="contact_sheet.png", help="output PNG")
    ap.add_argument("--op", default="sinxyz", choices=sd.Displacement.ops, help="displacement operator")
    ap.add_argument("--scales", default="0.002,0.005,0.01,0.02", help="scales, relative to the diagonal")
    ap.add_argument("--freqs", default="20,40,80,160", help="frequencies, per diagonal")
    ap.add_argument("--tile", default="192x144", help="tile size WxH")
    ap.add_argument("--spp", type=int, default=4, help="samples per pixel")
    args = ap.parse_args(argv)

    scales = [float(s) for s in args.scales.split(",")]
    freqs = [float(f) for f in args.freqs.split(",")]
    w, h = (int(v) for v in args.tile.lower().split("x"))
    scene = sd.Scene.load(args.model)
    lo, hi = (np.array(v) for v in scene.bounds())
    diagonal = float(np.linalg.norm(hi - lo))
    # Closer than the automatic framing, from the same three-quarter direction, so the bumps show.
    center, fov = (lo + hi) / 2, 30.0
    view = np.array([np.sin(np.radians(30)) * np.cos(np.radians(20)), np.sin(np.radians(20)),
                     np.cos(np.radians(30)) * np.cos(np.radians(20))])
    distance = 0.5 * diagonal / np.tan(np.radians(fov / 2)) * 0.8
    scene.set_camera(sd.Camera(center + distance * view, center, fov_y_deg=fov))
    settings = sd.RenderSettings(width=w, height=h, spp=args.spp)

    label_h = 14
    sheet = np.zeros((len(scales) * (h + label_h), len(freqs) * w, 4), np.float32)
    sheet[..., 3] = 1.0
    start = time.perf_counter()
    for i, s in enumerate(scales):
        for j, f in enumerate(freqs):
            d = sd.Displacement(args.op, scale=s * diagonal, freq=f / diagonal)
            img = sd.render(scene, settings, d)
            y0, x0 = i * (h + label_h), j * w
            sheet[y0:y0 + h, x0:x0 + w] = img.color
            sheet[y0:y0 + h, x0:x0 + w, 3] = 1.0  # opaque sheet
            draw_text(sheet, f"S={d.scale:.3g} F={d.freq:.3g}", x0 + 4, y0 + h + 2)
            print(f"scale {d.scale:.4g} freq {d.freq:.4g}: {img.stats['seconds']:.2f} s, "
                  f"{img.stats['rays_per_second'] / 1e6:.2f} Mrays/s", file=sys.stderr)
    sd.Image.from_color(sheet).save(args.out)
    print(f"{args.out}: {len(scales)}x{len(freqs)} tiles of {w}x{h}, {args.op}, "
          f"{time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
