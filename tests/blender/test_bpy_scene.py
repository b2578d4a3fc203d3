"""Scene coverage: the render passes (from the saved multilayer file, as the compositor and
File Output see them), orthographic and depth-of-field cameras, light node strength, object
ray visibility and holdout. Expectations are analytic (a plane at a known place) or ratios
between renders of the same scene."""

import bpy
import numpy as np
import pytest
from conftest import add_camera, add_light, add_world
from conftest import render as _render
from conftest import saved_result as _saved

from sdf_displace import compat


def _pass(exr, name, channels):
    out = []
    for c in channels:
        names = [n for n in exr if n.endswith(".%s.%s" % (name, c))]
        assert names, "no %s.%s in %s" % (name, c, sorted(exr))
        out.append(exr[names[0]])
    return np.stack(out, axis=-1)


def _plane(scene, size=4.0, location=(0.0, 0.0, 0.0), name=None, material=None):
    bpy.ops.mesh.primitive_plane_add(size=size, location=location)
    ob = bpy.context.object
    if name:
        ob.name = name
    ob.sdf_displace.displace = False
    if material is not None:
        ob.data.materials.append(material)
    return ob


def _principled(name, base=(0.8, 0.8, 0.8), emission=(0.0, 0.0, 0.0), strength=0.0):
    mat = bpy.data.materials.new(name)
    bsdf = compat.node_tree(mat, create=True).nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = tuple(base) + (1.0,)
    bsdf.inputs["Roughness"].default_value = 1.0
    compat.principled_input(bsdf, "emission").default_value = tuple(emission) + (1.0,)
    bsdf.inputs["Emission Strength"].default_value = strength
    return mat


def test_every_pass_from_the_kernel(scene):
    mat = _principled("Tagged", base=(0.3, 0.5, 0.7), emission=(0.2, 0.1, 0.0), strength=2.0)
    mat.pass_index = 7
    plane = _plane(scene, size=2.0, material=mat)
    plane.pass_index = 3
    add_camera(scene, (0.0, 0.0, 5.0), (0.0, 0.0, 0.0), lens=50.0)  # the view is 3.6 wide at 5, the plane 2
    world = add_world(scene, (0.1, 0.1, 0.1))
    world.mist_settings.start, world.mist_settings.depth, world.mist_settings.falloff = 1.0, 8.0, "QUADRATIC"
    layer = scene.view_layers[0]
    for flag in ("use_pass_z", "use_pass_mist", "use_pass_position", "use_pass_normal", "use_pass_object_index",
                 "use_pass_material_index", "use_pass_emit"):
        setattr(layer, flag, True)
    layer.sdf_displace.use_denoising_passes = True
    scene.render.resolution_x, scene.render.resolution_y = 64, 48
    scene.sdf_displace.filter_type, scene.sdf_displace.filter_width = "BOX", 1.0
    _render(scene)
    exr = _saved(scene)
    c = (slice(20, 28), slice(28, 36))  # the centre: the plane (it spans x, y in [-1, 1], 5 away)
    corner = (slice(0, 2), slice(0, 2))  # the world
    pos = _pass(exr, "Position", "XYZ")
    assert np.allclose(pos[c][..., 2], 0.0, atol=1e-4) and np.abs(pos[c][..., :2]).max() < 0.4
    assert np.allclose(_pass(exr, "IndexOB", "X")[c], 3.0) and np.all(_pass(exr, "IndexOB", "X")[corner] == 0.0)
    assert np.allclose(_pass(exr, "IndexMA", "X")[c], 7.0)
    # The packed primitive stores colours compactly (emission as half floats, base colour in
    # 8 bits): 3 and 2 significant digits.
    assert np.allclose(_pass(exr, "Emit", "RGB")[c], (0.4, 0.2, 0.0), rtol=2e-3)
    assert np.allclose(_pass(exr, "Denoising Albedo", "RGB")[c], (0.3, 0.5, 0.7), atol=5e-3)
    assert np.allclose(_pass(exr, "Denoising Normal", "XYZ")[c], (0.0, 0.0, 1.0), atol=1e-4)
    assert np.allclose(_pass(exr, "Normal", "XYZ")[c], (0.0, 0.0, 1.0), atol=1e-4)
    assert np.allclose(_pass(exr, "Depth", "Z")[c], 5.0, rtol=1e-3)
    # Mist: ((distance - start) / depth)^2; the central pixels' rays are within 1 degree of
    # the axis (distance 5 to 5.001), 1 where nothing is hit.
    mist = _pass(exr, "Mist", "Z")
    assert np.allclose(mist[c], ((5.0 - 1.0) / 8.0) ** 2, atol=2e-3) and np.all(mist[corner] == 1.0)


def test_orthographic_camera_spans_its_scale(scene):
    _plane(scene, size=2.0)
    cam = add_camera(scene, (0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    cam.data.type, cam.data.ortho_scale = "ORTHO", 4.0  # 4 units across the wider side
    add_world(scene, (0.0, 0.0, 0.0))
    scene.render.resolution_x, scene.render.resolution_y = 80, 40
    cover = _render(scene)["color"][..., 3] > 0.5
    cols, rows = np.nonzero(cover.any(axis=0))[0], np.nonzero(cover.any(axis=1))[0]
    assert cols.min() == 20 and cols.max() == 59  # 2 of 4 units: the middle 40 of 80 columns
    assert rows.min() == 0 and rows.max() == 39  # the view is 2 high: the plane fills it


def _edge_width(row):
    """Pixels over which a dark-to-bright edge goes from 10 % to 90 %."""
    lo, hi = row.min(), row.max()
    t = (row - lo) / max(hi - lo, 1e-9)
    return float(np.argmax(t > 0.9) - np.argmax(t > 0.1))


def test_depth_of_field_blurs_what_is_out_of_focus(scene):
    _plane(scene, size=4.0, location=(1.0, 0.0, 0.0), material=_principled("White", emission=(1, 1, 1), strength=1.0))
    cam = add_camera(scene, (0.0, 0.0, 5.0), (0.0, 0.0, 0.0), lens=50.0)
    add_world(scene, (0.0, 0.0, 0.0))
    scene.render.resolution_x, scene.render.resolution_y = 96, 16
    scene.sdf_displace.samples, scene.sdf_displace.bounces = 64, 0
    scene.sdf_displace.filter_type, scene.sdf_displace.filter_width = "BOX", 1.0
    dof = cam.data.dof
    dof.use_dof, dof.focus_distance, dof.aperture_fstop = True, 5.0, 0.2
    sharp = _edge_width(_render(scene)["color"][8, :, 0])
    dof.focus_distance = 2.5
    blurred = _edge_width(_render(scene)["color"][8, :, 0])
    # Aperture radius 50 mm / (2 x 0.2) = 0.125; focused at 2.5, a point at 5 blurs to a disk
    # 2 x 0.125 x (5 - 2.5) / 2.5 = 0.25 wide there: 6.7 pixels of the 3.6-unit wide view. A
    # disk's 10-90 % edge spans about 0.7 of its diameter.
    assert sharp <= 2.0, sharp
    assert 0.4 * 6.7 <= blurred <= 1.1 * 6.7, blurred


def test_light_node_strength_scales_the_light(scene):
    _plane(scene, size=10.0)
    add_camera(scene, (0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    light = add_light(scene, "POINT", (0.0, 0.0, 2.0), energy=100.0).data
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    tree = compat.node_tree(light, create=True)
    emission = next(n for n in tree.nodes if n.type == "EMISSION")
    once = _render(scene)["color"][..., :3].copy()
    emission.inputs["Strength"].default_value = 3.0
    emission.inputs["Color"].default_value = (1.0, 0.5, 1.0, 1.0)
    thrice = _render(scene)["color"][..., :3]
    assert np.allclose(thrice, once * np.array([3.0, 1.5, 3.0], np.float32), rtol=1e-4, atol=1e-7)


def test_ray_visibility_and_holdout(scene):
    _plane(scene, size=20.0, name="Floor")
    blocker = _plane(scene, size=1.0, location=(0.0, 0.0, 1.0), name="Blocker")
    add_camera(scene, (0.0, -0.01, 8.0), (0.0, 0.0, 0.0))
    add_light(scene, "SUN", (0, 0, 5), energy=3.0, angle=0.0)  # straight down: the shadow under it
    scene.render.resolution_x, scene.render.resolution_y = 48, 48
    scene.sdf_displace.bounces = 1  # direct light only: the blocker reflects nothing onto the floor
    centre = (slice(22, 26), slice(22, 26))

    def looks():
        img = _render(scene)["color"]
        return img[centre][..., :3].mean(), img[centre][..., 3].min()

    blocker.hide_render = True
    floor, _ = looks()  # the lit floor, seen where the blocker would be
    blocker.hide_render = False
    blocker.visible_camera = False  # the camera sees the floor in its shadow
    shadowed, alpha = looks()
    assert floor > 0.5 and shadowed == 0.0 and alpha == 1.0
    blocker.visible_shadow = False  # no shadow either
    lit, _ = looks()
    assert lit == pytest.approx(floor, rel=1e-6)
    blocker.visible_camera, blocker.visible_shadow, blocker.is_holdout = True, True, True
    img = _render(scene)["color"]
    assert np.all(img[centre] == 0.0)  # a hole in the film: no colour, no alpha
