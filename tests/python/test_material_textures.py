"""Material(metallic_roughness_texture=, emissive_texture=, normal_texture=, alpha_mode=): the
Python path to the glTF textures, against the glTF loader's path to the same textures. One quad
with a metallic-roughness, an emissive and a normal map (each with a left and a right half that
differ), once loaded from a glTF file and once built with add_mesh and Material; the two renders
must agree pixel for pixel (the same sampler, the same surface), in colour, emission and shading
normal. Alpha: the glTF MASK quad's holes against Material(alpha_mode='mask')."""
import numpy as np
import pytest

from conftest import sd
from gltf_fixtures import png_bytes, quads_gltf

W = 8  # texels across; the left half differs from the right in every map


def _maps():
    mr = np.zeros((W, W, 4), np.float32)
    mr[..., 3] = 1.0
    mr[:, : W // 2, 1], mr[:, W // 2:, 1] = 0.2, 0.9  # G: roughness
    mr[:, : W // 2, 2], mr[:, W // 2:, 2] = 1.0, 0.0  # B: metallic
    emissive = np.zeros((W, W, 4), np.float32)
    emissive[..., 3] = 1.0
    emissive[:, : W // 2, 0] = 0.8  # red on the left only
    normal = np.zeros((W, W, 4), np.float32)
    normal[..., 3] = 1.0
    tilt = np.array([0.35, -0.25, 0.9])
    tilt /= np.linalg.norm(tilt)
    normal[:, : W // 2, :3] = 0.5 + 0.5 * tilt  # tilted on the left, straight up on the right
    normal[:, W // 2:, :3] = (0.5, 0.5, 1.0)
    # As the PNG stores them (8 bits), so both paths read the same values.
    return [np.round(m * 255).astype(np.uint8) for m in (mr, emissive, normal)]


def _scenes(tmp_path):
    mr, emissive, normal = _maps()
    for name, px in (("mr", mr), ("emissive", emissive), ("normal", normal)):
        (tmp_path / f"{name}.png").write_bytes(png_bytes(px))
    gltf_material = {"name": "panel", "emissiveFactor": [1.0, 1.0, 1.0],
                     "normalTexture": {"index": 2, "scale": 0.7},
                     "emissiveTexture": {"index": 1},
                     "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.6, 0.5, 1.0], "metallicFactor": 1.0,
                                              "roughnessFactor": 1.0, "metallicRoughnessTexture": {"index": 0}}}
    loaded = sd.Scene.load(str(quads_gltf(tmp_path / "panel.gltf", [(0.0, 0)], [gltf_material],
                                          images=[{"uri": "mr.png"}, {"uri": "emissive.png"}, {"uri": "normal.png"}])))
    built = sd.Scene()
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    material = sd.Material(base_color=(0.7, 0.6, 0.5), roughness=1.0, metallic=1.0, emission=(1.0, 1.0, 1.0),
                           metallic_roughness_texture=mr.astype(np.float32) / 255.0,  # linear
                           emissive_texture=emissive,  # 8-bit: sRGB-encoded, as the PNG
                           normal_texture=normal.astype(np.float32) / 255.0, normal_scale=0.7)
    built.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]], np.int32), uvs=positions[:, :2].copy(),
                   normals=np.tile(np.array([0, 0, 1], np.float32), (4, 1)), materials=[material])
    for s in (loaded, built):
        s.set_camera(sd.Camera((0.5, 0.5, 3.0), (0.5, 0.5, 0.0), projection="orthographic", ortho_scale=1.0,
                               up=(0, 1, 0)))
        s.add_light(sd.SunLight(direction=(-0.4, -0.3, -1.0), intensity=3.0))
    return loaded, built


def test_python_textures_render_as_the_gltf_textures(tmp_path):
    loaded, built = _scenes(tmp_path)
    settings = sd.RenderSettings(width=32, height=32, spp=4, bounces=2)
    a = sd.render(loaded, settings, sd.Displacement(op="none"))
    b = sd.render(built, settings, sd.Displacement(op="none"))
    ca, cb = np.asarray(a.color)[..., :3], np.asarray(b.color)[..., :3]
    np.testing.assert_allclose(cb, ca, atol=2e-4)
    np.testing.assert_allclose(np.asarray(b.emission), np.asarray(a.emission), atol=1e-5)
    np.testing.assert_allclose(np.asarray(b.shading_normal), np.asarray(a.shading_normal), atol=1e-4)
    # Each map shows: the halves differ in emission, shading normal and colour.
    left, right = (slice(None), slice(2, 14)), (slice(None), slice(18, 30))
    emission = np.asarray(b.emission)
    assert emission[left][..., 0].min() > 0.5 and emission[right].max() < 1e-6
    normal = np.asarray(b.shading_normal)
    # Right: straight up but for 8 bits (128 / 255 is 0.502: 0.0039 x 0.7 of tilt).
    assert np.abs(normal[right][..., :2]).max() < 5e-3 and np.abs(normal[left][..., 0]).min() > 0.1
    colour = np.asarray(b.color)[..., :3]
    assert np.abs(colour[left].mean((0, 1)) - colour[right].mean((0, 1))).max() > 0.1


def test_alpha_mask_lets_rays_through_where_the_texture_is_clear():
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    alpha = np.ones((1, 2, 4), np.float32)
    alpha[0, 0, 3] = 0.0  # the left half clear
    leaf = sd.Material(base_color_texture=alpha, alpha_mode="mask", alpha_cutoff=0.5)
    scene = sd.Scene()
    scene.add_mesh(quad + [0, 0, 1], np.array([[0, 1, 2], [0, 2, 3]], np.int32), uvs=quad[:, :2].copy(),
                   materials=[leaf])
    scene.add_mesh(quad, np.array([[0, 1, 2], [0, 2, 3]], np.int32), uvs=quad[:, :2].copy())
    xs = np.array([0.1, 0.9], np.float32)
    origins = np.stack([xs, np.full(2, 0.5, np.float32), np.full(2, 2.0, np.float32)], axis=1)
    hits = sd.Tracer(scene, sd.Displacement(op="none")).intersect(origins, np.tile([0, 0, -1.0], (2, 1)).astype(np.float32))
    np.testing.assert_allclose(hits["t"], [2.0, 1.0], atol=1e-5)
    opaque = sd.Material(base_color_texture=alpha)
    scene2 = sd.Scene()
    scene2.add_mesh(quad + [0, 0, 1], np.array([[0, 1, 2], [0, 2, 3]], np.int32), uvs=quad[:, :2].copy(),
                    materials=[opaque])
    hits = sd.Tracer(scene2, sd.Displacement(op="none")).intersect(origins, np.tile([0, 0, -1.0], (2, 1)).astype(np.float32))
    np.testing.assert_allclose(hits["t"], [1.0, 1.0], atol=1e-5)


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(alpha_mode="blend"), "alpha_mode"), (dict(alpha=1.5), "alpha"), (dict(alpha_cutoff=-0.1), "alpha_cutoff"),
    (dict(normal_texture=np.zeros((2, 2, 3, 1), np.float32)), "normal_texture"),
    (dict(metallic_roughness_texture="/no/such/file.png"), "file.png")])
def test_bad_texture_arguments_name_what_is_wrong(kwargs, pattern):
    with pytest.raises((ValueError, TypeError, OSError, FileNotFoundError), match=pattern):
        sd.Material(**kwargs)
