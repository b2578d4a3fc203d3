"""intersect() and Tracer, checked against an independent numpy root finder on one displaced
triangle, plus argument handling."""
import numpy as np
import pytest

import sdfdisplace as sd
from conftest import quad_arrays

# One generic triangle (no axis alignment), about 1 unit across.
TRI = np.array([[0.1, 0.2, 0.05], [1.0, 0.1, 0.3], [0.3, 0.9, -0.2]])
SCALE, FREQ = 0.05, 12.0  # sinxyz: H = 0.05, Lip(h) = 0.6
SIZE = max(np.linalg.norm(TRI[i] - TRI[j]) for i, j in ((0, 1), (1, 2), (2, 0)))


def ud_triangle(p, a, b, c):
    """Unsigned distance from points p (..., 3) to triangle abc (Inigo Quilez's udTriangle), float64."""
    ba, pa = b - a, p - a
    cb, pb = c - b, p - b
    ac, pc = a - c, p - c
    nor = np.cross(ba, ac)

    def dot(x, y):
        return np.sum(x * y, axis=-1)

    inside = (np.sign(dot(np.cross(ba, nor), pa)) + np.sign(dot(np.cross(cb, nor), pb))
              + np.sign(dot(np.cross(ac, nor), pc))) >= 2.0

    def seg2(e, q):
        t = np.clip(dot(q, e) / dot(e, e), 0.0, 1.0)
        return dot(e * t[..., None] - q, e * t[..., None] - q)

    edge2 = np.minimum(np.minimum(seg2(ba, pa), seg2(cb, pb)), seg2(ac, pc))
    plane2 = dot(nor, pa) ** 2 / dot(nor, nor)
    return np.sqrt(np.where(inside, plane2, edge2))


def field(p):
    """F(p) = udTriangle(p) - r + h(p), r = H, h = sinxyz."""
    h = SCALE * np.sin(FREQ * p[..., 0]) * np.sin(FREQ * p[..., 1]) * np.sin(FREQ * p[..., 2])
    return ud_triangle(p, *TRI) - SCALE + h


def reference_roots(origins, dirs, chunk=100):
    """reference_roots_chunk over chunks of rays (bounded memory)."""
    parts = [reference_roots_chunk(origins[k:k + chunk], dirs[k:k + chunk]) for k in range(0, len(origins), chunk)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def reference_roots_chunk(origins, dirs, t_max=4.0, step=1e-3):
    """First zero of F along each unit ray by dense sampling and bisection, and whether the ray
    grazes: before that zero the sampled F has a local minimum below GRAZE, i.e. the ray comes
    close to the surface and leaves again. That also covers a pair of zeros hidden between two
    samples: F is (1 + Lip h)-Lipschitz, so both samples would be below (1 + Lip h) * step < GRAZE."""
    assert (1.0 + SCALE * FREQ) * step < GRAZE
    ts = np.arange(0.0, t_max + step, step)
    f = field(origins[:, None, :] + ts[None, :, None] * dirs[:, None, :])
    crossing = (f[:, :-1] > 0) & (f[:, 1:] <= 0)
    has = crossing.any(axis=1)
    k = np.where(has, crossing.argmax(axis=1), len(ts) - 1)
    local_min = np.zeros_like(f, dtype=bool)
    local_min[:, 1:-1] = (f[:, 1:-1] <= f[:, :-2]) & (f[:, 1:-1] <= f[:, 2:]) & (f[:, 1:-1] < GRAZE)
    graze = (local_min & (np.arange(len(ts))[None, :] < k[:, None])).any(axis=1)
    lo, hi = ts[k], ts[np.minimum(k + 1, len(ts) - 1)]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        fm = field(origins + mid[:, None] * dirs)
        lo, hi = np.where(fm > 0, mid, lo), np.where(fm > 0, hi, mid)
    return np.where(has, 0.5 * (lo + hi), np.inf), graze


GRAZE = 2e-3 * SIZE  # rays passing within this of the surface without crossing count as grazing


def random_rays(n, seed):
    rng = np.random.default_rng(seed)
    centroid = TRI.mean(axis=0)
    v = rng.normal(size=(n, 3))
    origins = centroid + 2.0 * v / np.linalg.norm(v, axis=1, keepdims=True)
    # Aim at points of the triangle's plane in and around it: hits and misses.
    u, w = rng.uniform(-0.3, 1.1, (2, n))
    targets = TRI[0] + u[:, None] * (TRI[1] - TRI[0]) + w[:, None] * (TRI[2] - TRI[0])
    dirs = targets - origins
    return origins, dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def triangle_scene():
    s = sd.Scene()
    s.add_mesh(TRI.astype(np.float32), np.array([[0, 1, 2]], np.int32))
    return s


@pytest.mark.parametrize("device", ["embree", "portable"])
@pytest.mark.parametrize("strategy", ["fast", "reference"])
def test_against_numpy_root_finder(strategy, device):
    origins, dirs = random_rays(1000, seed=3)
    disp = sd.Displacement("sinxyz", scale=SCALE, freq=FREQ)
    got = sd.intersect(triangle_scene(), disp, origins.astype(np.float32), dirs.astype(np.float32), strategy=strategy,
                       device=device)
    t_ref, graze = reference_roots(origins, dirs)
    hit_ref, hit = np.isfinite(t_ref), got["prim"] >= 0
    clear = ~graze
    assert hit_ref.sum() > 200 and (~hit_ref).sum() > 100  # both cases are exercised
    assert graze.mean() < 0.05
    # No misses and no false hits, except for grazing rays.
    assert np.array_equal(hit[clear], hit_ref[clear])
    assert np.all(np.isinf(got["t"][~hit]))
    both = hit & hit_ref & clear
    dt = np.abs(got["t"][both] - t_ref[both])
    assert dt.max() <= 1e-4 * SIZE
    # The normal is the field's gradient (here by central differences), facing the ray.
    p = origins[both] + t_ref[both, None] * dirs[both]
    e = 1e-6
    grad = np.stack([(field(p + e * u) - field(p - e * u)) / (2 * e) for u in np.eye(3)], axis=1)
    grad /= np.linalg.norm(grad, axis=1, keepdims=True)
    n = got["normal"][both]
    assert np.all(np.sum(n * dirs[both], axis=1) <= 0)
    assert np.percentile(np.abs(np.sum(n * grad, axis=1)), 1) > 0.999


def test_result_layout_and_units():
    s = sd.Scene()
    p, i = quad_arrays(2.0)
    s.add_mesh(p, i)
    # Rays 0 and 3 aim inside triangle 0 (y < x), off the diagonal both triangles share: a ray on
    # it ties, and Embree and the portable device break that tie differently.
    origins = np.array([[0.3, -0.2, 2], [0.2, 0.1, 2], [5, 5, 2], [0.3, -0.2, -3]], np.float32)
    dirs = np.array([[0, 0, -1], [0, 0, -4], [0, 0, -1], [0, 0, 1]], np.float32)  # not all unit length
    r = sd.intersect(s, sd.Displacement("none"), origins, dirs)
    assert set(r) == {"t", "prim", "instance", "normal"}
    assert r["t"].shape == (4,) and r["t"].dtype == np.float32
    assert r["prim"].shape == (4,) and r["prim"].dtype == np.int32
    assert r["instance"].tolist() == [-1] * 4  # no instances in this scene
    assert r["normal"].shape == (4, 3) and r["normal"].dtype == np.float32
    assert r["t"][0] == pytest.approx(2.0) and r["t"][1] == pytest.approx(0.5)  # origins + t * directions
    assert r["prim"][2] == -1 and np.isinf(r["t"][2]) and np.all(r["normal"][2] == 0)
    assert r["t"][3] == pytest.approx(3.0)
    assert np.allclose(r["normal"][[0, 1]], [0, 0, 1]) and np.allclose(r["normal"][3], [0, 0, -1])
    # tmax / tmin clip, as a number or per ray.
    assert np.all(sd.intersect(s, sd.Displacement("none"), origins, dirs, tmax=1.0)["prim"] == [-1, 0, -1, -1])
    per_ray = sd.intersect(s, sd.Displacement("none"), origins, dirs, tmax=np.array([3, 0.1, 9, 9], np.float32))
    assert list(per_ray["prim"]) == [0, -1, -1, 0]
    assert sd.intersect(s, sd.Displacement("none"), origins, dirs, tmin=2.5)["prim"][0] == -1


def test_displacement_moves_the_surface():
    s = sd.Scene()
    p, i = quad_arrays(2.0)
    s.add_mesh(p, i)
    o = np.array([[0.3, 0.2, 1.0]], np.float32)
    d = np.array([[0, 0, -1]], np.float32)
    shell = sd.intersect(s, sd.Displacement("none", offset=0.1), o, d)
    assert shell["t"][0] == pytest.approx(0.9, abs=1e-5)
    disp = sd.Displacement("sinxyz", scale=0.05, freq=10)
    got = sd.intersect(s, disp, o, d)["t"][0]
    z = 1.0 - got  # height of the hit above the plane: r - h(p)
    h = disp.evaluate(np.array([[0.3, 0.2, z]], np.float32))[0]
    assert z == pytest.approx(disp.offset - h, abs=1e-5)
    assert sd.intersect(s, disp, o, d, mode="triangles")["t"][0] == pytest.approx(1.0)


def test_tracer_reuse():
    s = triangle_scene()
    tracer = sd.Tracer(s, sd.Displacement(scale=0.02, freq=10))
    assert tracer.prim_count == 1 and tracer.bvh_bytes > 0 and tracer.primitive_bytes > 0
    assert np.allclose(tracer.triangles()[0], TRI, atol=1e-6)
    origins, dirs = random_rays(50, seed=1)
    a = tracer.intersect(origins.astype(np.float32), dirs.astype(np.float32))
    s.add_mesh(*quad_arrays())  # the tracer keeps its own copy
    b = tracer.intersect(origins, dirs)
    assert np.array_equal(a["t"], b["t"]) and tracer.warnings == []


def test_intersect_errors():
    s = triangle_scene()
    d = sd.Displacement()
    o = np.zeros((3, 3), np.float32)
    v = np.ones((3, 3), np.float32)
    with pytest.raises(ValueError, match=r"origins: .*\(N, 3\)"):
        sd.intersect(s, d, np.zeros((3, 2), np.float32), v)
    with pytest.raises(ValueError, match="directions: expected 3 rows"):
        sd.intersect(s, d, o, np.ones((2, 3), np.float32))
    with pytest.raises(TypeError, match="directions"):
        sd.intersect(s, d, o, "down")
    with pytest.raises(ValueError, match="row 1"):
        sd.intersect(s, d, o, np.array([[0, 0, 1], [0, 0, 0], [0, 0, 1]], np.float32))
    with pytest.raises(ValueError, match="row 2"):
        sd.intersect(s, d, np.array([[0, 0, 0], [0, 0, 0], [np.nan, 0, 0]], np.float32), v)
    with pytest.raises(ValueError, match="tmax"):
        sd.intersect(s, d, o, v, tmax=np.ones(2, np.float32))
    with pytest.raises(ValueError, match="tmin"):
        sd.intersect(s, d, o, v, tmin=-1.0)
    with pytest.raises(ValueError, match="mode"):
        sd.intersect(s, d, o, v, mode="fast")
    with pytest.raises(ValueError, match="no triangles"):
        sd.intersect(sd.Scene(), d, o, v)
    empty = sd.intersect(s, d, np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32))
    assert empty["t"].shape == (0,)
