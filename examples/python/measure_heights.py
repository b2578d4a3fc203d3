"""Measure the displaced surface with rays: the distribution of its height above the base mesh.

    PYTHONPATH=build/python python3 examples/python/measure_heights.py \
        --model ../shared/data/models/spot.glb --op fbm --scale 0.01 --freq 20

Points are sampled uniformly by area on the base mesh; from each, a ray starts outside the
shell (along the face normal, beyond r + H) and is shot back down the normal. The height of a
hit is its distance to the triangle that was hit, which the surface definition fixes at
r - h(p) (F = udTriangle - r + h = 0): the script checks that, and prints the distribution,
which must lie within [r - H, r + H]. Scale and frequency are relative to the bounding-box
diagonal, as in contact_sheet.py.
"""
import argparse
import pathlib

import numpy as np

import sdfdisplace as sd

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_MODEL = REPO.parent / "shared" / "data" / "models" / "spot.glb"


def closest_point_distance(p, a, b, c):
    """Distance from points p to triangles (a, b, c), all (N, 3) float64: to the plane where the
    projection falls inside the triangle, else to the nearest edge."""
    ab, ac, ap = b - a, c - a, p - a
    n = np.cross(ab, ac)
    # Barycentrics of the projection, then clamp to the triangle by testing the three edges.
    nn = np.einsum("ij,ij->i", n, n)
    v = np.einsum("ij,ij->i", np.cross(ap, ac), n) / nn
    w = np.einsum("ij,ij->i", np.cross(ab, ap), n) / nn
    inside = (v >= 0) & (w >= 0) & (v + w <= 1)
    proj = a + v[:, None] * ab + w[:, None] * ac

    def seg(p, x, y):
        e = y - x
        t = np.clip(np.einsum("ij,ij->i", p - x, e) / np.einsum("ij,ij->i", e, e), 0, 1)
        return np.linalg.norm(p - (x + t[:, None] * e), axis=1)

    edge = np.minimum(np.minimum(seg(p, a, b), seg(p, b, c)), seg(p, c, a))
    return np.where(inside, np.linalg.norm(p - proj, axis=1), edge)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default=str(DEFAULT_MODEL), help="glTF model (default: spot.glb)")
    ap.add_argument("--op", default="fbm", choices=sd.Displacement.ops)
    ap.add_argument("--scale", type=float, default=0.005, help="amplitude, relative to the diagonal")
    ap.add_argument("--freq", type=float, default=40.0, help="frequency, per diagonal")
    ap.add_argument("--rays", type=int, default=200_000, help="number of sample points")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)

    scene = sd.Scene.load(args.model)
    lo, hi = (np.array(v) for v in scene.bounds())
    diagonal = float(np.linalg.norm(hi - lo))
    disp = sd.Displacement(args.op, scale=args.scale * diagonal, freq=args.freq / diagonal)
    tracer = sd.Tracer(scene, disp)
    tris = tracer.triangles().astype(np.float64)  # (P, 3, 3): row k is prim k
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    normals = np.cross(b - a, c - a)
    areas = 0.5 * np.linalg.norm(normals, axis=1)
    normals /= 2 * areas[:, None]

    rng = np.random.default_rng(args.seed)
    k = rng.choice(len(tris), size=args.rays, p=areas / areas.sum())
    u, v = rng.random((2, args.rays))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    base = a[k] + u[:, None] * (b[k] - a[k]) + v[:, None] * (c[k] - a[k])
    lift = 2.0 * (disp.offset + disp.bound) + 1e-4 * diagonal
    origins = (base + lift * normals[k]).astype(np.float32)
    directions = (-normals[k]).astype(np.float32)
    hits = tracer.intersect(origins, directions, tmax=2 * lift)

    ok = hits["prim"] >= 0
    prim = hits["prim"][ok]
    p = origins[ok].astype(np.float64) + hits["t"][ok, None].astype(np.float64) * directions[ok]
    height = closest_point_distance(p, a[prim], b[prim], c[prim])
    expected = disp.offset - disp.evaluate(p.astype(np.float32)).astype(np.float64)
    residual = np.abs(height - expected)

    r, H = disp.offset, disp.bound
    print(f"{pathlib.Path(args.model).name}: {len(tris)} triangles, diagonal {diagonal:.4g}")
    print(f"displacement {disp.op}: scale {disp.scale:.4g}, freq {disp.freq:.4g}, r = {r:.4g}, H = {H:.4g}")
    print(f"rays: {args.rays}, hits {ok.mean():.1%} (from the sampled triangle itself: "
          f"{np.mean(prim == k[ok]):.1%})")
    print(f"height above the hit triangle: mean {height.mean():.4g}, std {height.std():.4g}, "
          f"min {height.min():.4g}, max {height.max():.4g} (must lie in [r - H, r + H] = "
          f"[{r - H:.4g}, {r + H:.4g}])")
    print(f"|height - (r - h(p))|: median {np.median(residual):.3g}, 99.9% {np.percentile(residual, 99.9):.3g}, "
          f"max {residual.max():.3g} (diagonal x 1e-4 = {1e-4 * diagonal:.3g})")
    counts, edges = np.histogram(height, bins=16, range=(r - H, r + H))
    print("distribution (height / H relative to r):")
    for n, e0, e1 in zip(counts, edges[:-1], edges[1:]):
        print(f"  [{(e0 - r) / H:+5.2f}, {(e1 - r) / H:+5.2f})  {n:7d}  {'#' * int(60 * n / max(counts.max(), 1))}")
    outside = np.mean((height < r - H - 1e-4 * diagonal) | (height > r + H + 1e-4 * diagonal))
    print(f"outside [r - H, r + H]: {outside:.3%}")
    return 0 if outside == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
