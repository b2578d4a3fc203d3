"""Tracer.intersect() sees through the holes of alpha-masked materials (glTF alphaMode MASK), as
camera rays of a render do: two stacked quads, the upper one's base colour alpha 0 on its left
(u < 0.25) and 1 on its right (u > 0.75, CLAMP wrap)."""
import numpy as np

from conftest import sd
from gltf_fixtures import png_bytes, quads_gltf


def stacked_quads(tmp_path, alpha_mode):
    (tmp_path / "mask.png").write_bytes(png_bytes(np.array([[[255, 255, 255, 0], [255, 255, 255, 255]]], np.uint8)))
    mask = {"name": "leaf", "alphaMode": alpha_mode, "alphaCutoff": 0.5,
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
    return sd.Scene.load(str(quads_gltf(tmp_path / "quads.gltf", [(1.0, 0), (0.0, 1)], [mask, {"name": "floor"}],
                                        images=[{"uri": "mask.png"}],
                                        samplers=[{"wrapS": 33071, "wrapT": 33071}])))


def down_rays(xs):
    origins = np.stack([xs, np.full(len(xs), 0.5, np.float32), np.full(len(xs), 2.0, np.float32)], axis=1)
    return origins.astype(np.float32), np.tile(np.array([0, 0, -1], dtype=np.float32), (len(xs), 1))


def test_holes_of_a_masked_material_let_rays_through(tmp_path):
    xs = np.array([0.05, 0.15, 0.85, 0.95], dtype=np.float32)
    for mode in ("triangles", "sdf"):
        hits = sd.Tracer(stacked_quads(tmp_path, "MASK"), sd.Displacement(op="none"), mode=mode).intersect(*down_rays(xs))
        np.testing.assert_allclose(hits["t"], [2.0, 2.0, 1.0, 1.0], atol=1e-5, err_msg=mode)
        assert hits["prim"][0] != hits["prim"][3]


def test_opaque_materials_stop_rays_at_the_first_surface(tmp_path):
    xs = np.array([0.05, 0.95], dtype=np.float32)
    hits = sd.Tracer(stacked_quads(tmp_path, "OPAQUE"), sd.Displacement(op="none")).intersect(*down_rays(xs))
    np.testing.assert_allclose(hits["t"], [1.0, 1.0], atol=1e-5)
