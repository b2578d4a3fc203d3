"""The World as the renderer's environment, checked against Cycles rendering the same World:
an Environment Texture (direction convention, a Mapping node's rotation) and a Sky Texture
(baked by Cycles, then cached). The camera sees only the background, so both renderers show
the environment along the same camera rays."""
import os
import tempfile
import time

import bpy
import numpy as np
import pytest
from conftest import add_camera

import sdf_displace.engine as engine
from sdf_displace import compat, world_bake
from sdf_displace.helpers import imageio


def _gradient_image(w=64, h=32):
    """A float image whose colour tells where it was read: R = u, G = v, B = 1 - u (smooth, so
    the two renderers' texel interpolation barely matters)."""
    img = bpy.data.images.new("Gradient", w, h, float_buffer=True)
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h  # Blender's rows go up
    px = np.zeros((h, w, 4), np.float32)
    px[..., 0] = u[None, :]
    px[..., 1] = v[:, None]
    px[..., 2] = 1.0 - u[None, :]
    px[..., 3] = 1.0
    img.pixels.foreach_set(px.ravel())
    img.pack()
    return img


def _world(scene, build):
    world = bpy.data.worlds.new("World")
    tree = compat.node_tree(world, create=True)
    bg = tree.nodes["Background"]
    build(tree, bg)
    scene.world = world
    return world


def _both(scene):
    """(SDF Displace RGB, Cycles RGB) of the same frame, top row first."""
    scene.render.engine = "SDF_DISPLACE"
    scene.sdf_displace.filter_type, scene.sdf_displace.filter_width = "BOX", 1.0
    scene.sdf_displace.samples = 4
    engine.LAST_RENDER = None
    bpy.ops.render.render()
    ours = engine.LAST_RENDER["color"][..., :3]
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.samples, c.use_denoising, c.use_adaptive_sampling, c.device = 4, False, False, "CPU"
    c.pixel_filter_type, c.filter_width = "BOX", 1.0
    scene.view_settings.view_transform = "Standard"
    bpy.ops.render.render()
    path = os.path.join(tempfile.mkdtemp(), "cycles.exr")
    compat.set_file_format(scene.render.image_settings, "OPEN_EXR")
    scene.render.image_settings.color_depth = "32"
    bpy.data.images["Render Result"].save_render(path, scene=scene)
    exr = imageio.read_exr(path)
    scene.render.engine = "SDF_DISPLACE"
    return ours, np.stack([exr[k] for k in "RGB"], axis=-1)


@pytest.fixture
def sky_view(scene):
    # A wide camera looking along +X, a little up: the centre column of the map and the horizon.
    add_camera(scene, (0.0, 0.0, 0.0), (1.0, 0.3, 0.2), lens=12.0)
    scene.render.resolution_x, scene.render.resolution_y = 48, 32
    return scene


@pytest.mark.parametrize("rotation_z", [0.0, 1.0])
def test_environment_texture_matches_cycles(sky_view, rotation_z):
    image = _gradient_image()

    def build(tree, bg):
        env = tree.nodes.new("ShaderNodeTexEnvironment")
        env.image = image
        tree.links.new(env.outputs["Color"], bg.inputs["Color"])
        bg.inputs["Strength"].default_value = 1.5
        if rotation_z:
            mapping = tree.nodes.new("ShaderNodeMapping")
            mapping.inputs["Rotation"].default_value = (0.0, 0.0, rotation_z)
            coords = tree.nodes.new("ShaderNodeTexCoord")
            tree.links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
            tree.links.new(mapping.outputs["Vector"], env.inputs["Vector"])

    _world(sky_view, build)
    ours, cycles = _both(sky_view)
    assert cycles.max() > 0.5  # the map is there
    # A texel is 1/64 of the width: the colour ramps by 1/64 per texel, 1.5 times.
    assert np.abs(ours - cycles).max() < 0.05, np.abs(ours - cycles).max()


def test_sky_texture_is_baked_by_cycles_and_cached(sky_view, monkeypatch):
    monkeypatch.setattr(world_bake, "SIZE", (256, 128))
    monkeypatch.setattr(world_bake, "cache_dir", lambda: os.path.join(tempfile.gettempdir(), "sdf_sky_test_%d" %
                                                                     os.getpid()))

    def build(tree, bg):
        sky = tree.nodes.new("ShaderNodeTexSky")
        tree.links.new(sky.outputs["Color"], bg.inputs["Color"])
        bg.inputs["Strength"].default_value = 0.5

    world = _world(sky_view, build)
    t0 = time.perf_counter()
    ours, cycles = _both(sky_view)
    first = time.perf_counter() - t0
    assert cycles.mean() > 0.01
    rel = np.abs(ours - cycles).mean() / cycles.mean()
    assert rel < 0.05, rel  # the bake is 256 x 128 texels, looked up per ray
    # The second render reads the cache: no Cycles child (a failing one would raise).
    class BakedAgain(Exception):
        pass

    def no_bake(*args):
        raise BakedAgain()

    monkeypatch.setattr(world_bake, "_bake_to", no_bake)
    engine.LAST_RENDER = None
    bpy.ops.render.render()
    assert np.array_equal(engine.LAST_RENDER["color"][..., :3], ours)
    # A changed sky bakes again.
    compat.node_tree(world).nodes["Background"].inputs["Strength"].default_value = 0.25
    with pytest.raises(BakedAgain):
        world_bake.bake(world)
    print("SKY first render with bake %.2f s" % first)


def test_transparent_film_leaves_out_the_environment_map(sky_view):
    image = _gradient_image()

    def build(tree, bg):
        env = tree.nodes.new("ShaderNodeTexEnvironment")
        env.image = image
        tree.links.new(env.outputs["Color"], bg.inputs["Color"])

    _world(sky_view, build)
    sky_view.render.film_transparent = True
    engine.LAST_RENDER = None
    bpy.ops.render.render()
    path = os.path.join(tempfile.mkdtemp(), "film.exr")
    compat.set_multilayer_exr(sky_view.render.image_settings)
    bpy.data.images["Render Result"].save_render(path, scene=sky_view)
    exr = imageio.read_exr(path)
    combined = np.stack([exr[n] for c in "RGBA" for n in exr if n.endswith("Combined." + c)], axis=-1)
    assert np.all(combined == 0.0)  # nothing but the map in view: an empty, transparent film
    assert engine.LAST_RENDER["color"][..., :3].max() == 0.0
