"""Light units: a rough diffuse plane lit by each Blender light type, rendered by SDF Displace
and by Cycles from the same scene, agrees in mean pixel value (helpers/units.py)."""
import math
import os
import tempfile

import bpy
import numpy as np
import pytest
from conftest import add_camera, add_light

import sdf_displace.engine as engine
from sdf_displace import compat
from sdf_displace.helpers import imageio

TOLERANCE = 0.04  # relative; the BRDFs differ slightly (Lambert vs Principled v1's diffuse)


def _plane_scene(scene):
    bpy.ops.mesh.primitive_plane_add(size=20.0)
    plane = bpy.context.object
    plane.sdf_displace.displace = False
    mat = bpy.data.materials.new("Rough")
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    plane.data.materials.append(mat)
    add_camera(scene, (0.0, 0.0, 6.0), (0.0, 0.0, 0.0), lens=50.0)
    scene.render.resolution_x = scene.render.resolution_y = 40
    s = scene.sdf_displace
    s.samples, s.bounces = 32, 1
    c = scene.cycles
    c.samples, c.use_denoising, c.use_adaptive_sampling, c.max_bounces = 32, False, False, 1
    c.pixel_filter_type, c.filter_width = "BOX", 1.0


def _centre_mean(scene, engine_name):
    scene.render.engine = engine_name
    bpy.ops.render.render()
    if engine_name == "SDF_DISPLACE":
        rgb = engine.LAST_RENDER["color"]
    else:
        path = os.path.join(tempfile.mkdtemp(), "cycles.exr")
        compat.set_file_format(scene.render.image_settings, "OPEN_EXR")
        scene.render.image_settings.color_depth = "32"
        bpy.data.images["Render Result"].save_render(path, scene=scene)
        exr = imageio.read_exr(path)
        rgb = np.stack([exr[c] for c in "RGB"], axis=-1)
    return float(rgb[16:24, 16:24, :3].mean())  # the central 0.7 x 0.7 units


LIGHTS = {
    "point": ("POINT", (0, 0, 2), 200.0, None, {"shadow_soft_size": 0.0}),
    "spot": ("SPOT", (0, 0, 2), 200.0, (0, 0, 0), {"spot_size": math.radians(120.0), "spot_blend": 0.0,
                                                   "shadow_soft_size": 0.0}),
    "sun": ("SUN", (0, 0, 5), 3.0, (1.0, 0.5, -2.0), {"angle": 0.0}),
    "area": ("AREA", (0, 0, 2), 100.0, (0, 0, 0), {"shape": "SQUARE", "size": 1.0}),
    "disk": ("AREA", (0, 0, 1.5), 50.0, (0, 0, 0), {"shape": "DISK", "size": 1.0}),
    "area_spread": ("AREA", (0, 0, 2), 100.0, (0, 0, 0), {"shape": "SQUARE", "size": 1.0,
                                                          "spread": math.radians(60.0)}),
}


@pytest.mark.parametrize("name", sorted(LIGHTS))
def test_light_matches_cycles(scene, name):
    _plane_scene(scene)
    kind, loc, energy, target, props = LIGHTS[name]
    add_light(scene, kind, loc, energy=energy, target=target, **props)
    ours = _centre_mean(scene, "SDF_DISPLACE")
    cycles = _centre_mean(scene, "CYCLES")
    print("LIGHT %s: SDF Displace %.4f, Cycles %.4f, ratio %.4f" % (name, ours, cycles, ours / cycles))
    assert cycles > 0.01
    assert ours == pytest.approx(cycles, rel=TOLERANCE)
