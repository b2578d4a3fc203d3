"""Fixtures for the tests that run inside Blender (run_in_blender.py); plain pytest skips them."""
import os
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
CLONE = os.path.normpath(os.path.join(HERE, "..", ".."))
MODELS = os.path.normpath(os.path.join(CLONE, "..", "shared", "data", "models"))
sys.path.insert(0, os.path.join(CLONE, "addon"))

try:
    import bpy
except ImportError:
    bpy = None

collect_ignore = [] if bpy is not None else [f for f in os.listdir(HERE) if f.startswith("test_bpy_")]


def clear_data():
    """An empty scene: every object, mesh, material, light, camera, image and world removed."""
    for coll in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.lights, bpy.data.cameras,
                 bpy.data.images, bpy.data.worlds, bpy.data.collections, bpy.data.node_groups):
        for block in list(coll):
            if getattr(block, "name", "") != "Render Result":
                coll.remove(block)
    scene = bpy.context.scene
    scene.world = None
    scene.render.engine = "SDF_DISPLACE"
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 160, 120, 100
    scene.render.film_transparent = False
    scene.render.use_border = scene.render.use_crop_to_border = False
    while len(scene.view_layers) > 1:
        scene.view_layers.remove(scene.view_layers[-1])
    layer = scene.view_layers[0]
    layer.use_pass_z = layer.use_pass_normal = True  # the passes the tests read back
    for flag in ("use_pass_mist", "use_pass_position", "use_pass_object_index", "use_pass_material_index",
                 "use_pass_emit"):
        setattr(layer, flag, False)
    layer.sdf_displace.use_denoising_passes = False
    scene.render.threads_mode = "AUTO"
    s = scene.sdf_displace
    for prop in ("op", "scale", "freq", "use_auto_offset", "samples", "bounces", "mode", "seed", "cycles_subdivision",
                 "cycles_samples", "cycles_adaptive", "smooth_shading", "time_limit", "filter_type", "filter_width",
                 "exposure", "height_bake_resolution", "compact_shell", "lazy_build"):
        s.property_unset(prop)
    s.samples = 4
    return scene


@pytest.fixture
def scene():
    if bpy is None:
        pytest.skip("needs Blender")
    import sdf_displace.engine as engine

    engine.test_break_hook = None
    yield clear_data()
    engine.test_break_hook = None


def add_camera(scene, location, target, lens=50.0, sensor_fit="AUTO"):
    from mathutils import Vector

    cam = bpy.data.cameras.new("Camera")
    cam.lens = lens
    cam.sensor_fit = sensor_fit
    ob = bpy.data.objects.new("Camera", cam)
    scene.collection.objects.link(ob)
    ob.location = location
    ob.rotation_mode = "QUATERNION"
    ob.rotation_quaternion = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y")
    scene.camera = ob
    return ob


def add_light(scene, kind, location=(0.0, 0.0, 0.0), energy=10.0, target=None, **props):
    from mathutils import Vector

    light = bpy.data.lights.new(kind.title(), kind)
    light.energy = energy
    for k, v in props.items():
        setattr(light, k, v)
    ob = bpy.data.objects.new(light.name, light)
    scene.collection.objects.link(ob)
    ob.location = location
    if target is not None:
        ob.rotation_mode = "QUATERNION"
        ob.rotation_quaternion = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y")
    return ob


def add_world(scene, color=(0.3, 0.3, 0.3), strength=1.0):
    world = bpy.data.worlds.new("World")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = tuple(color) + (1.0,)
    bg.inputs["Strength"].default_value = strength
    scene.world = world
    return world


def add_suzanne(scene, location=(0.0, 0.0, 0.0)):
    bpy.ops.mesh.primitive_monkey_add(location=location)
    return bpy.context.object


def blender_command(script, args=(), blend=None):
    """The command line that runs `script` in a fresh background Blender of the version running the
    tests: the binary (`blender -b ... --python SCRIPT -- ARGS`), or, for Blender as a Python
    module, this interpreter (`python SCRIPT -- ARGS`; the script opens `blend` itself)."""
    if bpy.app.binary_path:
        cmd = [bpy.app.binary_path, "-b", "--factory-startup"] + ([blend] if blend else [])
        return cmd + ["--python-exit-code", "1", "--python", script, "--"] + list(args)
    if blend:
        raise ValueError("blender_command: as a module, the script opens %s itself" % blend)
    return [sys.executable, script, "--"] + list(args)


def render(scene):
    """bpy.ops.render.render() of `scene`; the engine's arrays of it (engine.LAST_RENDER)."""
    import sdf_displace.engine as engine

    engine.LAST_RENDER = None
    bpy.ops.render.render(scene=scene.name)
    assert engine.LAST_RENDER is not None
    return engine.LAST_RENDER


def saved_result(scene):
    """The Render Result as Blender writes it (File > Save, save_render) to a multilayer EXR,
    read back: {"<layer>.<pass>.<channel>": (H, W) array}."""
    import tempfile

    from sdf_displace import compat
    from sdf_displace.helpers import imageio

    path = os.path.join(tempfile.mkdtemp(), "result.exr")
    compat.set_multilayer_exr(scene.render.image_settings)
    bpy.data.images["Render Result"].save_render(path, scene=scene)
    return imageio.read_exr(path)
