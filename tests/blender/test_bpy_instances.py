"""Blender's instances through the add-on: a collection instanced by empties (turned, scaled,
mirrored) and a linked duplicate are exported once, in object space, with their matrices, and
render as the same scene exported copy by copy (share_instances=False), with a material's true
displacement (object space: it moves and scales with each instance) and without."""
import bpy
import numpy as np
import pytest
from conftest import add_camera, add_light

import sdf_displace.engine as engine
from sdf_displace import compat, export, scene_build


def _height_material():
    """Object-space true displacement from a float image: ripples across the UV square."""
    w = h = 32
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    values = 0.5 + 0.5 * np.sin(x * 0.6) * np.cos(y * 0.4)
    img = bpy.data.images.new("Ripples", w, h, float_buffer=True, alpha=True)
    img.colorspace_settings.name = "Non-Color"
    px = np.ones((h, w, 4), np.float32)
    px[..., 0] = px[..., 1] = px[..., 2] = values
    img.pixels.foreach_set(px.ravel())
    img.pack()
    mat = bpy.data.materials.new("Rippled")
    tree = compat.node_tree(mat, create=True)
    out = next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL")
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = img
    disp = tree.nodes.new("ShaderNodeDisplacement")
    disp.inputs["Midlevel"].default_value = 0.5
    disp.inputs["Scale"].default_value = 0.08
    tree.links.new(tex.outputs["Color"], disp.inputs["Height"])
    tree.links.new(disp.outputs["Displacement"], out.inputs["Displacement"])
    compat.set_displacement_method(mat, "DISPLACEMENT")
    return mat


def _setup(scene, displaced):
    scene.sdf_displace.op = "none"
    scene.render.resolution_x, scene.render.resolution_y = 96, 64
    add_camera(scene, (0.5, -9.0, 6.0), (0.0, 0.0, 0.3))
    add_light(scene, "SUN", (0.0, 0.0, 5.0), energy=3.0, target=(0.3, 0.2, 0.0))
    bpy.ops.mesh.primitive_plane_add(size=40.0, location=(0.0, 0.0, -1.0))
    bpy.context.object.sdf_displace.displace = False
    coll = bpy.data.collections.new("Props")
    bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, location=(0.0, 0.0, 0.0))
    ball = bpy.context.object
    for c in ball.users_collection:
        c.objects.unlink(ball)
    coll.objects.link(ball)
    if displaced:
        ball.data.materials.append(_height_material())
    else:
        ball.sdf_displace.displace = False
    for i, (loc, rot, scale) in enumerate((((-2.5, 0.0, 0.0), 0.0, (0.8, 0.8, 0.8)),
                                           ((0.0, 0.5, 0.0), 0.7, (1.0, 1.0, 1.0)),
                                           ((2.5, 0.0, 0.2), -0.4, (-1.0, 1.0, 1.0)))):
        empty = bpy.data.objects.new("Instance%d" % i, None)
        empty.instance_type = "COLLECTION"
        empty.instance_collection = coll
        empty.location = loc
        empty.rotation_euler = (0.3 * i, 0.0, rot)
        empty.scale = scale
        scene.collection.objects.link(empty)
    # A linked duplicate of a visible object: the same mesh data at another place.
    bpy.ops.mesh.primitive_monkey_add(location=(-1.2, 2.5, 0.0))
    monkey = bpy.context.object
    monkey.sdf_displace.displace = False
    twin = monkey.copy()
    twin.location = (1.4, 2.8, 0.3)
    twin.rotation_euler = (0.0, 0.0, 1.1)
    scene.collection.objects.link(twin)
    return ball, (monkey.name, twin.name)


def _render(sd, desc, mode):
    scene = scene_build.build_scene(sd, desc)
    settings = sd.RenderSettings(width=desc["width"], height=desc["height"], spp=2, bounces=1, mode=mode)
    space = "surface" if desc["surface_displacement"] else "world"
    return sd.render(scene, settings, sd.Displacement(op="none", space=space))


@pytest.mark.parametrize("displaced", [False, True], ids=["plain", "height_map"])
def test_instances_render_as_their_copies(scene, displaced):
    ball, monkey_names = _setup(scene, displaced)
    dg = bpy.context.evaluated_depsgraph_get()
    shared = export.export_scene(dg)
    apart = export.export_scene(dg, share_instances=False)
    balls = [m for m in shared["meshes"] if m["object"] == ball.name]
    monkeys = [m for m in shared["meshes"] if m["object"] in monkey_names]
    assert len(balls) == 1 and len(balls[0]["instances"]) == 3
    assert len(monkeys) == 1 and len(monkeys[0]["instances"]) == 2
    assert len([m for m in apart["meshes"] if m["object"] == ball.name]) == 3
    assert export.triangle_count(shared) == export.triangle_count(apart)
    assert shared["surface_displacement"] == displaced
    sd = engine.native()
    mode = "sdf" if displaced else "triangles"
    a, b = _render(sd, shared, mode), _render(sd, apart, mode)
    hit = np.isfinite(b.depth)
    assert hit.all()  # the floor fills the view
    # Round-off may move a silhouette pixel; the surface is the same.
    close = np.abs(a.depth - b.depth) <= 1e-3 * b.depth
    assert close.mean() > 0.995, close.mean()
    on_props = b.normal[..., 2] < 0.99  # not the floor
    assert on_props.sum() > 800, on_props.sum()
    assert np.abs(a.color[..., :3] - b.color[..., :3]).mean() < 0.02 * b.color[..., :3].mean()
    if displaced:
        # The map moves the surface: the plain copies' depth differs.
        ball.data.materials.clear()
        plain = _render(sd, export.export_scene(bpy.context.evaluated_depsgraph_get()), "triangles")
        assert (np.abs(plain.depth - b.depth) > 1e-3 * b.depth).sum() > 100
