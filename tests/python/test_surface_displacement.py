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


def test_spot_converges_to_its_definition(spot):
    """Against the reference displaced along the linearly interpolated normal (SDF Displace's
    definition), subdivided 16 x 16: what is left is the reference's faceting. The tetrahedra's
    affine map alone gave 1.2e-4 and 5.1 deg here."""
    positions, normals, uvs, indices = spot
    height = wave_map()
    diagonal = float(np.linalg.norm(positions.max(0) - positions.min(0)))
    scale = 2 * 0.012 * diagonal / 0.6
    scene = sd.Scene()
    scene.add_mesh(positions.astype(np.float32), indices.astype(np.int32), uvs=uvs.astype(np.float32),
                   normals=normals.astype(np.float32))
    tracer = sd.Tracer(scene, sd.Displacement(op="none", space="surface", height_map=height, midlevel=0.5,
                                              scale=scale))
    V, T = displaced_reference_mesh(positions, normals, uvs, indices, height, 0.5, scale, n=16, renormalize=False)
    ref_scene = sd.Scene()
    ref_scene.add_mesh(V, T)
    ref = sd.Tracer(ref_scene, sd.Displacement(op="none"), mode="triangles")
    center = (positions.max(0) + positions.min(0)) / 2
    o, d = camera_rays(center, 1.6 * diagonal, [0.3, 0.2, 1.0])
    iou, rel, angle = compare(tracer.intersect(o, d), ref.intersect(o, d))
    print(f"\n  spot amplitude 1.2% vs its definition subdivided 16x16: silhouette IoU {iou:.4f}, "
          f"median relative depth difference {rel:.2e}, mean normal angle {angle:.2f} deg")
    assert iou >= 0.995
    assert rel <= 1e-5
    assert angle <= 2.5


def quad_with_uvs(scene, uvs=True, name="quad"):
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    indices = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)
    normals = np.tile(np.array([0, 0, 1], dtype=np.float32), (4, 1))
    uv = positions[:, :2].copy() if uvs else None
    scene.add_mesh(positions, indices, uvs=uv, normals=normals, name=name)


def test_quad_heights_follow_the_map_through_python():
    """A ramp map on a quad: straight-down rays see z = (h(u, v) - midlevel) * scale."""
    height = np.tile(np.linspace(0.0, 1.0, 16, dtype=np.float32), (8, 1))  # h rises with u
    scene = sd.Scene()
    quad_with_uvs(scene)
    disp = sd.Displacement(op="none", space="surface", height_map=height, midlevel=0.25, scale=0.2)
    assert disp.space == "surface" and disp.has_height_map and disp.midlevel == 0.25
    xs = np.linspace(0.1, 0.9, 9, dtype=np.float32)
    origins = np.stack([xs, np.full_like(xs, 0.5), np.full_like(xs, 1.0)], axis=1)
    directions = np.tile(np.array([0, 0, -1], dtype=np.float32), (len(xs), 1))
    hits = sd.Tracer(scene, disp).intersect(origins, directions)
    # Bilinear with texel centres at (i + 0.5) / 16, clamped by REPEAT's wrap near the borders
    # only outside [0.5 / 16, 15.5 / 16], which xs avoid.
    h = np.interp(xs * 16 - 0.5, np.arange(16), np.linspace(0.0, 1.0, 16))
    expected_z = (h - 0.25) * 0.2
    np.testing.assert_allclose(1.0 - hits["t"], expected_z, atol=2e-6)
    # The same through a material's own map.
    scene2 = sd.Scene()
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    mat = sd.Material(height_map=height, height_midlevel=0.25, height_scale=0.2)
    assert mat.has_height_map
    scene2.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32), uvs=positions[:, :2].copy(),
                    normals=np.tile(np.array([0, 0, 1], dtype=np.float32), (4, 1)), material=mat)
    hits2 = sd.Tracer(scene2, sd.Displacement(op="none", space="surface")).intersect(origins, directions)
    np.testing.assert_allclose(hits2["t"], hits["t"], atol=1e-6)
    # World space ignores the material's map: the plain quad.
    flat = sd.Tracer(scene2, sd.Displacement(op="none")).intersect(origins, directions)
    np.testing.assert_allclose(flat["t"], 1.0, atol=1e-6)


@pytest.mark.parametrize("offset", [0.0, 4.0e6])
def test_far_uvs_build_and_stay_in_the_maps_range(offset):
    """UVs millions of tiles out (where float no longer steps by a texel row) still build: the
    triangle's height range falls back to the whole map instead of looping over bands that do
    not advance, and every hit stays between the map's lowest and highest displacement."""
    height = np.tile(np.linspace(0.0, 1.0, 16, dtype=np.float32), (8, 1))
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    scene = sd.Scene()
    scene.add_mesh(positions, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32),
                   uvs=positions[:, :2] + np.float32(offset), normals=np.tile(np.float32([0, 0, 1]), (4, 1)))
    disp = sd.Displacement(op="none", space="surface", height_map=height, midlevel=0.5, scale=0.2)
    xs = np.linspace(0.1, 0.9, 9, dtype=np.float32)
    origins = np.stack([xs, np.full_like(xs, 0.5), np.full_like(xs, 1.0)], axis=1)
    hits = sd.Tracer(scene, disp).intersect(origins, np.tile(np.float32([0, 0, -1]), (len(xs), 1)))
    z = 1.0 - np.asarray(hits["t"])
    assert np.all(np.isfinite(z)) and np.all(z >= -0.1 - 1e-5) and np.all(z <= 0.1 + 1e-5)


def test_surface_renders_through_render_and_renderer(tiny):
    scene = sd.Scene()
    quad_with_uvs(scene)
    scene.set_camera(sd.Camera(position=(0.5, 0.5, 2.0), look_at=(0.5, 0.5, 0.0)))
    height = np.zeros((4, 4), dtype=np.float32)
    height[:, 2:] = 1.0
    disp = sd.Displacement(op="none", space="surface", height_map=height, midlevel=0.0, scale=0.3)
    img = sd.render(scene, tiny, disp)
    again = sd.Renderer(scene, disp, tiny).render(tiny)
    np.testing.assert_array_equal(img.depth, again.depth)
    flat = sd.render(scene, tiny, sd.Displacement(op="none"))
    assert np.nanmin(np.where(np.isfinite(img.depth), img.depth, np.inf)) < \
        np.nanmin(np.where(np.isfinite(flat.depth), flat.depth, np.inf)) - 0.2


@pytest.mark.parametrize("bad, message", [
    (np.zeros((0, 4), dtype=np.float32), "empty"),
    (np.full((4, 4), np.nan, dtype=np.float32), "not finite"),
    (np.zeros((1, 70000), dtype=np.float32), "over the limit"),
])
def test_bad_height_maps_name_the_problem(bad, message):
    scene = sd.Scene()
    quad_with_uvs(scene)
    try:
        disp = sd.Displacement(op="none", space="surface", height_map=bad, scale=0.1)
    except ValueError as e:  # rejected when the array is read
        assert "height_map" in str(e)
        return
    with pytest.raises(ValueError, match=message):
        sd.Tracer(scene, disp)


def test_height_map_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "no_such_map.png"
    with pytest.raises((ValueError, RuntimeError, OSError), match="no_such_map"):
        sd.Displacement(op="none", space="surface", height_map=str(missing))


def test_height_map_on_a_mesh_without_uvs_names_the_mesh():
    scene = sd.Scene()
    quad_with_uvs(scene, uvs=False, name="no-uv quad")
    disp = sd.Displacement(op="none", space="surface", height_map=np.ones((4, 4), dtype=np.float32), scale=0.1)
    with pytest.raises(ValueError, match="no-uv quad.*UVs"):
        sd.Tracer(scene, disp)


def test_space_arguments_are_checked():
    with pytest.raises(ValueError, match="space"):
        sd.Displacement(space="object")
    with pytest.raises(ValueError, match="height_map"):
        sd.Displacement(height_map=np.ones((2, 2), dtype=np.float32))  # world space
    with pytest.raises(ValueError, match="midlevel"):
        sd.Displacement(space="surface", midlevel=float("nan"))


def _write_pgm16(path, h):
    a = (np.clip(h, 0, 1) * 65535 + 0.5).astype(">u2")
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n65535\n" % (h.shape[1], h.shape[0]))
        f.write(a.tobytes())


@pytest.mark.parametrize("args, message", [
    (["--height-map", "{tmp}/missing.png"], "--height-map: cannot open texture"),
    (["--displace-space", "orbit"], "--displace-space: unknown space 'orbit'"),
    (["--displace-space", "world", "--height-map", "{tmp}/h.pgm"], "displaces in surface space"),
    (["--height-map", "{tmp}/h.pgm", "--midlevel", "nan"], "--midlevel must be finite"),
])
def test_cli_surface_errors(tmp_path, args, message):
    import subprocess
    from test_kernel_features import _cli
    _write_pgm16(tmp_path / "h.pgm", np.full((4, 4), 0.5))
    args = [a.format(tmp=tmp_path) for a in args]
    r = subprocess.run([_cli(), "render", "--size", "16x12", "--spp", "1", *args, "-o", str(tmp_path / "x.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and message in r.stderr, r.stderr


def test_cli_height_map_on_the_default_scene_names_the_mesh(tmp_path):
    """The built-in scene has no UVs on some mesh: the error names it (exit 2, no crash)."""
    import subprocess
    from test_kernel_features import _cli
    _write_pgm16(tmp_path / "h.pgm", np.full((4, 4), 0.5))
    r = subprocess.run([_cli(), "render", "--size", "16x12", "--spp", "1", "--height-map", str(tmp_path / "h.pgm"),
                        "-o", str(tmp_path / "x.png")], capture_output=True, text=True)
    assert r.returncode in (0, 2), r.stderr
    if r.returncode == 2:
        assert "needs texture coordinates" in r.stderr and "mesh '" in r.stderr


def test_gltf_extras_height_map(tmp_path):
    """A glTF material's extras.sdf_displace height map displaces in surface space only."""
    from gltf_fixtures import png_bytes, quads_gltf
    h = np.tile(np.linspace(0, 1, 8, dtype=np.float32), (8, 1))
    # A quad with UVs and an external 8-bit grey PNG as its height map.
    (tmp_path / "h.png").write_bytes(png_bytes(h))
    def material(height_texture):
        return {"name": "ramp", "extras": {"sdf_displace": {"height_texture": height_texture, "midlevel": 0.0,
                                                               "scale": 0.2}}}
    quads_gltf(tmp_path / "quad.gltf", [(0.0, 0)], [material(0)], images=[{"uri": "h.png"}])
    scene = sd.Scene.load(str(tmp_path / "quad.gltf"))
    xs = np.array([0.3, 0.5, 0.7], dtype=np.float32)
    origins = np.stack([xs, np.full(3, 0.5, np.float32), np.full(3, 1.0, np.float32)], axis=1)
    down = np.tile(np.array([0, 0, -1], dtype=np.float32), (3, 1))
    hits = sd.Tracer(scene, sd.Displacement(op="none", space="surface")).intersect(origins, down)
    texels = np.round(np.linspace(0, 1, 8) * 255) / 255
    expected = np.interp(xs * 8 - 0.5, np.arange(8), texels) * 0.2
    np.testing.assert_allclose(1.0 - hits["t"], expected, atol=1e-5)
    # A material naming a texture that does not exist: an error naming the material.
    quads_gltf(tmp_path / "bad.gltf", [(0.0, 0)], [material(5)], images=[{"uri": "h.png"}])
    with pytest.raises(Exception, match="ramp.*height_texture 5 does not exist"):
        sd.Scene.load(str(tmp_path / "bad.gltf"))


def isolated_holes(t):
    """Pixels that miss, or see more than 2% farther than all four neighbours, while those hit."""
    hit = np.isfinite(t)
    nb = np.stack([hit[:-2, 1:-1], hit[2:, 1:-1], hit[1:-1, :-2], hit[1:-1, 2:]]).all(0)
    centre = np.where(hit, t, 0)[1:-1, 1:-1]
    around = np.stack([t[:-2, 1:-1], t[2:, 1:-1], t[1:-1, :-2], t[1:-1, 2:]])
    deeper = hit[1:-1, 1:-1] & (centre > np.where(nb, around, 0).max(0) * 1.02)
    return int((nb & (~hit[1:-1, 1:-1] | deeper)).sum())


@pytest.mark.parametrize("name, height, scale", [
    ("uniform offset", np.ones((8, 8), dtype=np.float32), 0.06),  # a shell of no thickness
    ("tiny waves", wave_map(), 1e-5),
])
def test_thin_shells_have_no_holes(spot, name, height, scale):
    """Where the shell is thin next to its triangles the tetrahedra are slivers: float round-off in
    their clipping once left pinholes (hundreds per frame). The mesh displaced per vertex has none."""
    positions, normals, uvs, indices = spot
    scene = sd.Scene()
    scene.add_mesh(positions.astype(np.float32), indices.astype(np.int32), uvs=uvs.astype(np.float32),
                   normals=normals.astype(np.float32))
    tracer = sd.Tracer(scene, sd.Displacement(op="none", space="surface", height_map=height, scale=scale))
    diagonal = float(np.linalg.norm(positions.max(0) - positions.min(0)))
    center = (positions.max(0) + positions.min(0)) / 2
    o, d = camera_rays(center, 1.6 * diagonal, [0.3, 0.2, 1.0], 480, 360)
    t = tracer.intersect(o, d)["t"].reshape(360, 480)
    assert np.isfinite(t).sum() > 20000
    assert isolated_holes(t) == 0, name


@pytest.mark.parametrize("op", ["fbm", "cells", "ridged"])
def test_procedural_in_surface_space_is_evaluated_at_the_base_point(op):
    """Without a map, d = h(base point): straight down onto a quad the surface is z = h(x, y, 0),
    h from Displacement.evaluate (the operator alone, no marcher)."""
    scene = sd.Scene()
    quad_with_uvs(scene)
    disp = sd.Displacement(op=op, scale=0.05, freq=3.0, space="surface")
    rng = np.random.default_rng(3)
    xy = rng.uniform(0.05, 0.95, size=(500, 2)).astype(np.float32)
    origins = np.column_stack([xy, np.ones(len(xy), np.float32)])
    down = np.tile(np.array([0, 0, -1], dtype=np.float32), (len(xy), 1))
    hits = sd.Tracer(scene, disp).intersect(origins, down)
    h = disp.evaluate(np.column_stack([xy, np.zeros(len(xy), np.float32)]))
    np.testing.assert_allclose(1.0 - hits["t"], h, atol=2e-5)
