"""The SDF Displace render engine inside headless Blender: render, passes, cancel, errors."""
import os
import tempfile
import time

import bpy
import numpy as np
import pytest
from conftest import add_camera, add_light, add_suzanne, add_world
from conftest import render as _render
from conftest import saved_result as _saved_passes

import sdf_displace.engine as engine
import sdf_displace.final_render as final_render
from sdf_displace import compat


def _suzanne_scene(scene):
    add_suzanne(scene)
    add_camera(scene, (0.0, -6.0, 0.3), (0.0, 0.0, 0.0), lens=50.0)
    add_light(scene, "SUN", (0, 0, 5), energy=3.0, target=(0.3, 0.6, -1.0))
    add_world(scene, (0.2, 0.22, 0.25))
    return scene


def _channel(exr, suffix):
    names = [n for n in exr if n.endswith(suffix)]
    assert names, "no channel *%s in %s" % (suffix, sorted(exr))
    return exr[names[0]]


def test_engine_is_registered_with_its_panels(scene):
    assert "SDF_DISPLACE" in {getattr(e, "bl_idname", None) for e in bpy.types.RenderEngine.__subclasses__()}
    assert scene.render.engine == "SDF_DISPLACE"
    assert "SDF_DISPLACE" in bpy.types.RENDER_PT_format.COMPAT_ENGINES  # Output > Format stays visible
    assert "SDF_DISPLACE" in bpy.types.DATA_PT_light.COMPAT_ENGINES
    from sdf_displace import ui

    class Ctx:
        engine = "SDF_DISPLACE"

    assert ui.SDF_DISPLACE_PT_displacement.poll(Ctx)
    Ctx.engine = "CYCLES"
    assert not ui.SDF_DISPLACE_PT_displacement.poll(Ctx)
    s = scene.sdf_displace
    assert (s.op, s.scale, s.freq, s.use_auto_offset) == ("sinxyz", pytest.approx(0.03), pytest.approx(15.0), True)


class _Layout:
    """Stands in for a UILayout: records prop() calls and checks the property exists."""

    def __init__(self, calls):
        self.calls = calls
        self.use_property_split = self.use_property_decorate = self.active = self.enabled = False

    def prop(self, data, name, **kw):
        assert name in data.bl_rna.properties, "%s has no property %r" % (data, name)
        self.calls.append(name)

    def operator(self, idname, **kw):
        module, op = idname.split(".")
        assert hasattr(getattr(bpy.ops, module), op), idname
        self.calls.append(idname)

    def __getattr__(self, name):  # column(), row(), label() ...
        return lambda *a, **kw: self


@pytest.mark.parametrize("op", ["sinxyz", "fbm", "cells"])
def test_panels_draw(scene, op):
    from types import SimpleNamespace

    from sdf_displace import ui

    scene.sdf_displace.op = op
    add_suzanne(scene)
    add_world(scene)
    context = SimpleNamespace(scene=scene, object=scene.objects["Suzanne"], engine="SDF_DISPLACE",
                              view_layer=scene.view_layers[0], world=scene.world)
    drawn = []
    for panel in ui.classes:
        calls = []
        layout = _Layout(calls)
        panel.draw(SimpleNamespace(layout=layout, split_layout=lambda: layout), context)
        assert calls, panel.__name__
        drawn += calls
    assert "sdf_displace.compare_cycles" in drawn and "displace" in drawn and "samples" in drawn
    assert {"filter_type", "filter_width", "exposure", "use_pass_mist", "use_denoising_passes", "depth",
            "height_bake_resolution"} <= set(drawn)
    assert ("octaves" in drawn) == (op == "fbm")


def test_render_displaced_suzanne(scene):
    _suzanne_scene(scene)
    scene.sdf_displace.op, scene.sdf_displace.scale, scene.sdf_displace.freq = "sinxyz", 0.06, 12.0
    displaced = _render(scene)
    exr = _saved_passes(scene)
    scene.sdf_displace.op = "none"
    plain = _render(scene)
    w, h = 160, 120
    assert displaced["color"].shape == (h, w, 4)
    cover = displaced["color"][..., 3]
    hit = cover > 0.5
    # Not empty, not everything.
    assert 0.05 * w * h < np.count_nonzero(hit) < 0.6 * w * h
    # Lit: the model is brighter than black and shaded (not one flat value).
    lum = displaced["color"][..., :3].mean(axis=-1)
    assert lum[hit].mean() > 0.05 and lum[hit].std() > 0.02
    assert np.all(np.isfinite(displaced["color"]))
    # The displaced silhouette differs from the undisplaced one.
    xor = np.count_nonzero(hit ^ (plain["color"][..., 3] > 0.5))
    assert xor > 0.01 * np.count_nonzero(hit), xor
    # The render result holds Combined, Depth and Normal in Blender's row order: the file
    # written from it (top row first) equals the renderer's top-row-first arrays.
    assert np.allclose(_channel(exr, "Combined.A"), np.ones((h, w)))  # opaque film
    assert np.allclose(_channel(exr, "Combined.R"), displaced["color"][..., 0], atol=1e-6)
    assert np.array_equal(_channel(exr, "Depth.Z"), displaced["depth"])
    assert np.allclose(_channel(exr, "Normal.Z"), displaced["normal"][..., 2])
    # Depth is consistent with the camera: Suzanne (about 1.7 deep, its nose towards the
    # camera) lies between 6 - 1 and 6 + 1 along the viewing axis; the background is 1e10.
    z = displaced["depth"]
    solid = cover == 1.0
    assert 4.9 < z[solid].min() < 5.5 and z[solid].max() < 7.0
    assert np.all(z[cover == 0.0] == 1e10)


def test_row_order_and_depth_of_a_plane(scene):
    # A plane facing the camera at distance 5, filling only the TOP half of the image.
    bpy.ops.mesh.primitive_plane_add(size=20.0, location=(0.0, 0.0, 10.0), rotation=(np.pi / 2, 0.0, 0.0))
    scene.objects["Plane"].sdf_displace.displace = False
    add_camera(scene, (0.0, -5.0, 0.0), (0.0, 0.0, 0.0), lens=35.0)
    add_world(scene, (0.5, 0.5, 0.5))
    scene.render.resolution_x = scene.render.resolution_y = 64
    # A box filter one pixel wide: each sample stays inside its pixel, so the pixel centre's
    # angle converts its depth (wider filters reach into the neighbours).
    scene.sdf_displace.filter_type, scene.sdf_displace.filter_width = "BOX", 1.0
    r = _render(scene)
    cover = r["color"][..., 3]
    assert cover[:28].min() == 1.0 and cover[36:].max() == 0.0  # row 0 is the top
    exr = _saved_passes(scene)
    a = _channel(exr, "Combined.R")
    assert a[:28].mean() != pytest.approx(a[36:].mean())  # the file is upright too
    z = _channel(exr, "Depth.Z")
    # Planar depth, not ray length (which reaches 5 / cos(27 deg) = 5.6 in the corners). The
    # depth AOV comes from each pixel's first sample, at a random point of the pixel, and is
    # converted with the pixel centre's angle: 0.5 % at most.
    assert np.allclose(z[:28], 5.0, rtol=5e-3) and abs(z[:28].mean() - 5.0) < 1e-3
    n = np.stack([_channel(exr, "Normal." + c) for c in "XYZ"], axis=-1)
    assert np.allclose(n[:28], (0.0, -1.0, 0.0), atol=1e-4)


def test_cancel_within_a_second(scene, monkeypatch):
    _suzanne_scene(scene)
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    scene.sdf_displace.samples = 4096  # minutes if not cancelled
    # Esc 0.5 s after the first sample was reported (not after the start: on a loaded machine
    # the build alone can take longer, and then no sample would be kept).
    sampling_since = []
    report = final_render.FinalRender.progress

    def progress(self, fraction, phase=None):
        if phase not in final_render._PHASES and fraction > 0.0 and not sampling_since:
            sampling_since.append(time.perf_counter())
        return report(self, fraction, phase)

    monkeypatch.setattr(final_render.FinalRender, "progress", progress)
    pressed = []

    def esc():
        if sampling_since and time.perf_counter() - sampling_since[0] > 0.5:
            pressed.append(pressed[0] if pressed else time.perf_counter())
            return True
        return False

    engine.test_break_hook = esc
    engine.LAST_RENDER = "untouched"
    bpy.ops.render.render()  # a cancelled render is not an error
    ended = time.perf_counter()
    assert pressed, "the progress callback never ran"
    assert ended - pressed[0] < 1.0, "cancel took %.2f s" % (ended - pressed[0])
    kept = engine.LAST_RENDER  # Esc keeps the samples done as the image
    assert kept["stats"]["cancelled"] and 1 <= kept["stats"]["samples_done"] < 4096
    # Blender survives and renders again.
    engine.test_break_hook = None
    scene.render.resolution_x, scene.render.resolution_y = 40, 30
    scene.sdf_displace.samples = 1
    assert _render(scene)["color"].shape == (30, 40, 4)


def test_errors_are_reported_and_blender_survives(scene):
    add_camera(scene, (0.0, -5.0, 0.0), (0.0, 0.0, 0.0))
    # A parameter the native module rejects: its ValueError reaches the caller.
    add_suzanne(scene)
    scene.sdf_displace.freq = 5.0e6
    with pytest.raises(RuntimeError, match="freq"):
        bpy.ops.render.render()
    scene.sdf_displace.freq = 10.0
    # A camera the renderer does not have (a fisheye lens).
    scene.camera.data.type = "PANO"
    compat.set_panorama(scene.camera.data, "FISHEYE_EQUISOLID")
    with pytest.raises(RuntimeError, match="fisheye_equisolid panorama"):
        bpy.ops.render.render()
    scene.camera.data.type = "PERSP"
    assert _render(scene)["color"].shape == (120, 160, 4)


def test_device_menu_renders_on_the_portable_device(scene):
    """The Device menu sits under Render Engine (as Cycles' does) and reaches the renderer: the
    portable device (the GPU backends' BVH traversal, on the CPU) renders what Embree renders;
    a device this build lacks is reported by name and Blender carries on."""
    from types import SimpleNamespace

    from sdf_displace import ui

    calls = []
    ui.draw_device(SimpleNamespace(layout=_Layout(calls)), SimpleNamespace(scene=scene, engine="SDF_DISPLACE"))
    assert calls == ["device"]
    assert {i.identifier for i in scene.sdf_displace.bl_rna.properties["device"].enum_items} == {
        "embree", "portable", "cuda", "metal"}
    _suzanne_scene(scene)
    scene.sdf_displace.op, scene.sdf_displace.scale, scene.sdf_displace.freq = "fbm", 0.04, 6.0
    scene.sdf_displace.samples = 2
    assert scene.sdf_displace.device == "embree"
    a = _render(scene)
    scene.sdf_displace.device = "portable"
    b = _render(scene)
    ca, cb = a["color"][..., :3], b["color"][..., :3]
    assert np.isfinite(cb).all()
    assert (np.abs(ca - cb).max(axis=-1) <= 1e-3).mean() >= 0.99
    missing = [d for d in ("cuda", "metal") if d not in engine.native().compiled_devices()]
    if missing:
        scene.sdf_displace.device = missing[0]
        with pytest.raises(RuntimeError, match="device '%s'" % missing[0]):
            bpy.ops.render.render()
    scene.sdf_displace.device = "embree"
    assert _render(scene)["color"].shape == a["color"].shape


def test_transparent_film_and_threads(scene):
    _suzanne_scene(scene)
    scene.render.film_transparent = True
    scene.render.threads_mode, scene.render.threads = "FIXED", 1
    scene.sdf_displace.samples = 2
    r = _render(scene)
    exr = _saved_passes(scene)
    a = _channel(exr, "Combined.A")
    assert a.min() == 0.0 and a.max() == 1.0
    g = _channel(exr, "Combined.G")
    assert np.all(np.abs(g[[0, -1]]) < 1e-6) and np.all(a[[0, -1]] == 0.0)  # no background on the film
    assert r["stats"]["samples_done"] == 2


def test_animation_frames(scene):
    _suzanne_scene(scene)
    scene.sdf_displace.samples = 1
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    ob = scene.objects["Suzanne"]
    ob.location = (0.0, 0.0, 0.0)
    ob.keyframe_insert("location", frame=1)
    ob.location = (1.0, 0.0, 0.0)
    ob.keyframe_insert("location", frame=2)
    scene.frame_start, scene.frame_end = 1, 2
    out = tempfile.mkdtemp()
    scene.render.filepath = os.path.join(out, "frame_")
    compat.set_file_format(scene.render.image_settings, "PNG")
    bpy.ops.render.render(animation=True)
    assert sorted(os.listdir(out)) == ["frame_0001.png", "frame_0002.png"]
