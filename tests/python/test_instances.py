"""Scene.add_instance: a mesh drawn at several places renders as copies moved
by numpy (the reference here: the test's own matrix product), and bad tables
are refused with the culprit named."""
import numpy as np
import pytest

import sdfdisplace as sd


def octahedron():
    p = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float32)
    f = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]],
                 dtype=np.int32)
    return p, f


def transforms():
    out = []
    for i, (angle, scale, mirror) in enumerate([(0.0, 0.6, 1), (0.8, 0.9, 1), (2.0, 0.5, -1), (-1.1, 0.7, 1)]):
        c, s = np.cos(angle), np.sin(angle)
        m = np.eye(4)
        m[:3, :3] = np.array([[c * mirror, 0, s], [0, 1, 0], [-s, 0, c]]) @ np.diag([scale, scale * 1.3, scale])
        m[:3, 3] = [1.6 * (i % 2) - 0.8, 0.1 * i, -1.6 * (i // 2) + 0.8]
        out.append(m)
    return out


def base_scene():
    scene = sd.Scene()
    floor = np.array([[-9, -0.9, -9], [9, -0.9, -9], [9, -0.9, 9], [-9, -0.9, 9]], dtype=np.float32)
    scene.add_mesh(floor, np.array([[0, 2, 1], [0, 3, 2]], dtype=np.int32), displaced=False)
    scene.set_camera(sd.Camera(position=(0.3, 3.5, 4.0), look_at=(0, -0.3, 0)))
    scene.add_light(sd.SunLight(direction=(0.2, -1, -0.3), intensity=2.0))
    return scene


def test_instances_render_as_moved_copies():
    p, f = octahedron()
    inst = base_scene()
    mesh = inst.add_mesh(p, f)
    for m in transforms():
        inst.add_instance(mesh, m)
    real = base_scene()
    for m in transforms():
        moved = (np.c_[p, np.ones(len(p))] @ m.T)[:, :3].astype(np.float32)
        real.add_mesh(moved, f if np.linalg.det(m[:3, :3]) > 0 else f[:, ::-1].copy())
    assert inst.instance_count == 4 and inst.mesh_count == 2
    assert inst.triangle_count == real.triangle_count == 2 + 4 * 8
    settings = sd.RenderSettings(width=80, height=60, spp=2, bounces=1, mode="triangles")
    a, b = sd.render(inst, settings), sd.render(real, settings)
    assert np.isfinite(b.depth).all()
    assert np.abs(a.depth - b.depth).max() < 1e-3 * b.depth.max()
    on_copies = b.prim_id >= 2
    assert on_copies.sum() > 500  # the copies fill a good part of the view
    assert np.array_equal(a.prim_id >= 2, on_copies)
    assert np.abs(a.color - b.color).mean() < 0.01 * b.color.mean()


def test_bad_instances_are_refused():
    p, f = octahedron()
    scene = base_scene()
    mesh = scene.add_mesh(p, f)
    with pytest.raises(IndexError, match="mesh 5 does not exist"):
        scene.add_instance(5, np.eye(4))
    singular = np.eye(4)
    singular[1, 1] = 0.0
    with pytest.raises(ValueError, match="transform: the matrix is singular"):
        scene.add_instance(mesh, singular)
    with pytest.raises(ValueError, match="last row"):
        scene.add_instance(mesh, np.ones((4, 4)))
    assert scene.instance_count == 0


@pytest.mark.parametrize("mode, displacement", [
    ("triangles", sd.Displacement(op="none")),  # shares the mesh's build
    ("sdf", sd.Displacement(op="sinxyz", scale=0.02, freq=5.0)),  # world space: realized as copies
    ("sdf", sd.Displacement(op="sinxyz", scale=0.02, freq=5.0, space="surface")),  # shared
])
def test_tracer_names_the_instance_hit(mode, displacement):
    p, f = octahedron()
    scene = base_scene()
    mesh = scene.add_mesh(p, f)
    ms = transforms()
    for m in ms:
        scene.add_instance(mesh, m)
    tracer = sd.Tracer(scene, displacement, mode=mode)
    # Straight down onto each instance's centre, then onto the bare floor.
    origins = np.array([[m[0, 3], 5.0, m[2, 3]] for m in ms] + [[6.0, 5.0, 6.0]], dtype=np.float32)
    down = np.tile(np.array([[0, -1, 0]], dtype=np.float32), (len(origins), 1))
    hits = tracer.intersect(origins, down)
    assert np.isfinite(hits["t"]).all()
    assert hits["instance"].dtype == np.int32
    assert hits["instance"].tolist() == [0, 1, 2, 3, -1]
    # Each hit lies on its instance: within its scaled octahedron's reach of the centre.
    points = origins + hits["t"][:, None] * down
    for i, m in enumerate(ms):
        assert np.linalg.norm(points[i] - m[:3, 3]) < 1.3 * 0.9 + 0.05
