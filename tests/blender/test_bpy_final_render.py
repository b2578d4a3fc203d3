"""The final render as Blender drives it: render region and crop, resolution percentage,
progressive display, Esc keeping the samples done, cancel during the build, view layers,
frames with no mesh. Values are checked against other renders of the same scene (sampling is
deterministic per pixel, so a region or a partial render must equal the matching pixels or
sample count of a full render exactly)."""
import os
import tempfile
import time

import bpy
import numpy as np
import pytest
from conftest import add_camera, add_light, add_suzanne, add_world
from conftest import render as _render

import sdf_displace.engine as engine
from sdf_displace import compat, final_render, passes
from sdf_displace.helpers import imageio


def _scene(scene, samples=3):
    add_suzanne(scene)
    add_camera(scene, (0.0, -6.0, 0.3), (0.0, 0.0, 0.0), lens=50.0)
    add_light(scene, "SUN", (0, 0, 5), energy=3.0, target=(0.3, 0.6, -1.0))
    add_world(scene, (0.2, 0.22, 0.25))
    scene.sdf_displace.samples = samples
    scene.render.resolution_x, scene.render.resolution_y = 96, 72
    return scene


def _blender_region(w, h, min_x, max_x, min_y, max_y):
    """The border's pixels as Blender's render pipeline takes them (int(), y from the bottom),
    as top-down row and column slices."""
    x0, x1 = int(min_x * w), int(max_x * w)
    yb0, yb1 = int(min_y * h), int(max_y * h)
    return slice(h - yb1, h - yb0), slice(x0, x1)


@pytest.mark.parametrize("crop", [False, True])
def test_render_region_equals_the_full_frame_there(scene, crop):
    _scene(scene)
    full = _render(scene)["color"]
    rd = scene.render
    rd.use_border, rd.use_crop_to_border = True, crop
    rd.border_min_x, rd.border_max_x, rd.border_min_y, rd.border_max_y = 0.1, 0.45, 0.2, 0.7
    part = _render(scene)
    rows, cols = _blender_region(96, 72, 0.1, 0.45, 0.2, 0.7)
    assert part["color"].shape == full[rows, cols].shape == (36, 34, 4)  # x 9-43, y 14-50 from the bottom
    assert np.array_equal(part["color"], full[rows, cols])
    # Blender shows (and saves) the region in the whole frame unless cropped.
    path = os.path.join(tempfile.mkdtemp(), "result.png")
    compat.set_file_format(scene.render.image_settings, "PNG")
    bpy.data.images["Render Result"].save_render(path, scene=scene)
    assert imageio.read_png_size(path) == ((34, 36) if crop else (96, 72))


def test_resolution_percentage(scene):
    _scene(scene)
    scene.render.resolution_percentage = 50
    r = _render(scene)
    assert r["color"].shape == (36, 48, 4)
    path = os.path.join(tempfile.mkdtemp(), "result.png")
    compat.set_file_format(scene.render.image_settings, "PNG")
    bpy.data.images["Render Result"].save_render(path, scene=scene)
    assert imageio.read_png_size(path) == (48, 36)


def test_progressive_display_and_esc_keeps_the_samples_done(scene, monkeypatch):
    _scene(scene, samples=512)
    scene.render.resolution_x, scene.render.resolution_y = 320, 240  # passes slower than the 50 ms poll
    shown = []
    write = passes.write_passes

    def recording(layer, combined, image, frame):
        shown.append((image.stats.get("samples_done", 0), combined.copy()))
        return write(layer, combined, image, frame)

    monkeypatch.setattr(passes, "write_passes", recording)
    monkeypatch.setattr(final_render, "PREVIEW_SECONDS", 0.0)  # a preview after every sample pass
    engine.test_break_hook = lambda: len(shown) >= 3  # Esc once three previews were shown
    partial = _render(scene)
    engine.test_break_hook = None
    monkeypatch.setattr(passes, "write_passes", write)
    assert len(shown) >= 4  # three previews (each written to the result and shown), then the kept image
    counts = [n for n, _ in shown[:-1]]
    assert counts == sorted(counts) and counts[0] >= 1
    kept = partial["stats"]["samples_done"]
    assert partial["stats"]["cancelled"] and 1 <= kept < 512
    # Previews hold whole sample passes: the first and the last equal renders of that many samples.
    for count, preview in (shown[0], shown[-2]):
        scene.sdf_displace.samples = count
        assert np.array_equal(_render(scene)["color"][..., :3], preview[..., :3]), count
    # The image kept is the result shown; its pixels have `kept` samples, some one more (the
    # pass Esc interrupted), so it is close to, not equal to, a render of `kept` samples.
    assert kept >= shown[-2][0]
    assert np.array_equal(shown[-1][1][..., :3], partial["color"][..., :3])
    scene.sdf_displace.samples = kept
    assert np.abs(_render(scene)["color"] - partial["color"]).mean() < 0.01


@pytest.mark.parametrize("during", ["Exporting", "Building"])
def test_esc_during_the_export_or_the_bvh_build_stops_within_a_second(scene, during):
    _scene(scene, samples=1)
    ob = scene.objects["Suzanne"]
    mod = ob.modifiers.new("Subdivision", "SUBSURF")
    mod.subdivision_type, mod.levels, mod.render_levels = "SIMPLE", 1, 5  # 1M triangles at render levels
    phases = []
    stats = final_render.FinalRender.stats
    pressed = []
    since = {}

    def esc():
        if phases and phases[-1].startswith(during):
            since.setdefault(phases[-1], time.perf_counter())
            # The export of this mesh takes about 1.3 s here: press 0.6 s into it, when its
            # corners are merged (0.9 s of numpy sorting, polled from this thread).
            if not pressed and time.perf_counter() - since[phases[-1]] > (0.6 if during == "Exporting" else 0.0):
                pressed.append(time.perf_counter())
        return bool(pressed)

    def record(self, text):
        phases.append(text)
        return stats(self, text)

    final_render.FinalRender.stats = record
    try:
        engine.test_break_hook = esc
        engine.LAST_RENDER = "untouched"
        bpy.ops.render.render()
        ended = time.perf_counter()
    finally:
        final_render.FinalRender.stats = stats
        engine.test_break_hook = None
    assert pressed, "no build phase was reported: %s" % sorted(set(phases))
    # Within 1 s as promised; the export answers faster still, as its reads are short and
    # the merge is polled (unpolled, the merge alone would take the rest of its 0.9 s).
    limit = 0.4 if during == "Exporting" else 1.0
    assert ended - pressed[0] < limit, "cancel took %.2f s" % (ended - pressed[0])
    assert engine.LAST_RENDER is None  # nothing sampled: nothing kept
    mod.render_levels = 0
    assert _render(scene)["color"].shape == (72, 96, 4)  # and Blender renders again


def test_each_view_layer_renders_its_own_objects(scene, tmp_path):
    _scene(scene, samples=1)
    bpy.ops.mesh.primitive_plane_add(size=30.0, location=(0.0, 0.0, -1.5))
    suzanne = scene.objects["Suzanne"]
    coll = bpy.data.collections.new("Heads")
    scene.collection.children.link(coll)
    scene.collection.objects.unlink(suzanne)
    coll.objects.link(suzanne)
    first = scene.view_layers[0]
    second = scene.view_layers.new("Floor only")
    second.layer_collection.children["Heads"].exclude = True
    seen = {}
    original = final_render.FinalRender.run

    def run(self, sd):
        out = original(self, sd)
        seen[self.depsgraph.view_layer.name] = (out["triangles"], out["color"].copy())
        return out

    final_render.FinalRender.run = run
    try:
        bpy.ops.render.render()
    finally:
        final_render.FinalRender.run = original
    assert set(seen) == {first.name, "Floor only"}
    assert seen["Floor only"][0] == 2 and seen[first.name][0] > 2  # the plane; the plane and Suzanne
    assert not np.array_equal(seen[first.name][1], seen["Floor only"][1])


def test_a_frame_with_no_mesh_renders_the_world(scene):
    add_camera(scene, (0.0, -6.0, 0.3), (0.0, 0.0, 0.0))
    add_world(scene, (0.25, 0.5, 0.75), strength=2.0)
    scene.render.resolution_x, scene.render.resolution_y = 24, 16
    r = _render(scene)
    assert r["triangles"] == 0
    assert np.allclose(r["color"][..., :3], (0.5, 1.0, 1.5), rtol=1e-5)
    assert np.all(r["color"][..., 3] == 0.0)  # the renderer's alpha: nothing covered


def test_a_rerender_with_the_same_geometry_reuses_the_build(scene):
    """The build cache (build_cache.py): another camera and light reuse the build and give the
    image a fresh build gives; a moved vertex or another displacement builds again; a limit of
    0 keeps nothing."""
    from sdf_displace import build_cache

    _scene(scene)
    s = scene.sdf_displace
    s.op, s.scale, s.freq = "sinxyz", 0.05, 8.0
    cam = scene.camera
    lights = [ob for ob in scene.objects if ob.type == "LIGHT"]

    home = (tuple(cam.location), [ob.data.energy for ob in lights])

    def move_camera_and_light():
        cam.location.x = home[0][0] + 0.7
        for ob, energy in zip(lights, home[1]):
            ob.data.energy = energy * 1.5

    # Fresh builds only: the reference images.
    s.build_cache_mb = 0
    build_cache.CACHE.clear()
    first = _render(scene)
    assert first["stats"]["build_cached"] is False and len(build_cache.CACHE) == 0
    move_camera_and_light()
    moved_fresh = _render(scene)
    cam.location = home[0]
    for ob, energy in zip(lights, home[1]):
        ob.data.energy = energy

    s.build_cache_mb = 1024
    again = _render(scene)
    assert again["stats"]["build_cached"] is False and len(build_cache.CACHE) == 1
    assert np.array_equal(again["color"], first["color"])
    move_camera_and_light()
    moved = _render(scene)
    assert moved["stats"]["build_cached"] is True
    assert not np.array_equal(moved["color"], first["color"])
    assert np.array_equal(moved["color"], moved_fresh["color"])  # the same image a fresh build gives

    ob = scene.objects["Suzanne"]
    ob.data.vertices[0].co.z += 0.05
    ob.data.update()
    assert _render(scene)["stats"]["build_cached"] is False
    assert _render(scene)["stats"]["build_cached"] is True
    s.scale = 0.04
    assert _render(scene)["stats"]["build_cached"] is False
    assert len(build_cache.CACHE) == 3  # each within the limit, most recent first
    s.compact_shell = True  # Performance > Compact Shell: another build of the same scene
    assert _render(scene)["stats"]["build_cached"] is False
    assert _render(scene)["stats"]["build_cached"] is True
    assert len(build_cache.CACHE) == 4
    s.lazy_build = False  # Performance > Lazy Build: a build field too (Renderer refuses a change)
    assert _render(scene)["stats"]["build_cached"] is False
    assert _render(scene)["stats"]["build_cached"] is True
    assert len(build_cache.CACHE) == 5

    s.build_cache_mb = 0
    assert _render(scene)["stats"]["build_cached"] is False
    assert len(build_cache.CACHE) == 0
