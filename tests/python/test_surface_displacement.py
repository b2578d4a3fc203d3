"""Surface-space displacement (Displacement(space='surface')) against independent references.

The reference: spot.glb subdivided 8 x 8 per triangle in numpy and displaced vertex by vertex
along its normalized interpolated normals by the same height map (surface_reference.py),
traced as plain triangles. Measured on camera rays from three sides: silhouette IoU, the median
relative depth difference and the mean angle between geometric normals where both hit.
"""
import numpy as np
import pytest

from conftest import sd
from surface_reference import displaced_reference_mesh, read_glb_mesh, wave_map


def camera_rays(center, radius, direction, width=200, height=150, fov_deg=35.0):
    forward = -np.asarray(direction, dtype=np.float64)
    forward /= np.linalg.norm(forward)
    origin = center - forward * radius
    right = np.cross(forward, [0.0, 1.0, 0.0])
    if np.linalg.norm(right) < 1e-6:
        right = np.cross(forward, [1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan = np.tan(np.radians(fov_deg) / 2)
    y, x = np.mgrid[0:height, 0:width]
    sx = ((x + 0.5) / width * 2 - 1) * tan * width / height
    sy = (1 - (y + 0.5) / height * 2) * tan
    d = forward + sx[..., None] * right + sy[..., None] * up
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    d = d.reshape(-1, 3).astype(np.float32)
    return np.broadcast_to(origin.astype(np.float32), d.shape).copy(), d


def compare(ours, ref):
    a, b = np.isfinite(ours["t"]), np.isfinite(ref["t"])
    iou = (a & b).sum() / max((a | b).sum(), 1)
    both = a & b
    rel = np.abs(ours["t"][both] - ref["t"][both]) / ref["t"][both]
    cos = np.clip(np.abs(np.sum(ours["normal"][both] * ref["normal"][both], axis=1)), 0, 1)
    return iou, float(np.median(rel)), float(np.degrees(np.arccos(cos)).mean())


@pytest.fixture(scope="module")
def spot(request):
    from conftest import MODELS
    path = MODELS / "spot.glb"
    if not path.exists():
        pytest.skip(f"{path} not found")
    return read_glb_mesh(path)


@pytest.mark.parametrize("amplitude", [0.003, 0.012])
def test_spot_matches_a_mesh_displaced_vertex_by_vertex(spot, amplitude):
    positions, normals, uvs, indices = spot
    height = wave_map()
    diagonal = float(np.linalg.norm(positions.max(0) - positions.min(0)))
    scale = 2 * amplitude * diagonal / 0.6  # the map spans about 0.2 .. 0.8 around midlevel 0.5
    scene = sd.Scene()
    scene.add_mesh(positions.astype(np.float32), indices.astype(np.int32), uvs=uvs.astype(np.float32),
                   normals=normals.astype(np.float32))
    disp = sd.Displacement(op="none", space="surface", height_map=height, midlevel=0.5, scale=scale)
    tracer = sd.Tracer(scene, disp)
    V, T = displaced_reference_mesh(positions, normals, uvs, indices, height, 0.5, scale, n=8)
    ref_scene = sd.Scene()
    ref_scene.add_mesh(V, T)
    ref = sd.Tracer(ref_scene, sd.Displacement(op="none"), mode="triangles")
    center = (positions.max(0) + positions.min(0)) / 2
    results = []
    for direction in ([0.3, 0.2, 1.0], [-1.0, 0.4, 0.2], [0.2, 1.0, -0.5]):
        o, d = camera_rays(center, 1.6 * diagonal, direction)
        results.append(compare(tracer.intersect(o, d), ref.intersect(o, d)))
    iou, rel, angle = (np.mean([r[k] for r in results]) for k in range(3))
    print(f"\n  spot amplitude {amplitude:.1%} of the diagonal, vs the 8x8-subdivided mesh displaced per vertex: "
          f"silhouette IoU {iou:.4f}, median relative depth difference {rel:.2e}, mean normal angle {angle:.2f} deg")
    assert iou >= 0.995
    assert rel <= 5e-4
