"""The exported scene (export.py, taken from a real render's depsgraph) matches Blender's data."""
import math

import bpy
import numpy as np
import pytest
from conftest import add_camera, add_light, add_world

import sdf_displace.engine as engine
from sdf_displace import compat, export


@pytest.fixture
def captured(monkeypatch):
    """Renders the scene and returns the SceneDescription the engine exported."""
    seen = []
    real = export.export_scene

    def spy(depsgraph, **kw):
        desc = real(depsgraph, **kw)
        seen.append((desc, depsgraph.mode))
        return desc

    monkeypatch.setattr(engine.export, "export_scene", spy)

    def render(scene):
        seen.clear()
        bpy.ops.render.render()
        assert len(seen) == 1
        desc, mode = seen[0]
        assert mode == "RENDER"
        return desc

    return render


def _world_points(ob, me):
    co = np.array([v.co[:] for v in me.vertices])
    m = np.array(ob.matrix_world)
    return co @ m[:3, :3].T + m[:3, 3]


def _textured_material(name, w=8, h=4):
    img = bpy.data.images.new(name, w, h)  # 8-bit sRGB
    px = np.zeros((h, w, 4), np.float32)
    px[..., 0] = np.arange(w)[None, :] / (w - 1)  # red grows to the right
    px[..., 1] = np.arange(h)[:, None] / (h - 1)  # green grows upwards (Blender rows go up)
    px[..., 3] = 1.0
    img.pixels.foreach_set(px.ravel())
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = img
    tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = 0.3
    bsdf.inputs["Metallic"].default_value = 0.25
    compat.principled_input(bsdf, "emission").default_value = (1.0, 0.5, 0.0, 1.0)
    bsdf.inputs["Emission Strength"].default_value = 2.0
    return mat, px


def test_modifiers_instances_and_materials(scene, captured):
    scene.sdf_displace.smooth_shading = False  # vertices are then shared exactly as in Blender
    scene.sdf_displace.samples = 1
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    add_camera(scene, (0.0, -20.0, 3.0), (0.0, 0.0, 0.0))
    add_world(scene)
    # A cube with a render-only subdivision and an array: render levels apply.
    bpy.ops.mesh.primitive_cube_add(location=(0.0, 0.0, 0.0))
    cube = bpy.context.object
    arr = cube.modifiers.new("Array", "ARRAY")
    arr.count = 3
    sub = cube.modifiers.new("Subsurf", "SUBSURF")
    sub.levels, sub.render_levels = 0, 2
    mat, _ = _textured_material("Checker")
    cube.data.materials.append(mat)
    # A collection instanced twice, and a hidden object.
    coll = bpy.data.collections.new("Props")
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, location=(0.0, 0.0, 0.0))
    ico = bpy.context.object
    for c in ico.users_collection:
        c.objects.unlink(ico)
    coll.objects.link(ico)
    ico.sdf_displace.displace = False
    for i, loc in enumerate(((3.0, 0.0, 4.0), (-3.0, 1.0, 4.0))):
        empty = bpy.data.objects.new("Instance%d" % i, None)
        empty.instance_type = "COLLECTION"
        empty.instance_collection = coll
        empty.location = loc
        empty.rotation_euler = (0.0, 0.0, 0.5 * i)
        empty.scale = (1.0 + i, 1.0, 1.0)
        scene.collection.objects.link(empty)
    bpy.ops.mesh.primitive_cylinder_add(location=(0.0, 5.0, 0.0))
    bpy.context.object.hide_render = True
    desc = captured(scene)

    # The cube: render-level subdivision (x16 faces) and the array (x3).
    cubes = [m for m in desc["meshes"] if m["object"] == cube.name]
    assert len(cubes) == 1
    dg = bpy.context.evaluated_depsgraph_get()
    sub.levels = 2  # the viewport depsgraph at render levels, to read Blender's own mesh
    dg.update()
    ev = cube.evaluated_get(dg)
    me = ev.to_mesh()
    me.calc_loop_triangles()
    n_vert, n_tri = len(me.vertices), len(me.loop_triangles)
    mc = cubes[0]
    # UVs split vertices only along seams: a subdivided, arrayed cube has some.
    assert n_tri == 6 * 16 * 3 * 2 and len(mc["indices"]) == n_tri
    assert n_vert <= len(mc["positions"]) <= 2 * n_vert
    pts = _world_points(ev, me)
    assert np.allclose(np.sort(np.unique(mc["positions"].round(5), axis=0), axis=0),
                       np.sort(np.unique(pts.round(5), axis=0), axis=0), atol=1e-4)
    ev.to_mesh_clear()
    assert mc["displaced"] and mc["normals"] is None and mc["uvs"] is not None

    # The instances: the ico sphere once, in its own space, drawn by the empties' two
    # transforms (not displaced); without sharing, two world-space copies.
    icos = [m for m in desc["meshes"] if m["object"] == ico.name]
    assert len(icos) == 1 and icos[0]["is_instance"] and not icos[0]["displaced"]
    base = np.array([v.co[:] for v in ico.data.vertices])
    assert len(icos[0]["positions"]) == len(base) == 42
    assert np.allclose(np.sort(icos[0]["positions"], axis=0), np.sort(base, axis=0), atol=1e-6)
    mats = sorted(tuple(np.round(m[:3, 3], 5)) for m in icos[0]["instances"])
    assert mats == [(-3.0, 1.0, 4.0), (3.0, 0.0, 4.0)]
    assert export.triangle_count(desc) == len(mc["indices"]) + 2 * len(icos[0]["indices"])
    apart = export.export_scene(bpy.context.evaluated_depsgraph_get(), smooth_shading=False, share_instances=False)
    copies = [m for m in apart["meshes"] if m["object"] == ico.name]
    assert len(copies) == 2 and not any(m.get("instances") for m in copies)
    for m in copies:
        expect = base @ m["matrix"][:3, :3].T + m["matrix"][:3, 3]
        assert np.allclose(np.sort(m["positions"], axis=0), np.sort(expect, axis=0), atol=1e-5)
    assert not any(m["name"].startswith("Cylinder") for m in desc["meshes"])

    # The textured material: the Principled values and the pixels, top row first.
    m = desc["materials"][mat.name_full]
    assert m["roughness"] == pytest.approx(0.3) and m["metallic"] == pytest.approx(0.25)
    assert m["emission"] == pytest.approx((2.0, 1.0, 0.0))
    tex = m["texture"]["pixels"]
    assert tex.dtype == np.uint8 and tex.shape == (4, 8, 4)
    assert tex[0, :, 1].min() == 255 and tex[-1, :, 1].max() == 0  # Blender's top row is first
    assert tex[:, -1, 0].min() == 255 and tex[:, 0, 0].max() == 0
    assert np.all((mc["uvs"] >= -1e-6) & (mc["uvs"] <= 1.0 + 1e-6))


def test_uvs_are_flipped(scene, captured):
    scene.sdf_displace.samples = 1
    scene.render.resolution_x, scene.render.resolution_y = 16, 16
    add_camera(scene, (0.0, -5.0, 0.0), (0.0, 0.0, 0.0))
    bpy.ops.mesh.primitive_plane_add()
    plane = bpy.context.object
    plane.data.materials.append(_textured_material("T")[0])
    uv = {tuple(np.round(l.co[:2], 4)): tuple(d.uv) for l, d in
          zip((plane.data.vertices[lp.vertex_index] for lp in plane.data.loops), plane.data.uv_layers.active.data)}
    desc = captured(scene)
    mesh = desc["meshes"][0]
    for p, t in zip(mesh["positions"], mesh["uvs"]):
        u, v = uv[tuple(np.round(p[:2], 4))]
        assert t[0] == pytest.approx(u) and t[1] == pytest.approx(1.0 - v)


def test_camera_lights_world_resolution(scene, captured):
    scene.sdf_displace.samples = 1
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 200, 100, 25
    bpy.ops.mesh.primitive_cube_add()
    cam = add_camera(scene, (1.0, -8.0, 2.0), (0.0, 0.0, 0.0), lens=35.0)
    cam.scale = (2.0, 2.0, 2.0)  # scale must not leak into the camera
    cam.data.shift_x, cam.data.shift_y = 0.1, -0.05
    cam.data.clip_start, cam.data.clip_end = 0.5, 50.0
    add_light(scene, "POINT", (0, 0, 4), energy=100.0, shadow_soft_size=0.2, color=(1.0, 0.5, 0.25))
    add_light(scene, "SPOT", (0, -3, 3), energy=500.0, target=(0, 0, 0), spot_size=math.radians(60), spot_blend=0.2)
    add_light(scene, "SUN", (0, 0, 9), energy=2.5, target=(0, 0, 0), angle=math.radians(2.0))
    area = add_light(scene, "AREA", (0, 0, 5), energy=80.0, target=(0, 0, 0), shape="RECTANGLE", size=2.0, size_y=0.5)
    area.scale = (1.0, 2.0, 1.0)
    add_world(scene, (0.1, 0.2, 0.3), 1.5)
    desc = captured(scene)
    assert (desc["width"], desc["height"]) == (50, 25)
    c = desc["camera"]
    m = np.array(cam.matrix_world.normalized())
    assert np.allclose(c["matrix"], m, atol=1e-6)
    assert np.allclose(c["matrix"][:3, :3] @ c["matrix"][:3, :3].T, np.eye(3), atol=1e-6)
    # 35 mm on the 36 mm sensor width across a 2:1 image.
    assert c["tan_half_fov_y"] == pytest.approx(18.0 / 35.0 / 2.0)
    assert (c["shift_x"], c["shift_y"]) == pytest.approx((0.2, -0.1))
    assert (c["clip_near"], c["clip_far"]) == pytest.approx((0.5, 50.0))
    lights = {l["type"]: l for l in desc["lights"]}
    assert lights["POINT"]["intensity"] == pytest.approx(100.0 / (4 * math.pi))
    assert lights["POINT"]["color"] == pytest.approx((1.0, 0.5, 0.25))
    assert lights["POINT"]["radius"] == pytest.approx(0.2) and lights["POINT"]["position"] == pytest.approx((0, 0, 4))
    spot = lights["SPOT"]
    assert spot["intensity"] == pytest.approx(500.0 / (4 * math.pi)) and spot["outer_cone"] == pytest.approx(math.radians(30))
    assert np.allclose(spot["direction"], -np.array([0, -3, 3]) / np.linalg.norm([0, -3, 3]), atol=1e-6)
    assert lights["SUN"]["intensity"] == 2.5 and lights["SUN"]["angle"] == pytest.approx(math.radians(2.0))
    assert np.allclose(lights["SUN"]["direction"], (0, 0, -1), atol=1e-6)
    a = lights["AREA"]
    assert a["area"] == pytest.approx(2.0 * 1.0)  # 2 x 0.5, with the object's Y scale 2
    # Cycles' convention (measured in test_bpy_lights.py): P / (4 A) before Blender 4.0, P / (pi A) since.
    assert a["intensity"] == pytest.approx(80.0 / ((math.pi if bpy.app.version >= (4, 0, 0) else 4.0) * 2.0))
    assert np.allclose(np.cross(a["u_axis"], a["v_axis"]) / np.linalg.norm(np.cross(a["u_axis"], a["v_axis"])),
                       (0, 0, -1), atol=1e-6)  # emits downwards, as Blender's area light
    assert desc["environment"]["color"] == pytest.approx((0.1, 0.2, 0.3))
    assert desc["environment"]["strength"] == pytest.approx(1.5)
