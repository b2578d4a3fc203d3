"""Camera projections and lens, film settings, primary passes, ray visibility and
the environment's pixels and rotation, through the Python API."""
import math

import numpy as np
import pytest

import sdfdisplace as sd

from conftest import quad_arrays

BLENDER_TO_MAP = np.array([[0, -1, 0], [0, 0, 1], [-1, 0, 0]], dtype=np.float64)


# --- Camera -------------------------------------------------------------------


def test_camera_projection_and_lens_values():
    c = sd.Camera((0, 0, 5), (0, 0, 0), projection="orthographic", ortho_scale=4.5, aperture_radius=0.05,
                  focus_distance=5, aperture_blades=6, aperture_rotation=0.3, aperture_ratio=2)
    assert c.projection == "orthographic" and c.ortho_scale == 4.5 and c.aperture_radius == 0.05
    assert c.focus_distance == 5 and c.aperture_blades == 6 and c.aperture_rotation == 0.3
    assert c.aperture_ratio == 2
    d = sd.Camera((0, 0, 5), (0, 0, 0))
    assert d.projection == "perspective" and d.aperture_radius == 0 and d.aperture_blades == 0
    m = sd.Camera.from_matrix(np.eye(4), projection="equirectangular", aperture_radius=0.1)
    assert m.projection == "equirectangular" and m.aperture_radius == pytest.approx(0.1)


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(projection="fisheye"), "projection: unknown projection 'fisheye'"),
        (dict(projection="orthographic", ortho_scale=0.0), r"ortho_scale = 0.0 is out of range"),
        (dict(ortho_scale=-1.0), r"ortho_scale = -1.0 is out of range"),
        (dict(aperture_radius=-0.1), r"aperture_radius = -0.1 is out of range"),
        (dict(focus_distance=0.0), r"focus_distance = 0.0 is out of range"),
        (dict(aperture_blades=2), r"aperture_blades = 2 is out of range"),
        (dict(aperture_ratio=0.0), r"aperture_ratio = 0 is out of range"),
    ],
)
def test_camera_degenerate_values_name_the_field(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        sd.Camera((0, 0, 5), (0, 0, 0), **kwargs)
    with pytest.raises(ValueError, match=pattern):
        sd.Camera.from_matrix(np.eye(4), **kwargs)


def _plane_scene(camera):
    scene = sd.Scene()
    scene.add_mesh(*quad_arrays(size=40.0), material=sd.Material(emission=(1, 1, 1), base_color=(0, 0, 0)),
                   displaced=False)
    scene.set_environment(color=(0, 0, 0))
    scene.set_camera(camera)
    return scene


def test_orthographic_depth_is_flat_and_spans_ortho_scale():
    # Looking straight at a plane: every orthographic ray has the same length; the position
    # pass spans ortho_scale across the image (pixel centres: (W - 1) / W of it).
    cam = sd.Camera((0, 0, 3), (0, 0, 0), projection="orthographic", ortho_scale=4.0)
    settings = sd.RenderSettings(width=40, height=20, spp=1, bounces=0, mode="triangles")
    img = sd.render(_plane_scene(cam), settings)
    assert np.allclose(img.depth, 3.0, atol=1e-5)
    x = img.position[..., 0]
    assert x.max() - x.min() == pytest.approx(4.0 * 39 / 40, abs=4.0 / 40)  # jittered within a pixel
    assert img.position[..., 1].max() - img.position[..., 1].min() == pytest.approx(2.0 * 19 / 20, abs=2.0 / 20)


# --- film ---------------------------------------------------------------------


def test_film_settings_values_and_errors():
    s = sd.RenderSettings(filter="gaussian", filter_width=1.5, exposure=-1, mist_start=1, mist_depth=2,
                          mist_falloff="inverse_quadratic")
    assert (s.filter, s.filter_width, s.exposure) == ("gaussian", 1.5, -1.0)
    assert (s.mist_start, s.mist_depth, s.mist_falloff) == (1.0, 2.0, "inverse_quadratic")
    d = sd.RenderSettings()
    assert (d.filter, d.filter_width, d.exposure, d.mist_start, d.mist_depth, d.mist_falloff) == (
        "box", 1.0, 0.0, 5.0, 25.0, "quadratic")
    with pytest.raises(ValueError, match="filter: unknown pixel filter 'lanczos'"):
        sd.RenderSettings(filter="lanczos")
    with pytest.raises(ValueError, match=r"filter_width = 0 is out of range \[0.01, 16\]"):
        sd.RenderSettings(filter_width=0)
    with pytest.raises(ValueError, match="mist_falloff"):
        sd.RenderSettings(mist_falloff="cubic")
    with pytest.raises(ValueError, match="mist_depth"):
        d.mist_depth = 0.0
    with pytest.raises(ValueError, match="exposure"):
        d.exposure = 100.0
    assert d.mist_depth == 25.0 and d.exposure == 0.0  # a rejected value leaves the settings as they were


def test_exposure_doubles_radiance_exactly(quad_scene, tiny):
    base = sd.render(quad_scene, tiny)
    tiny.exposure = 1.0
    double = sd.render(quad_scene, tiny)
    assert np.array_equal(double.color[..., :3], 2.0 * base.color[..., :3])
    assert base.color[..., 0].max() > 0.1


def test_explicit_box_width_one_is_the_default_image(quad_scene, tiny):
    tiny.spp = 4
    base = sd.render(quad_scene, tiny)
    tiny.filter, tiny.filter_width = "box", 1.0
    assert np.array_equal(sd.render(quad_scene, tiny).color, base.color)
    tiny.filter = "gaussian"
    assert not np.array_equal(sd.render(quad_scene, tiny).color, base.color)


# --- passes -------------------------------------------------------------------


def test_index_passes_and_mist():
    scene = sd.Scene()
    p, i = quad_arrays(size=2.0)
    scene.add_mesh(p, i, material=sd.Material(pass_index=4), pass_index=9, displaced=False)
    scene.set_environment(color=(0.2, 0.2, 0.2))
    scene.set_camera(sd.Camera((0, 0, 6), (0, 0, 0), fov_y_deg=40))
    settings = sd.RenderSettings(width=32, height=32, spp=2, bounces=1, mist_start=2, mist_depth=8,
                                 mist_falloff="linear")
    img = sd.render(scene, settings)
    hit = img.prim_id >= 0
    assert hit.sum() > 50 and (~hit).sum() > 50
    assert np.all(img.object_index[hit] == 9) and np.all(img.material_index[hit] == 4)
    assert np.all(img.object_index[~hit] == 0) and np.all(img.material_index[~hit] == 0)
    assert np.all(img.mist[:4] == 1.0)  # rows that see only the background (edge pixels average)
    # Mist from the camera distance of the hit point (the position pass), linear falloff.
    dist = np.linalg.norm(img.position - np.array([0, 0, 6], np.float32), axis=2)
    inside = hit & (np.abs(img.position[..., 0]) < 0.9) & (np.abs(img.position[..., 1]) < 0.9)
    assert np.allclose(img.mist[inside], np.clip((dist[inside] - 2) / 8, 0, 1), atol=2e-3)
    assert np.allclose(img.shading_normal[inside], [0, 0, 1], atol=1e-5)
    assert img.emission.shape == (32, 32, 3) and np.all(img.emission == 0)


def test_pass_index_errors():
    with pytest.raises(ValueError, match="pass_index"):
        sd.Material(pass_index=-1)
    scene = sd.Scene()
    with pytest.raises(ValueError, match="pass_index"):
        scene.add_mesh(*quad_arrays(), pass_index=-3)
    assert scene.mesh_count == 0


def test_hidden_from_camera_and_holdout():
    def scene_with(**blocker):
        scene = sd.Scene()
        scene.add_mesh(*quad_arrays(size=20.0), displaced=False)  # floor at z = 0
        scene.add_mesh(*quad_arrays(size=1.0, z=1.0), displaced=False, **blocker)
        scene.add_light(sd.SunLight(direction=(0, 0, -1), intensity=2.0))
        scene.set_environment(color=(0, 0, 0))
        scene.set_camera(sd.Camera((0, 0, 4), (0, 0, 0), fov_y_deg=30))
        return scene

    settings = sd.RenderSettings(width=24, height=24, spp=1, bounces=1, transparent_background=True)
    hidden = sd.render(scene_with(visible_camera=False), settings)
    c = (12, 12)
    assert hidden.depth[c] == pytest.approx(4.0, rel=1e-3)  # through the blocker to the floor
    assert hidden.color[c][0] == 0.0  # in its shadow
    no_shadow = sd.render(scene_with(visible_camera=False, visible_shadow=False), settings)
    assert no_shadow.color[c][0] > 0.1
    hole = sd.render(scene_with(holdout=True), settings)
    assert hole.depth[c] == pytest.approx(3.0, rel=1e-3) and hole.color[c][3] == 0.0 and hole.color[c][0] == 0.0
    assert hole.color[0, 0][3] == 1.0


# --- environment ------------------------------------------------------------------


def blender_direction(u, v):
    """Blender's equirectangular: u = 0.5 - atan2(y, x) / 2 pi, v = 0.5 + elevation / pi."""
    azimuth = 2 * math.pi * (0.5 - u)
    elevation = math.pi * (v - 0.5)
    return np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                     math.sin(elevation)])


def lit_radiance(env_pixels, normal):
    """Mean radiance of a quad at the origin facing `normal` (Z-up world), seen along its normal."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    t = np.cross(n, [0.3, 0.5, 0.8])
    t /= np.linalg.norm(t)
    b = np.cross(n, t)
    corners = np.array([-t - b, t - b, t + b, -t + b], np.float32)
    scene = sd.Scene()
    scene.add_mesh(corners, np.array([[0, 1, 2], [0, 2, 3]], np.int32), material=sd.Material(roughness=1.0),
                   displaced=False)
    scene.set_environment(pixels=env_pixels, rotation=BLENDER_TO_MAP)
    scene.set_camera(sd.Camera(tuple(3 * n), (0, 0, 0), up=tuple(b), fov_y_deg=10))
    img = sd.render(scene, sd.RenderSettings(width=8, height=8, spp=64, bounces=1))
    return float(img.color[..., 0].mean())


def test_bright_texel_lights_from_the_direction_blenders_convention_predicts():
    h, w = 16, 32
    row, col = 3, 12  # top-first row 3: elevation ~51 deg; column 12: azimuth ~39 deg
    pixels = np.zeros((h, w, 3), np.float32)
    pixels[row, col] = 500.0
    d = blender_direction((col + 0.5) / w, 1.0 - (row + 0.5) / h)
    assert d[0] > 0.4 and d[1] > 0.3 and d[2] > 0.7
    toward = lit_radiance(pixels, d)
    assert toward > 0.05
    # Every axis with a positive component along d is lit; the opposite ones see nothing.
    for axis in range(3):
        e = np.eye(3)[axis]
        assert lit_radiance(pixels, e) > 0.02, f"+axis {axis} should be lit"
        assert lit_radiance(pixels, -e) == 0.0, f"-axis {axis} should be dark"
    # A half-turn (the map read at u + 0.5) would light from the mirrored azimuth.
    mirrored = d * np.array([-1, -1, 1])
    assert lit_radiance(pixels, mirrored) < 0.2 * toward


def test_equirectangular_camera_in_blenders_frame_sees_the_map():
    # Facing Blender's +X with Z up, an equirectangular render of the environment is the map
    # itself (same size: every pixel sees its own texel).
    h, w = 8, 16
    rng = np.random.default_rng(3)
    pixels = rng.uniform(0.1, 2.0, (h, w, 3)).astype(np.float32)
    scene = sd.Scene()
    p, i = quad_arrays(size=0.01, z=-50.0)
    scene.add_mesh(p, i, visible_camera=False, displaced=False)  # a scene needs a triangle
    scene.set_environment(pixels=pixels, rotation=BLENDER_TO_MAP)
    scene.set_camera(sd.Camera((0, 0, 0), (1, 0, 0), up=(0, 0, 1), projection="equirectangular"))
    img = sd.render(scene, sd.RenderSettings(width=w, height=h, spp=1, bounces=0))
    assert np.allclose(img.color[..., :3], pixels, rtol=1e-6)


def test_environment_argument_errors():
    scene = sd.Scene()
    with pytest.raises(ValueError, match="rotation: not orthonormal"):
        scene.set_environment(color=(1, 1, 1), rotation=np.eye(3) * 2)
    with pytest.raises(ValueError, match="rotation: determinant is -1"):
        scene.set_environment(color=(1, 1, 1), rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="rotation: expected a 3x3"):
        scene.set_environment(color=(1, 1, 1), rotation=np.eye(4))
    with pytest.raises(ValueError, match="pixels: expected"):
        scene.set_environment(pixels=np.zeros((4, 4), np.float32))
    with pytest.raises(ValueError, match="pixels: values must be finite"):
        scene.set_environment(pixels=np.full((2, 4, 3), np.nan, np.float32))
    with pytest.raises(ValueError, match="path or pixels"):
        scene.set_environment(path="x.exr", pixels=np.zeros((2, 4, 3), np.float32))


# --- command line ---------------------------------------------------------------


def _cli():
    import os
    import pathlib

    env = os.environ.get("SDF_CLI")
    cli = pathlib.Path(env) if env else pathlib.Path(sd.__file__).resolve().parent.parent.parent / "sdfdisplace"
    if not cli.is_file():
        pytest.skip(f"sdfdisplace program not found at {cli}")
    return str(cli)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--projection", "orthographic", "--ortho-scale", "-1"], "--ortho-scale = -1 is out of range"),
        (["--aperture", "-0.5"], "--aperture = -0.5 is out of range"),
        (["--focus-distance", "0"], "--focus-distance = 0 is out of range"),
        (["--projection", "fisheye"], "--projection: unknown projection 'fisheye'"),
        (["--filter", "lanczos"], "--filter: unknown pixel filter 'lanczos'"),
        (["--mist-falloff", "cubic"], "--mist-falloff: unknown falloff 'cubic'"),
    ],
)
def test_cli_camera_and_film_errors(tmp_path, args, message):
    import subprocess

    r = subprocess.run([_cli(), "render", "--size", "16x12", "--spp", "1", *args, "-o", str(tmp_path / "x.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and message in r.stderr, r.stderr


def test_cli_eager_build_is_a_flag(tmp_path):
    import subprocess

    # RenderSettings.lazy_build = False: accepted and documented (no output says which build ran).
    out = tmp_path / "x.png"
    r = subprocess.run([_cli(), "render", "--size", "16x12", "--spp", "1", "--eager-build", "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0 and out.is_file(), r.stderr
    r = subprocess.run([_cli(), "render", "--help"], capture_output=True, text=True)
    assert "--eager-build" in r.stdout and "lazy_build = False" in r.stdout


def test_cli_exposure_doubles_the_exr(tmp_path):
    import shutil
    import subprocess

    oiiotool, idiff = shutil.which("oiiotool"), shutil.which("idiff")
    if oiiotool is None or idiff is None:
        pytest.skip("oiiotool / idiff (OpenImageIO tools) not found")
    common = [_cli(), "render", "--size", "24x18", "--spp", "1", "--mode", "triangles"]
    subprocess.run([*common, "-o", str(tmp_path / "a.exr")], check=True, capture_output=True)
    subprocess.run([*common, "--exposure", "1", "-o", str(tmp_path / "b.exr")], check=True, capture_output=True)
    for name, extra in [("a", []), ("b", ["--mulc", "0.5"])]:
        subprocess.run([oiiotool, str(tmp_path / f"{name}.exr"), "--ch", "R,G,B", *extra, "-o",
                        str(tmp_path / f"{name}_rgb.exr")], check=True, capture_output=True)
    r = subprocess.run([idiff, "-fail", "0", "-warn", "0", str(tmp_path / "a_rgb.exr"), str(tmp_path / "b_rgb.exr")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout  # half of the +1 stop image is the image, exactly
    subprocess.run([*common, "--exposure", "1.5", "-o", str(tmp_path / "c.exr")], check=True, capture_output=True)
    subprocess.run([oiiotool, str(tmp_path / "c.exr"), "--ch", "R,G,B", "--mulc", "0.5", "-o",
                    str(tmp_path / "c_rgb.exr")], check=True, capture_output=True)
    r = subprocess.run([idiff, "-fail", "0", "-warn", "0", str(tmp_path / "a_rgb.exr"), str(tmp_path / "c_rgb.exr")],
                       capture_output=True, text=True)
    assert r.returncode != 0  # the comparison can fail


def test_area_light_spread_argument():
    light = sd.AreaLight((0, 2, 0), (0.5, 0, 0), (0, 0, 0.5), spread=0.5)
    assert light.spread == 0.5
    assert sd.AreaLight((0, 2, 0), (0.5, 0, 0), (0, 0, 0.5)).spread == pytest.approx(math.pi)
    for bad in (0.0, -1.0, 4.0):
        with pytest.raises(ValueError, match="spread"):
            sd.AreaLight((0, 2, 0), (0.5, 0, 0), (0, 0, 0.5), spread=bad)


def test_lens_filter_and_passes_are_bit_identical_across_thread_counts(quad_scene):
    quad_scene.set_camera(sd.Camera((0.3, 0.2, 3), (0, 0, 0), aperture_radius=0.1, focus_distance=2.5,
                                    aperture_blades=5))
    s = sd.RenderSettings(width=40, height=30, spp=3, bounces=2, filter="gaussian", filter_width=2.0, exposure=0.7)
    s.threads = 1
    one = sd.render(quad_scene, s)
    s.threads = 2
    two = sd.render(quad_scene, s)
    for name in ("color", "depth", "albedo", "position", "shading_normal", "emission", "object_index",
                 "material_index", "mist"):
        assert np.array_equal(getattr(one, name), getattr(two, name), equal_nan=True), name
