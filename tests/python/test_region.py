"""Region renders: RenderSettings.region (crop-window fractions, pbrt's rule) and pixel_region,
the Image's data window, exact equality with slices of the full render, bad regions, and the
CLI's --region tiles assembled back into the full frame."""
import math
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import sdfdisplace as sd

W, H = 53, 37  # odd sizes: the 16-pixel tiles do not divide them
DISP = sd.Displacement("fbm", scale=0.05, freq=4)


def settings(**kw):
    return sd.RenderSettings(width=W, height=H, spp=2, bounces=2, **kw)


LAYERS = ("color", "depth", "normal", "albedo", "prim_id")


def assert_slice(full, part, x0, y0, x1, y1):
    assert part.data_window == (x0, y0, x1, y1)
    assert (part.x_offset, part.y_offset) == (x0, y0)
    assert part.full_size == (full.width, full.height) == (part.full_width, part.full_height)
    assert (part.width, part.height) == (x1 - x0, y1 - y0)
    for name in LAYERS:
        a, b = getattr(full, name)[y0:y1, x0:x1], getattr(part, name)
        # Bit patterns, so inf and -0.0 compare exactly too.
        assert a.shape == b.shape and a.tobytes() == b.tobytes(), name


def pbrt_pixels(frac, n):
    """The covered range [ceil(n * f0), ceil(n * f1)) by pbrt's rule, computed independently."""
    return math.ceil(n * frac[0]), math.ceil(n * frac[1])


def test_region_renders_equal_slices_of_the_full_render(quad_scene):
    full = sd.render(quad_scene, settings(), DISP)
    assert full.data_window == (0, 0, W, H) and full.full_size == (W, H)
    for region in [(0.25, 0.75, 0.0, 0.5), (0.0, 0.3, 0.6, 1.0), (0.5, 1.0, 0.5, 1.0)]:
        part = sd.render(quad_scene, settings(region=region), DISP)
        x0, x1 = pbrt_pixels(region[:2], W)
        y0, y1 = pbrt_pixels(region[2:], H)
        assert_slice(full, part, x0, y0, x1, y1)
    for px in [(3, 5, 40, 20), (52, 36, 53, 37), (0, 0, W, H)]:
        s = settings()
        s.pixel_region = px
        assert_slice(full, sd.render(quad_scene, s, DISP), *px)


def test_setting_one_form_clears_the_other():
    s = settings(region=(0.0, 0.5, 0.0, 0.5))
    assert s.region == (0.0, 0.5, 0.0, 0.5) and s.pixel_region is None
    s.pixel_region = (1, 2, 3, 4)
    assert s.pixel_region == (1, 2, 3, 4) and s.region is None
    s.region = (0.1, 0.2, 0.3, 0.4)
    assert s.pixel_region is None
    s.region = None
    assert s.region is None and s.pixel_region is None
    assert "region=" in repr(s)


@pytest.mark.parametrize(
    "kw, error, words",
    [
        ({"region": (0.0, 1.2, 0.0, 1.0)}, ValueError, "x1 = 1.2"),
        ({"region": (-0.5, 1.0, 0.0, 1.0)}, ValueError, "x0 = -0.5"),
        ({"region": (0.0, 1.0, float("nan"), 1.0)}, ValueError, "y0 = nan"),
        ({"region": (0.5, 0.5, 0.0, 1.0)}, ValueError, "x0 must be less than x1"),
        ({"region": (0.0, 1.0, 0.9, 0.1)}, ValueError, "y0 must be less than y1"),
        ({"region": (0.0, 1.0, 0.0)}, ValueError, "expected 4 values"),
        ({"region": "0,1,0,1"}, TypeError, "region"),
        ({"region": (0.0, 1.0, "a", 1.0)}, TypeError, "numbers"),
        ({"region": (0.10, 0.11, 0.0, 1.0)}, ValueError, "covers no pixel"),
        ({"pixel_region": (0, 0, W + 1, 5)}, ValueError, "x1 <= width"),
        ({"pixel_region": (4, 0, 4, 5)}, ValueError, "x0 < x1"),
        ({"pixel_region": (0, 0, 1.5, 5)}, TypeError, "integers"),
        ({"pixel_region": (0, -1, 3, 5)}, ValueError, "pixel_region"),
        ({"pixel_region": (0, 0, 3)}, ValueError, "4 integers"),
        ({"region": (0, 1, 0, 1), "pixel_region": (0, 0, 1, 1)}, ValueError, "not both"),
    ],
)
def test_bad_regions(kw, error, words):
    with pytest.raises(error, match=words.replace("(", r"\(")):
        settings(**kw)


def test_pixel_region_outside_a_smaller_image_fails_at_render(quad_scene):
    s = settings(pixel_region=(0, 0, 40, 30))
    s.width = 20
    with pytest.raises(ValueError, match="pixel_region"):
        sd.render(quad_scene, s, DISP)


def cli_path():
    env = os.environ.get("SDF_CLI")
    if env:
        return pathlib.Path(env)
    # The module is imported from <build>/python; the program is <build>/sdfdisplace.
    return pathlib.Path(sd.__file__).resolve().parent.parent.parent / "sdfdisplace"


def test_cli_tiles_assemble_to_the_full_render(tmp_path):
    cli = cli_path()
    idiff = shutil.which("idiff")
    if not cli.is_file():
        pytest.skip(f"sdfdisplace program not found at {cli}")
    if idiff is None:
        pytest.skip("idiff (OpenImageIO tools) not found")
    common = ["--size", "45x33", "--spp", "2", "--displace", "fbm", "--scale", "0.02", "--freq", "6"]
    subprocess.run([str(cli), "render", *common, "-o", str(tmp_path / "full.exr")], check=True, capture_output=True)
    tiles = []
    for region in ["0,0.4,0,0.55", "0.4,1,0,0.55", "0,0.4,0.55,1", "0.4,1,0.55,1"]:
        tiles.append(str(tmp_path / f"tile{len(tiles)}.exr"))
        subprocess.run([str(cli), "render", *common, "--region", region, "-o", tiles[-1]], check=True,
                       capture_output=True)
    subprocess.run([str(cli), "assemble", *tiles, "--out", str(tmp_path / "asm.exr")], check=True,
                   capture_output=True)
    # Exact: no difference allowed in any channel.
    r = subprocess.run([idiff, "-fail", "0", "-warn", "0", str(tmp_path / "full.exr"), str(tmp_path / "asm.exr")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    # A tile missing: the pixels differ (the check can fail).
    subprocess.run([str(cli), "assemble", *tiles[:3], "--out", str(tmp_path / "part.exr")], check=True,
                   capture_output=True)
    r = subprocess.run([idiff, "-fail", "0", "-warn", "0", str(tmp_path / "full.exr"), str(tmp_path / "part.exr")],
                       capture_output=True, text=True)
    assert r.returncode != 0
    # Bad --region values exit 2 with the option named.
    r = subprocess.run([str(cli), "render", "--region", "0,2,0,1", "-o", str(tmp_path / "x.exr")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--region" in r.stderr and "x1 = 2" in r.stderr
