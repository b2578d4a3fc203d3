"""The Principled BSDF's image textures as the add-on exports them (material_textures.py):
DamagedHelmet imported by Blender's glTF importer (Image Texture -> Separate Color -> Roughness
and Metallic, Emission, Normal Map), exported and rendered, against the same file loaded by the
renderer's own glTF loader, rendered from the same view. Two independent paths to one material:
their emission pass, shading normals and colour must agree. DamagedHelmet: "Battle Damaged Sci-fi
Helmet - PBR" by theblueturtle_, CC BY 4.0."""
import os
import sys

import bpy
import numpy as np
import pytest
from conftest import CLONE, MODELS, add_camera

import sdf_displace.engine as engine
from sdf_displace import export, scene_build


def _gltf(v):
    """Blender (Z up) to glTF (Y up): (x, y, z) -> (x, z, -y)."""
    return (v[0], v[2], -v[1])


def _lit(sd, s, eye, target, sun, blender_frame):
    """The test's camera, sun and dim environment, in Blender's frame or in glTF's."""
    f = (lambda v: v) if blender_frame else _gltf
    s.set_camera(sd.Camera(f(eye), f(target), up=(0, 0, 1) if blender_frame else (0, 1, 0), fov_y_deg=30))
    s.set_environment(color=(0.05, 0.05, 0.05))
    s.add_light(sd.SunLight(direction=f(sun), intensity=3.0))
    return s


def test_helmet_textures_render_as_the_gltf_file(scene):
    path = os.path.join(MODELS, "damaged-helmet.glb")
    if not os.path.exists(path):
        pytest.skip(f"{path} not found")
    np.bool = bool  # Blender 3.4's glTF importer still uses numpy.bool (removed in numpy 1.24)
    bpy.ops.import_scene.gltf(filepath=path)
    eye, target = (1.1, -3.2, 0.7), (0.0, 0.0, 0.0)
    add_camera(bpy.context.scene, eye, target)
    desc = export.export_scene(bpy.context.evaluated_depsgraph_get())
    (material,) = [m for k, m in desc["materials"].items() if m["texture"] is not None]
    assert material["mr_texture"] is not None and material["emissive_texture"] is not None
    assert material["normal_texture"] is not None and material["normal_scale"] == pytest.approx(1.0)
    assert material["roughness"] == 1.0 and material["metallic"] == 1.0  # the factors, textured

    sd = engine.native()
    built = scene_build.build_scene(sd, desc)
    loaded = sd.Scene.load(path)
    sun = (-0.3, 0.6, -0.7)
    _lit(sd, built, eye, target, sun, True)
    _lit(sd, loaded, eye, target, sun, False)
    settings = sd.RenderSettings(width=96, height=96, spp=4, bounces=2)
    a = sd.render(built, settings, sd.Displacement(op="none"))
    b = sd.render(loaded, settings, sd.Displacement(op="none"))
    hit = np.isfinite(np.asarray(a.depth)) & np.isfinite(np.asarray(b.depth))
    assert hit.sum() > 0.3 * hit.size

    ea, eb = np.asarray(a.emission)[hit], np.asarray(b.emission)[hit]
    assert eb.max() > 0.5  # the helmet's emissive panels are in view
    assert np.abs(ea - eb).mean() <= 0.02 * eb.mean()

    # The pass averages the samples' normals: unit length only where they agree.
    na = np.asarray(a.shading_normal)[hit]
    nb = np.asarray(b.shading_normal)[hit][:, [0, 2, 1]] * [1, -1, 1]  # glTF to Blender: (x, -z, y)
    na, nb = (n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12) for n in (na, nb))
    angle = np.degrees(np.arccos(np.clip(np.sum(na * nb, axis=1), -1, 1)))
    print(f"\n  helmet, Blender export vs glTF loader: mean shading-normal angle {angle.mean():.2f} deg, "
          f"emission mean |diff| {np.abs(ea - eb).mean():.4f} (mean {eb.mean():.4f})")
    assert np.median(angle) < 1.0 and angle.mean() < 3.0

    # Colour: roughness and metallic show in it. The tangents differ a little (each path computes
    # them from its own vertex sharing), which moves highlights: the bound is loose, and the
    # same export without its metallic-roughness and normal maps must be much further off.
    cb = np.asarray(b.color)[..., :3][hit]
    diff = np.abs(np.asarray(a.color)[..., :3][hit] - cb).mean() / cb.mean()
    for m in desc["materials"].values():
        m["mr_texture"] = None
        m["normal_texture"] = None
    plain = sd.render(_lit(sd, scene_build.build_scene(sd, desc), eye, target, sun, True), settings,
                      sd.Displacement(op="none"))
    diff_plain = np.abs(np.asarray(plain.color)[..., :3][hit] - cb).mean() / cb.mean()
    n_plain = np.asarray(plain.shading_normal)[hit]
    n_plain /= np.maximum(np.linalg.norm(n_plain, axis=1, keepdims=True), 1e-12)
    angle_plain = np.degrees(np.arccos(np.clip(np.sum(n_plain * nb, axis=1), -1, 1)))
    print(f"  colour mean |diff| / mean: {diff:.3f}; without the metallic-roughness and normal maps "
          f"{diff_plain:.3f}, mean normal angle {angle_plain.mean():.2f} deg")
    assert diff <= 0.15 and diff_plain >= 3 * diff
    # The helmet's normal map is fine detail: without it the pass moves by 2 deg only, so the
    # normal map's mapping is checked on a quad (tests/python/test_material_textures.py).
    assert angle_plain.mean() > angle.mean()


def _cutout_gltf(tmp_path):
    """Two stacked quads (glTF frame: z = 1 over z = 0, facing +z): the upper one's base colour
    image is opaque red with a transparent disc in its middle, alphaMode MASK at cutoff 0.3."""
    sys.path.insert(0, os.path.join(CLONE, "tests", "python"))
    from gltf_fixtures import png_bytes, quads_gltf

    j, i = np.mgrid[0:32, 0:32]
    px = np.zeros((32, 32, 4), np.uint8)
    px[..., 0] = px[..., 3] = 255
    px[(i - 15.5) ** 2 + (j - 15.5) ** 2 < 8.0 ** 2, 3] = 0
    (tmp_path / "cutout.png").write_bytes(png_bytes(px))
    mask = {"name": "cutout", "alphaMode": "MASK", "alphaCutoff": 0.3,
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
    return str(quads_gltf(tmp_path / "cutout.gltf", [(1.0, 0), (0.0, 1)], [mask, {"name": "floor"}],
                          images=[{"uri": "cutout.png"}]))


def test_alpha_cutout_renders_as_the_gltf_file(scene, tmp_path):
    """Blender's importer turns alphaMode MASK into an Alpha Clip material (3.4) or clip nodes
    (4.2+); the export must give the renderer the same hole as its own glTF loader finds."""
    path = _cutout_gltf(tmp_path)
    np.bool = bool  # Blender 3.4's glTF importer still uses numpy.bool (removed in numpy 1.24)
    bpy.ops.import_scene.gltf(filepath=path)
    eye, target = (0.5, -3.0, 0.5), (0.5, 0.0, 0.5)  # above the quads, in Blender's frame
    add_camera(bpy.context.scene, eye, target)
    desc = export.export_scene(bpy.context.evaluated_depsgraph_get())
    (material,) = [m for m in desc["materials"].values() if m["texture"] is not None]
    assert material["alpha_cutoff"] == pytest.approx(0.3) and material["texture"]["pixels"].shape[2] == 4

    sd = engine.native()
    sun = (-0.3, 0.6, -0.7)
    settings = sd.RenderSettings(width=64, height=64, spp=4, bounces=1)
    a = sd.render(_lit(sd, scene_build.build_scene(sd, desc), eye, target, sun, True), settings,
                  sd.Displacement(op="none"))
    b = sd.render(_lit(sd, sd.Scene.load(path), eye, target, sun, False), settings, sd.Displacement(op="none"))
    da, db = np.asarray(a.depth), np.asarray(b.depth)
    seen = np.isfinite(da) & np.isfinite(db)
    floor = seen & (db > 2.5)  # the upper quad is 2 away, the floor 3
    print(f"\n  cutout: {floor.sum()} of {seen.sum()} pixels see the floor through the hole (glTF loader), "
          f"{(seen & (da > 2.5)).sum()} through the export")
    assert floor.sum() > 0.1 * seen.sum()
    assert np.mean(np.abs(da[seen] - db[seen]) < 1e-3) > 0.98

    # A partial alpha the renderer cannot blend is cut at 0.5, and says so.
    warnings = []
    mat = bpy.data.materials["cutout"]
    if hasattr(mat, "blend_method"):
        mat.blend_method = "HASHED"
    out = export.material_values(mat, {}, warnings)
    if material_textures_clip_nodes(mat):
        assert out["alpha_cutoff"] == pytest.approx(0.3)
    else:
        assert out["alpha_cutoff"] == 0.5 and any("cutout at 0.5" in w for w in warnings)


def material_textures_clip_nodes(mat):
    """Whether the importer built clip nodes (Blender 4.2+) rather than an Alpha Clip material."""
    return any(n.type == "MATH" and n.operation == "LESS_THAN" for n in mat.node_tree.nodes)
