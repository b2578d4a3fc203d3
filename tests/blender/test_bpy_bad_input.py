"""Bad input through the add-on inside headless Blender: out-of-range settings and
scenes the renderer refuses. Each render must fail with an error that names the
setting (or says what is wrong with the scene), leave the .blend data exactly as
it was, and leave Blender able to render: the script carries on, and a valid
render afterwards succeeds."""
import math

import bpy
import numpy as np
import pytest
from conftest import add_camera, add_light, add_suzanne

import sdf_displace.engine as engine


def _snapshot(scene):
    """Everything a failed render could have changed in the .blend data."""
    snap = {coll: sorted(b.name for b in getattr(bpy.data, coll))
            for coll in ("objects", "meshes", "materials", "lights", "cameras", "images", "worlds",
                         "node_groups", "collections", "textures")}
    for ob in bpy.data.objects:
        # matrix_basis: the stored transform (matrix_world is derived, refreshed by any evaluation).
        snap["object " + ob.name] = (tuple(tuple(row) for row in ob.matrix_basis), ob.data.name if ob.data else None,
                                     [m.name for m in ob.modifiers], ob.hide_render)
    for me in bpy.data.meshes:
        co = np.empty(len(me.vertices) * 3, dtype=np.float32)
        me.vertices.foreach_get("co", co)
        snap["mesh " + me.name] = (len(me.vertices), len(me.polygons), co.tobytes())
    s = scene.sdf_displace
    snap["settings"] = {p.identifier: getattr(s, p.identifier) for p in s.bl_rna.properties
                        if p.identifier != "rna_type"}
    r = scene.render
    snap["render"] = (r.engine, r.resolution_x, r.resolution_y, r.resolution_percentage, r.film_transparent,
                      r.filepath, scene.frame_current, scene.camera.name if scene.camera else None)
    return snap


def _valid_render(scene):
    engine.LAST_RENDER = None
    bpy.ops.render.render()
    r = engine.LAST_RENDER
    assert r is not None and r["color"].shape == (scene.render.resolution_y, scene.render.resolution_x, 4)
    assert np.isfinite(r["color"]).all() and r["color"][..., :3].max() > 0.0
    return r


def _refused(scene, *expected):
    """Renders, expecting an error whose message contains every one of `expected`;
    the data is unchanged and nothing was kept as the last render."""
    before = _snapshot(scene)
    engine.LAST_RENDER = None
    with pytest.raises(RuntimeError) as info:
        bpy.ops.render.render()
    message = str(info.value)
    for part in expected:
        assert part in message, "%r not in %r" % (part, message)
    assert "\n" not in message.strip()
    assert engine.LAST_RENDER is None
    assert _snapshot(scene) == before
    return message


@pytest.fixture
def small(scene):
    add_suzanne(scene)
    add_camera(scene, (0.0, -6.0, 0.3), (0.0, 0.0, 0.0))
    add_light(scene, "SUN", (0, 0, 5), energy=3.0, target=(0.3, 0.6, -1.0))
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.sdf_displace.samples = 1
    return scene


# (setting, value, what the message must contain). Blender's own property limits
# let these through; the renderer's documented ranges do not.
OUT_OF_RANGE = [
    ("freq", 5.0e6, ("displacement freq = 5e+06", "out of range")),
    ("scale", 2.0e6, ("displacement scale = 2e+06", "[0, 1e6]")),
    ("offset", 3.0e6, ("displacement offset = 3e+06", "[0, 1e6]")),
    ("samples", 100000, ("Samples: spp = 100000 is out of range [1, 65536]",)),
    ("time_limit", 2.0e9, ("Time Limit: time_limit = 2e+09 is out of range",)),
]


@pytest.mark.parametrize("name,value,expected", OUT_OF_RANGE, ids=[c[0] for c in OUT_OF_RANGE])
def test_out_of_range_setting_is_named_and_changes_nothing(small, name, value, expected):
    s = small.sdf_displace
    if name == "offset":
        s.use_auto_offset = False
    good = getattr(s, name)
    setattr(s, name, value)
    assert getattr(s, name) == pytest.approx(value)  # Blender kept it: the renderer must refuse it
    _refused(small, *expected)
    setattr(s, name, good)
    _valid_render(small)


def test_resolution_above_the_limit(small):
    small.render.resolution_x, small.render.resolution_y = 16385, 2
    _refused(small, "Resolution X: width = 16385 is out of range [1, 16384]")
    small.render.resolution_x, small.render.resolution_y = 32, 24
    _valid_render(small)


def _mesh_object(scene, name, verts, faces):
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    ob = bpy.data.objects.new(name, me)
    scene.collection.objects.link(ob)
    return ob


@pytest.mark.parametrize("kind", ["collinear", "coincident", "nan"])
def test_mesh_with_no_valid_triangle_is_refused_with_the_reason(scene, kind):
    add_camera(scene, (0.0, -6.0, 0.3), (0.0, 0.0, 0.0))
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.sdf_displace.samples = 1
    verts = {"collinear": [(0, 0, 0), (1, 1, 1), (2, 2, 2), (3, 3, 3)],
             "coincident": [(0.5, 0.5, 0.5)] * 4,
             "nan": [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)]}[kind]
    ob = _mesh_object(scene, "Bad", verts, [(0, 1, 2), (1, 3, 2)])
    if kind == "nan":  # Blender stores NaN coordinates as given
        co = np.array(verts, dtype=np.float32)
        co[:, 0] = math.nan
        ob.data.vertices.foreach_set("co", co.ravel())
    _refused(scene, "SDF Displace:", "non-finite vertices or zero area")
    # Blender still renders: the same scene once the mesh is fixed.
    co = np.array([(-1, 0, -1), (1, 0, -1), (-1, 0, 1), (1, 0, 1)], dtype=np.float32)
    ob.data.vertices.foreach_set("co", co.ravel())
    ob.data.update()
    add_light(scene, "SUN", (0, -5, 0), energy=3.0, target=(0.0, 1.0, 0.0))
    _valid_render(scene)


def test_many_failures_in_a_row_then_a_render(small):
    # Failures must not accumulate state (an unended result, a held module lock).
    s = small.sdf_displace
    for i in range(5):
        s.freq = 5.0e6 + i
        _refused(small, "freq")
    s.property_unset("freq")
    _valid_render(small)


def _missing_image(tmp_path):
    """An image datablock whose file does not exist (as after moving a .blend's textures)."""
    img = bpy.data.images.new("Gone", 4, 4)
    img.source = "FILE"
    img.filepath = str(tmp_path / "gone.png")  # no such file
    img.reload()
    return img


def test_missing_texture_file_is_named(small, tmp_path):
    mat = bpy.data.materials.new("Textured")
    from sdf_displace import compat

    tree = compat.node_tree(mat, create=True)
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = _missing_image(tmp_path)
    tree.links.new(tex.outputs["Color"], tree.nodes["Principled BSDF"].inputs["Base Color"])
    small.objects["Suzanne"].data.materials.append(mat)
    _refused(small, "image 'Gone'", "gone.png")
    small.objects["Suzanne"].data.materials.clear()
    _valid_render(small)


def test_missing_environment_file_is_named(small, tmp_path):
    from conftest import add_world
    from sdf_displace import compat

    world = add_world(small)
    tree = compat.node_tree(world, create=True)
    env = tree.nodes.new("ShaderNodeTexEnvironment")
    env.image = _missing_image(tmp_path)
    tree.links.new(env.outputs["Color"], tree.nodes["Background"].inputs["Color"])
    _refused(small, "image 'Gone'", "gone.png")
    small.world = None
    _valid_render(small)


def test_unsupported_camera_is_named(small):
    from sdf_displace import compat

    cam = small.camera.data
    cam.type = "PANO"
    compat.set_panorama(cam, "FISHEYE_EQUIDISTANT")
    _refused(small, "camera 'Camera'", "fisheye_equidistant panorama")
    cam.type = "PERSP"
    _valid_render(small)


def test_depth_of_field_without_focus_is_named(small):
    cam = small.camera.data
    cam.dof.use_dof, cam.dof.focus_distance = True, 0.0
    _refused(small, "camera 'Camera'", "focus distance")
    cam.dof.use_dof = False
    _valid_render(small)


def test_unsupported_shader_is_reported_once_by_name(small):
    mat = bpy.data.materials.new("Glassy")
    from sdf_displace import compat

    tree = compat.node_tree(mat, create=True)
    glass = tree.nodes.new("ShaderNodeBsdfGlass")
    glass.name = "My Glass"
    out = next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL")
    tree.links.new(glass.outputs[0], out.inputs["Surface"])
    small.objects["Suzanne"].data.materials.append(mat)
    small.objects["Suzanne"].modifiers.new("Array", "ARRAY").count = 3  # the material on three instances
    from sdf_displace import final_render

    reports = []
    original = final_render.FinalRender.warn

    def record(self, text):
        reports.append(text)
        return original(self, text)

    final_render.FinalRender.warn = record
    try:
        _valid_render(small)
    finally:
        final_render.FinalRender.warn = original
    glass_reports = [t for t in reports if "My Glass" in t]
    assert len(glass_reports) == 1 and "ShaderNodeBsdfGlass" in glass_reports[0], reports
