"""Materials' true displacement (Material Output > Displacement) as surface-space height maps:
an Image Texture's pixels, midlevel and scale as the node has them; any other tree baked by
Cycles and matching the tree evaluated here by hand; the bake cached; Bump giving no
displacement; a mesh without UVs refused by name; and, rendered, a displaced material moving
the surface where the map says."""
import os
import tempfile

import bpy
import numpy as np
import pytest
from conftest import add_camera, add_light, render

from sdf_displace import compat, comparison, cycles_setup, export, height_bake
from sdf_displace.helpers import imageio

MID, SCALE = 0.3, 0.07


@pytest.fixture
def fresh_cache(monkeypatch):
    monkeypatch.setenv("SDF_DISPLACE_HEIGHT_CACHE", tempfile.mkdtemp(prefix="sdf_height_test_"))


def _plane(scene, size=2.0, name="Plane"):
    bpy.ops.mesh.primitive_plane_add(size=size)  # UVs 0..1 over the square
    ob = bpy.context.object
    ob.name = name
    return ob


def _displaced_material(height_link, method="DISPLACEMENT", midlevel=MID, scale=SCALE, name="Displaced"):
    """A material whose Displacement node's Height comes from height_link(tree) (a socket)."""
    mat = bpy.data.materials.new(name)
    tree = compat.node_tree(mat, create=True)
    out = next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL")
    disp = tree.nodes.new("ShaderNodeDisplacement")
    disp.inputs["Midlevel"].default_value = midlevel
    disp.inputs["Scale"].default_value = scale
    tree.links.new(height_link(tree), disp.inputs["Height"])
    tree.links.new(disp.outputs["Displacement"], out.inputs["Displacement"])
    compat.set_displacement_method(mat, method)
    return mat


def _image_link(image, output="Color"):
    def link(tree):
        tex = tree.nodes.new("ShaderNodeTexImage")
        tex.image = image
        return tex.outputs[output]
    return link


def _pattern(w=24, h=16):
    """Heights that tell rows and columns apart, bottom row first (Blender's order)."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    return (0.1 + 0.8 * (x / (w - 1)) * (0.3 + 0.7 * y / (h - 1))).astype(np.float32)


def _float_image(values, name="Height"):
    h, w = values.shape
    img = bpy.data.images.new(name, w, h, float_buffer=True, alpha=True)
    img.colorspace_settings.name = "Non-Color"
    px = np.ones((h, w, 4), np.float32)
    px[..., 0] = px[..., 1] = px[..., 2] = values
    img.pixels.foreach_set(px.ravel())
    img.pack()
    return img


def _export(scene):
    return export.export_scene(bpy.context.evaluated_depsgraph_get())


def _heights(desc):
    return {k: m["height"] for k, m in desc["materials"].items() if m["height"] is not None}


def _setup_view(scene):
    scene.sdf_displace.op = "none"  # no world-space operator: only materials displace
    add_camera(scene, (0.0, 0.0, 4.0), (0.0, 0.0, 0.0), lens=50.0)
    add_light(scene, "SUN", (0.0, 0.0, 5.0), energy=3.0, target=(0.0, 0.0, 0.0))


def test_image_height_is_the_image(scene):
    _setup_view(scene)
    ob = _plane(scene)
    values = _pattern()
    ob.data.materials.append(_displaced_material(_image_link(_float_image(values))))
    desc = _export(scene)
    maps = _heights(desc)
    assert list(maps) == ["Displaced"] and desc["surface_displacement"]
    h = maps["Displaced"]
    assert h["midlevel"] == pytest.approx(MID) and h["scale"] == pytest.approx(SCALE) and h["space"] == "OBJECT"
    # The pixels as written, top row first.
    np.testing.assert_array_equal(h["pixels"], values[::-1])
    assert desc["meshes"][0]["displaced"] and desc["meshes"][0]["materials"] == ["Displaced"]


def test_byte_srgb_image_is_decoded_and_object_scale_applied(scene):
    _setup_view(scene)
    ob = _plane(scene)
    ob.scale = (2.0, 2.0, 2.0)
    w, h = 8, 4
    codes = (np.arange(w * h).reshape(h, w) * 7 % 256).astype(np.float32)
    img = bpy.data.images.new("Bytes", w, h, alpha=False, float_buffer=False)
    img.colorspace_settings.name = "sRGB"
    px = np.ones((h, w, 4), np.float32)
    px[..., 0] = codes / 255.0            # R
    px[..., 1] = (255 - codes) / 255.0    # G
    px[..., 2] = 0.5                      # B
    img.pixels.foreach_set(px.ravel())
    ob.data.materials.append(_displaced_material(_image_link(img)))
    desc = _export(scene)
    (key, got), = _heights(desc).items()

    def lin(c):  # IEC 61966-2-1
        return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    r, g, b = (lin(np.round(px[..., i] * 255.0) / 255.0) for i in range(3))
    expected = (0.2126 * r + 0.7152 * g + 0.0722 * b)[::-1]
    np.testing.assert_allclose(got["pixels"], expected, atol=2e-6)
    assert got["scale"] == pytest.approx(2.0 * SCALE) and got["node_scale"] == pytest.approx(SCALE)
    assert "x2" in key


def _procedural_link(tree):
    """Height = 0.25 + 0.5 u + 0.2 v^2 from the UV map, in Math nodes."""
    coord = tree.nodes.new("ShaderNodeTexCoord")
    sep = tree.nodes.new("ShaderNodeSeparateXYZ")
    tree.links.new(coord.outputs["UV"], sep.inputs[0])

    def math(op, a, b):
        return cycles_setup.math_node(tree, op, a, b)
    vv = math("MULTIPLY", sep.outputs["Y"], sep.outputs["Y"])
    return math("ADD", math("ADD", math("MULTIPLY", sep.outputs["X"], 0.5), math("MULTIPLY", vv, 0.2)), 0.25)


def _analytic(res):
    c = (np.arange(res) + 0.5) / res
    u = c[None, :]
    v = (1.0 - c)[:, None]  # top row first: row 0 is v near 1
    return 0.25 + 0.5 * u + 0.2 * v * v


def test_procedural_height_is_baked_and_cached(scene, fresh_cache):
    _setup_view(scene)
    ob = _plane(scene)
    mat = _displaced_material(_procedural_link)
    ob.data.materials.append(mat)
    scene.sdf_displace.height_bake_resolution = 32
    before = height_bake.bake_count
    desc = _export(scene)
    assert height_bake.bake_count == before + 1
    (key, h), = _heights(desc).items()
    assert key.startswith("Displaced [") and h["kind"] == "bake"
    assert h["pixels"].shape == (32, 32)
    np.testing.assert_allclose(h["pixels"], _analytic(32), atol=1e-4)
    # The second export reads the cache: no bake, the same map.
    again = _heights(_export(scene))[key]
    assert height_bake.bake_count == before + 1
    np.testing.assert_array_equal(again["pixels"], h["pixels"])
    # A new Scale or surface colour is not a new map: no bake.
    tree = compat.node_tree(mat)
    next(n for n in tree.nodes if n.type == "DISPLACEMENT").inputs["Scale"].default_value = 3.0 * SCALE
    rescaled = _heights(_export(scene))[key]
    assert height_bake.bake_count == before + 1 and rescaled["scale"] == pytest.approx(3.0 * SCALE)
    # A changed Height tree bakes again.
    add = next(n for n in compat.node_tree(mat).nodes if n.type == "MATH" and n.inputs[1].default_value == 0.25)
    add.inputs[1].default_value = 0.5
    changed = _heights(_export(scene))[key]
    assert height_bake.bake_count == before + 2
    np.testing.assert_allclose(changed["pixels"], _analytic(32) + 0.25, atol=1e-4)


def test_bake_wraps_uvs_outside_the_unit_square(scene, fresh_cache):
    """UVs one tile to the right (u in [1, 2], as some glTF files have them): the renderer repeats
    the map, so the bake must fill the texels of u - 1 with the tree evaluated at u."""
    _setup_view(scene)
    ob = _plane(scene)
    uv = np.empty(len(ob.data.loops) * 2, np.float32)
    ob.data.uv_layers[0].data.foreach_get("uv", uv)
    uv[0::2] += 1.0
    ob.data.uv_layers[0].data.foreach_set("uv", uv)
    ob.data.materials.append(_displaced_material(_procedural_link))
    scene.sdf_displace.height_bake_resolution = 32
    (h,) = _heights(_export(scene)).values()
    np.testing.assert_allclose(h["pixels"], _analytic(32) + 0.5, atol=1e-4)


def test_bump_gives_no_displacement(scene):
    _setup_view(scene)
    ob = _plane(scene)
    ob.data.materials.append(_displaced_material(_image_link(_float_image(_pattern())), method="BUMP"))
    desc = _export(scene)
    assert _heights(desc) == {} and not desc["surface_displacement"]
    assert any("Bump" in w and "undisplaced" in w for w in desc["warnings"])


def test_mesh_without_uvs_is_refused_by_name(scene):
    _setup_view(scene)
    me = bpy.data.meshes.new("NoUVMesh")
    me.from_pydata([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [], [(0, 1, 2, 3)])
    ob = bpy.data.objects.new("NoUVObject", me)
    scene.collection.objects.link(ob)
    mat = _displaced_material(_image_link(_float_image(_pattern())), name="NeedsUVs")
    me.materials.append(mat)
    with pytest.raises(RuntimeError) as err:
        bpy.ops.render.render()
    msg = str(err.value)
    assert "NoUVMesh" in msg and "NeedsUVs" in msg and "UV" in msg
    compat.set_displacement_method(mat, "BUMP")  # Blender survived: the next render works
    assert render(scene)["color"].shape[:2] == (120, 160)


def test_cycles_gets_the_same_height_map(scene):
    """The comparison's Cycles side reads the map SDF Displace rendered: the EXR written for the
    child, loaded by Blender as Cycles will read it, holds exactly those heights."""
    values = _pattern()[::-1].copy()  # top row first, as the renderer takes it
    folder = tempfile.mkdtemp()
    entries = comparison.write_height_maps({"M": {"pixels": values, "material": "M", "object": "O",
                                                  "kind": "image", "midlevel": MID, "node_scale": SCALE,
                                                  "scale": SCALE, "space": "OBJECT"}}, folder)
    (entry,) = entries
    img = bpy.data.images.load(entry["exr"])
    img.colorspace_settings.name = "Non-Color"
    w, h = img.size
    px = np.empty(w * h * 4, np.float32)
    img.pixels.foreach_get(px)
    np.testing.assert_array_equal(px.reshape(h, w, 4)[::-1, :, 0], values)
    assert imageio.read_exr(entry["exr"])["R"].shape == values.shape
    mat = bpy.data.materials.new("M")
    cycles_setup.add_height_displacement(mat, entry["exr"], MID, SCALE, "OBJECT")
    tree = compat.node_tree(mat)
    disp = next(n for n in tree.nodes if n.type == "DISPLACEMENT")
    assert disp.inputs["Midlevel"].default_value == pytest.approx(MID)
    assert disp.inputs["Scale"].default_value == pytest.approx(SCALE)
    assert disp.inputs["Height"].links[0].from_node.image.colorspace_settings.name == "Non-Color"
    assert compat.displacement_method(mat) == "DISPLACEMENT"


def _bump(res=64):
    """A smooth bump in the middle of the UV square, 0 at its border; top row first = bottom
    row first (symmetric)."""
    c = (np.arange(res) + 0.5) / res
    return np.exp(-((c[None, :] - 0.5) ** 2 + (c[:, None] - 0.5) ** 2) / 0.02).astype(np.float32)


def test_bump_renders_as_undisplaced(scene):
    _setup_view(scene)
    ob = _plane(scene)
    mat = _displaced_material(_image_link(_float_image(_bump())), method="BUMP", midlevel=0.0, scale=0.2)
    ob.data.materials.append(mat)
    bump = render(scene)["depth"]
    tree = compat.node_tree(mat)
    out = next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL")
    tree.links.remove(out.inputs["Displacement"].links[0])
    plain = render(scene)["depth"]
    np.testing.assert_array_equal(bump, plain)


def test_displaced_material_moves_the_surface(scene):
    """Camera 4 units above a plane; a bump of height 1 at the centre, midlevel 0, scale 0.2:
    the centre comes 0.2 closer, the border (height ~0) stays; undisplaced everything is at 4."""
    _setup_view(scene)
    ob = _plane(scene)
    mat = _displaced_material(_image_link(_float_image(_bump())), midlevel=0.0, scale=0.2)
    ob.data.materials.append(mat)
    displaced = render(scene)["depth"]
    compat.set_displacement_method(mat, "BUMP")
    plain = render(scene)["depth"]
    h, w = plain.shape
    centre = (h // 2, w // 2)
    assert plain[centre] == pytest.approx(4.0, abs=1e-3)
    assert displaced[centre] == pytest.approx(4.0 - 0.2, abs=4e-3)
    # The view is 2 * 4 * 18 / 50 = 2.88 units wide: x = 0.94 (u = 0.97, height 2e-5) is at 65 % of
    # the half width, where the surface has not moved.
    edge = (h // 2, int(round(w * 0.5 + 0.65 * w * 0.5)))
    moved = np.abs(displaced - plain)
    assert moved[edge] < 1e-3 and plain[edge] == pytest.approx(4.0, abs=3e-3)  # the depth pass averages over the pixel
    hit = np.isfinite(plain) & (plain < 100)
    assert np.count_nonzero(moved[hit] > 1e-3) < 0.5 * np.count_nonzero(hit)  # the bump, not the whole plane


def test_viewport_rebuilds_on_a_displacement_edit(scene):
    from sdf_displace import viewport_updates as updates

    _setup_view(scene)
    ob = _plane(scene)
    mat = _displaced_material(_image_link(_float_image(_pattern())))
    ob.data.materials.append(mat)
    before = updates.objects_key(bpy.context.evaluated_depsgraph_get())
    disp = next(n for n in compat.node_tree(mat).nodes if n.type == "DISPLACEMENT")
    disp.inputs["Scale"].default_value = 2.0 * SCALE
    assert updates.objects_key(bpy.context.evaluated_depsgraph_get()) != before
    compat.set_displacement_method(mat, "BUMP")
    bumped = updates.objects_key(bpy.context.evaluated_depsgraph_get())
    disp.inputs["Scale"].default_value = 3.0 * SCALE  # Bump: not a true displacement, nothing to rebuild
    assert updates.objects_key(bpy.context.evaluated_depsgraph_get()) == bumped


def _cycles_depth(scene):
    path = os.path.join(tempfile.mkdtemp(), "cycles.exr")
    compat.set_multilayer_exr(scene.render.image_settings)
    bpy.data.images["Render Result"].save_render(path, scene=scene)
    exr = imageio.read_exr(path)
    return exr[next(k for k in exr if k.endswith(".Depth.Z"))]


@pytest.mark.parametrize("interpolated", [False, True])
def test_cycles_side_displaces_by_the_same_map(scene, interpolated):
    """The comparison's Cycles set-up (cycles_setup.displace_objects with the maps SDF Displace
    rendered) on the bump plane: Cycles' surface comes 0.2 closer at the centre, not at the border,
    with its Displacement node or along the interpolated base normals (Vector Displacement)."""

    _setup_view(scene)
    ob = _plane(scene)
    ob.data.materials.append(bpy.data.materials.new("Plain"))
    maps = {"Plain": {"pixels": _bump(), "material": "Plain", "object": ob.name, "kind": "image",
                      "midlevel": 0.0, "node_scale": 0.2, "scale": 0.2, "space": "OBJECT"}}
    cfg = {"samples": 1, "seed": 0, "bounces": 1, "subdivision": 6, "subdivision_type": "SIMPLE",
           "height_maps": comparison.write_height_maps(maps, tempfile.mkdtemp()), "displacement": {},
           "interpolated_normals": interpolated}
    cycles_setup.configure_render(scene, cfg)
    cycles_setup.displace_objects(scene, [ob.name], cfg)
    assert [m.type for m in ob.modifiers] == ["TRIANGULATE", "SUBSURF"]
    kinds = {n.type for n in compat.node_tree(ob.material_slots[0].material).nodes}
    assert ("VECTOR_DISPLACEMENT" in kinds) == interpolated and ("DISPLACEMENT" in kinds) != interpolated
    bpy.ops.render.render()
    depth = _cycles_depth(scene)
    h, w = depth.shape
    assert depth[h // 2, w // 2] == pytest.approx(3.8, abs=4e-3)
    assert depth[h // 2, int(round(w * 0.5 + 0.65 * w * 0.5))] == pytest.approx(4.0, abs=1e-3)
    scene.render.engine = "SDF_DISPLACE"


def test_compare_operator_with_material_displacement(scene):
    """Compare with Cycles on the bump plane: both renderers displace by one map, so the
    geometry agrees closely (a plane, 8 samples; the targets of the real models are looser)."""
    _setup_view(scene)
    # A quarter pixel off centre: the plane's edges would otherwise halve pixels, which either
    # side's few samples then count in or out by chance.
    scene.camera.location.x += 0.25 * 2.88 / 160
    ob = _plane(scene)
    ob.data.materials.append(_displaced_material(_image_link(_float_image(_bump())), midlevel=0.0, scale=0.2))
    s = scene.sdf_displace
    s.samples, s.cycles_subdivision = 16, 6
    s.compare_dir = tempfile.mkdtemp(prefix="sdf_cmp_height_")
    assert bpy.ops.sdf_displace.compare_cycles() == {"FINISHED"}
    import json

    with open(os.path.join(s.compare_dir, "report.json")) as f:
        report = json.load(f)
    m = report["metrics"]
    print("COMPARE bump plane:", json.dumps(m))
    assert report["displacement"]["space"] == "surface"
    assert m["silhouette_iou"] > 0.99
    assert m["median_relative_depth_difference"] < 1e-3
    assert m["mean_normal_angle_deg"] < 3.0
