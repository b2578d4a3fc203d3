"""render(), RenderSettings and Image: layers, orientation, stats, saving and errors."""
import math

import numpy as np
import pytest

import sdfdisplace as sd
from conftest import quad_arrays


def test_settings_defaults_and_repr():
    s = sd.RenderSettings()
    assert (s.width, s.height, s.spp, s.bounces, s.mode, s.de, s.seed, s.threads) == (640, 480, 4, 4, "sdf", "triangle", 0, 0)
    assert s.strategy == "fast" and s.smooth_shading is True and s.max_edge == 0 and s.time_limit == 0
    assert s.transparent_background is False
    assert "RenderSettings(" in repr(s)
    s.width, s.spp, s.mode, s.de, s.strategy, s.seed = 32, 2, "triangles", "box", "reference", 9
    s.max_edge, s.time_limit, s.smooth_shading, s.transparent_background = 0.5, 2.0, False, True
    assert (s.width, s.spp, s.mode, s.de, s.strategy, s.seed, s.max_edge) == (32, 2, "triangles", "box", "reference", 9, 0.5)
    s.strategy = None
    assert s.strategy == "fast"


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(width=0), r"width = 0 is out of range \[1, 16384\]"),
        (dict(height=20000), r"height = 20000 is out of range \[1, 16384\]"),
        (dict(spp=0), r"spp = 0 is out of range"),
        (dict(bounces=-1), r"bounces = -1 is out of range \[0, 64\]"),
        (dict(threads=-2), r"threads = -2 is out of range"),
        (dict(max_edge=-1.0), r"max_edge = -1 is out of range"),
        (dict(time_limit=-1.0), r"time_limit = -1 is out of range"),
        (dict(seed=-1), r"seed = -1 is out of range"),
        (dict(width=2**40), r"width = 1099511627776 is out of range"),
        (dict(mode="fancy"), r"mode: unknown mode 'fancy'"),
        (dict(de="cone"), r"de: unknown distance estimator 'cone'"),
        (dict(strategy="slow"), r"strategy: unknown strategy 'slow'"),
    ],
)
def test_settings_errors(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        sd.RenderSettings(**kwargs)


def test_settings_assignment_is_checked():
    s = sd.RenderSettings()
    with pytest.raises(ValueError, match="spp"):
        s.spp = 0
    with pytest.raises(ValueError, match="mode"):
        s.mode = "x"
    with pytest.raises(ValueError, match="max_edge"):
        s.max_edge = float("nan")
    assert s.spp == 4 and s.mode == "sdf" and s.max_edge == 0  # unchanged
    with pytest.raises(TypeError):
        s.width = "wide"


def test_render_layers(quad_scene, tiny):
    img = sd.render(quad_scene, tiny, sd.Displacement(scale=0.02, freq=20))
    h, w = 48, 64
    assert (img.width, img.height) == (w, h)
    assert img.color.shape == (h, w, 4) and img.color.dtype == np.float32
    assert img.depth.shape == (h, w) and img.depth.dtype == np.float32
    assert img.normal.shape == (h, w, 3) and img.albedo.shape == (h, w, 3)
    assert img.prim_id.shape == (h, w) and img.prim_id.dtype == np.int32
    hit = img.prim_id >= 0
    assert 0.1 < hit.mean() < 0.9  # the quad and the background around it
    assert set(np.unique(img.prim_id[hit])) <= {0, 1}
    assert np.all(np.isinf(img.depth[~hit])) and np.all(np.isfinite(img.depth[hit]))
    assert np.allclose(img.depth[hit], 3.0, atol=0.1)
    assert np.allclose(np.linalg.norm(img.normal[hit], axis=-1), 1.0, atol=1e-3)
    assert np.all(img.color[hit][:, 3] > 0.99) and np.all(np.isfinite(img.color))
    assert img.color.flags.owndata is False  # a view of the renderer's buffer, no copy
    st = img.stats
    for key in ("seconds", "rays", "rays_per_second", "primitive_bytes", "bvh_bytes", "march_steps",
                "intersect_calls", "samples_done", "time_limited", "nonfinite_samples", "warnings"):
        assert key in st
    assert st["rays"] > 0 and st["seconds"] > 0 and st["march_steps"] > 0 and st["samples_done"] == 1
    assert st["nonfinite_samples"] == 0
    assert st["primitive_bytes"] > 0 and st["bvh_bytes"] > 0 and st["time_limited"] is False



def test_nonfinite_samples_are_counted_and_kept_out_of_the_image(quad_scene):
    # Colour and strength are finite (and accepted); their product overflows
    # to +inf, which every camera ray that misses the quad sees.
    quad_scene.set_environment(color=(1e29, 1e29, 1e29), strength=1e29)
    s = sd.RenderSettings(width=64, height=48, spp=1, bounces=0)
    img = sd.render(quad_scene, s, sd.Displacement(scale=0.02, freq=20))
    misses = int(np.isinf(img.depth).sum())  # one sample per pixel: the misses are the inf samples
    assert 0 < misses < img.width * img.height
    assert img.stats["nonfinite_samples"] == misses
    assert np.all(np.isfinite(img.color))
    assert np.all(img.color[np.isinf(img.depth)][:, :3] == 0)  # discarded, not averaged in
    assert f"{misses} non-finite samples discarded" in img.stats["warnings"]

def test_row_zero_is_the_top(tiny):
    s = sd.Scene()
    p, i = quad_arrays(1.0)
    s.add_mesh(p + np.float32([0, 0.8, 0]), i)  # only above the view centre
    s.set_camera(sd.Camera((0, 0, 3), (0, 0, 0)))
    img = sd.render(s, tiny, sd.Displacement("none"))
    hit = img.prim_id >= 0
    assert hit[:24].sum() > 0 and hit[24:].sum() == 0


def test_transparent_background(quad_scene):
    opaque = sd.render(quad_scene, sd.RenderSettings(width=32, height=24, spp=1), sd.Displacement("none"))
    assert np.all(opaque.color[..., 3] == 1.0)
    clear = sd.render(quad_scene, sd.RenderSettings(width=32, height=24, spp=1, transparent_background=True),
                      sd.Displacement("none"))
    hit = clear.prim_id >= 0
    assert np.all(clear.color[~hit][:, 3] == 0.0) and np.all(clear.color[hit][:, 3] > 0.99)


def test_arrays_outlive_the_image(quad_scene, tiny):
    color = sd.render(quad_scene, tiny).color
    total = float(color.sum())
    del quad_scene
    assert float(color.sum()) == total


def test_modes_and_strategies(quad_scene, tiny):
    d = sd.Displacement("fbm", scale=0.02, freq=5)
    tri = sd.render(quad_scene, sd.RenderSettings(width=64, height=48, spp=1, mode="triangles"), d)
    assert tri.stats["march_steps"] == 0
    ref = sd.render(quad_scene, sd.RenderSettings(width=64, height=48, spp=1, strategy="reference"), d)
    fast = sd.render(quad_scene, tiny, d)
    assert np.mean((ref.prim_id >= 0) != (fast.prim_id >= 0)) < 0.02  # the same surface, up to edge pixels
    for de in ("sphere", "box"):
        img = sd.render(quad_scene, sd.RenderSettings(width=32, height=24, spp=1, de=de), d)
        assert (img.prim_id >= 0).any()


def test_defaults_for_settings_and_displacement(quad_scene):
    quad_scene_settings = sd.RenderSettings(width=16, height=12, spp=1)
    assert sd.render(quad_scene, quad_scene_settings).color.shape == (12, 16, 4)


def test_time_limit(quad_scene):
    s = sd.RenderSettings(width=64, height=48, spp=65536, time_limit=0.3)
    img = sd.render(quad_scene, s, sd.Displacement())
    st = img.stats
    assert st["time_limited"] is True and 1 <= st["samples_done"] < 65536 and st["seconds"] < 3


def test_emissive_material_lights_the_scene(tiny):
    s = sd.Scene()
    p, i = quad_arrays(2.0)
    s.add_mesh(p, i, material=sd.Material(base_color=(0, 0, 0), emission=(4, 4, 4)))
    s.set_camera(sd.Camera((0, 0, 3), (0, 0, 0)))
    img = sd.render(s, tiny, sd.Displacement("none"))
    assert img.color[img.prim_id >= 0][:, :3].mean() > 1.0


def test_save(quad_scene, tiny, tmp_path):
    img = sd.render(quad_scene, tiny)
    img.save(tmp_path / "a.exr")
    img.save(str(tmp_path / "a.PNG"))
    assert (tmp_path / "a.exr").stat().st_size > 1000 and (tmp_path / "a.PNG").stat().st_size > 100
    with pytest.raises(ValueError, match=r"path: .*\.exr or \.png"):
        img.save(tmp_path / "a.jpg")
    with pytest.raises(FileNotFoundError):
        img.save(tmp_path / "missing" / "a.png")
    # A saved texture read back through Material gives the pixels that went in.
    grey = sd.Image.from_color(np.full((2, 3, 3), 0.25, np.float32))
    assert grey.color.shape == (2, 3, 4) and np.all(grey.color[..., 3] == 1) and grey.depth is None
    grey.save(tmp_path / "grey.exr")
    back = sd.Material(base_color_texture=tmp_path / "grey.exr").base_color_texture
    assert back == str(tmp_path / "grey.exr")


def test_render_errors(quad_scene, tiny):
    with pytest.raises(ValueError, match="no triangles"):
        sd.render(sd.Scene(), tiny)
    with pytest.raises(TypeError, match="settings"):
        sd.render(quad_scene, "fast")
    with pytest.raises(TypeError, match="displacement"):
        sd.render(quad_scene, tiny, 0.1)
    with pytest.raises(TypeError, match="progress"):
        sd.render(quad_scene, tiny, None, progress=5)
    with pytest.raises(TypeError):
        sd.render("scene", tiny)


def test_suzanne_render(models):
    s = sd.Scene.load(models / "suzanne.glb")
    img = sd.render(s, sd.RenderSettings(width=48, height=36, spp=1), sd.Displacement(scale=0.02, freq=30))
    assert (img.prim_id >= 0).mean() > 0.1 and math.isfinite(float(img.color.sum()))


def test_build_phase_seconds_add_up_to_the_build(models):
    # Timed apart from the build's own clock: the phases must cover it, and
    # only the displaced fast path builds shell pieces.
    s = sd.Scene.load(models / "suzanne.glb")
    settings = sd.RenderSettings(width=16, height=12, spp=1)
    for mode, pieces in (("sdf", True), ("triangles", False)):
        settings.mode = mode
        st = sd.render(s, settings, sd.Displacement(scale=0.02, freq=30)).stats
        phases = st["build_phase_seconds"]
        assert set(phases) == {"packing", "shell_pieces", "bvh"}
        assert all(v >= 0 for v in phases.values())
        assert sum(phases.values()) == pytest.approx(st["build_seconds"], rel=0.05, abs=0.005)
        assert phases["bvh"] > 0 and (phases["shell_pieces"] > 0) == pieces


def test_compact_shell_is_the_same_surface_in_fewer_bytes(models):
    # One piece per face: a different set of boxes around the same surface, so the depth
    # (first hits) must agree with the default build's and the pieces take less memory. A
    # tall band (scale 0.08 on Suzanne's 968 faces) keeps most faces in two pieces by default.
    s = sd.Scene.load(models / "suzanne.glb")
    disp = sd.Displacement(scale=0.08, freq=30)
    settings = sd.RenderSettings(width=64, height=48, spp=1)
    assert settings.compact_shell is False and "compact_shell=False" in repr(settings)
    default = sd.render(s, settings, disp)
    settings.compact_shell = True
    compact = sd.render(s, settings, disp)
    hit = np.isfinite(default.depth)
    assert hit.sum() > 500 and np.array_equal(hit, np.isfinite(compact.depth))
    # Each hit is refined to a hundredth of the pixel footprint (about 1.1e-4 of the depth
    # here), and the two builds march a ray in different pieces: 3e-4 is two brackets apart.
    # Both against the seed technique too, which marches each triangle's whole box.
    settings.compact_shell = False
    settings.strategy = "reference"
    reference = sd.render(s, settings, disp)
    assert np.array_equal(hit, np.isfinite(reference.depth))
    for img in (default, compact):
        assert np.allclose(img.depth[hit], reference.depth[hit], rtol=3e-4)
    assert np.allclose(default.depth[hit], compact.depth[hit], rtol=3e-4)
    # The default build folds most edge wedges into their faces' pieces too (96 % and 91 %
    # here; 89 % and 83 % before it did).
    assert compact.stats["primitive_bytes"] < 0.98 * default.stats["primitive_bytes"]
    assert compact.stats["bvh_bytes"] < 0.95 * default.stats["bvh_bytes"]


def test_lazy_build_is_a_setting_lazy_by_default():
    # A build field (Renderer refuses a change of it, test_renderer.py): here only that the
    # keyword, the property and the repr carry it.
    s = sd.RenderSettings()
    assert s.lazy_build is True and "lazy_build=True" in repr(s)
    eager = sd.RenderSettings(lazy_build=False)
    assert eager.lazy_build is False and "lazy_build=False" in repr(eager)
    s.lazy_build = False
    assert s.lazy_build is False and repr(s) == repr(eager)


def test_empty_scene_with_a_camera_renders_its_environment():
    # An animation frame where every object is hidden: the environment, as Cycles renders it.
    s = sd.Scene()
    s.set_camera(sd.Camera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0)))
    s.set_environment(color=(0.25, 0.5, 0.75), strength=2.0)
    img = sd.render(s, sd.RenderSettings(width=12, height=8, spp=2))
    assert np.allclose(img.color[..., :3], (0.5, 1.0, 1.5), rtol=1e-6)
    assert np.all(np.isinf(img.depth)) and np.all(img.prim_id == -1)
    with pytest.raises(ValueError, match="no triangles"):  # nothing to frame without a camera
        sd.render(sd.Scene(), sd.RenderSettings(width=12, height=8, spp=1))


def test_film_transparent_leaves_out_only_the_background_seen_directly(quad_scene):
    # An environment map (not a constant) behind a lit quad: with film_transparent the pixels
    # that see it are 0 (premultiplied film, as Blender's Film > Transparent), the quad's own
    # pixels are the same as without (the map still lights it).
    env = np.zeros((8, 16, 3), np.float32)
    env[:, :8] = (0.2, 0.4, 0.8)
    env[:, 8:] = (1.0, 0.5, 0.25)
    quad_scene.set_environment(pixels=env, strength=2.0)
    base = dict(width=32, height=24, spp=4, transparent_background=True)
    opaque = sd.render(quad_scene, sd.RenderSettings(**base))
    film = sd.render(quad_scene, sd.RenderSettings(film_transparent=True, **base))
    hit, miss = opaque.color[..., 3] == 1.0, opaque.color[..., 3] == 0.0  # every sample hit / missed
    assert hit.any() and miss.any()
    assert np.all(film.color[miss] == 0.0) and opaque.color[miss][:, :3].max() > 0.1
    assert np.array_equal(film.color[hit], opaque.color[hit])
    edge = ~hit & ~miss  # partly covered: the covered part only
    assert np.all(film.color[edge][:, :3] <= opaque.color[edge][:, :3])
