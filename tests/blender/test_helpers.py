"""The add-on's plain-Python helpers (no bpy, no native module): plain pytest."""
import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "addon"))

from sdf_displace.helpers import (heightmap, imageio, locate, meshdata, metrics, nodespec,  # noqa: E402
                                  sidebyside, statsline, units)


# --- units ---------------------------------------------------------------------------------

def test_light_units():
    assert units.point_intensity(4.0 * math.pi) == pytest.approx(1.0)
    assert units.point_intensity(1000.0) == pytest.approx(79.577, rel=1e-4)
    assert units.sun_irradiance(3.5) == 3.5
    # Cycles 3.4: L = P / (4 A) (measured; see units.py).
    assert units.area_radiance(4.0 * 2.0 * 3.0, 2.0) == pytest.approx(3.0)
    assert units.area_radiance(10.0, 0.0) == 0.0
    assert units.area_radiance(math.pi * 2.0 * 3.0, 2.0, pi_normalized=True) == pytest.approx(3.0)


def test_spot_cones():
    inner, outer = units.spot_cones(math.radians(90.0), 0.0)
    assert outer == pytest.approx(math.radians(45.0)) and inner == pytest.approx(outer)
    inner, outer = units.spot_cones(math.radians(60.0), 1.0)
    assert inner == pytest.approx(0.0, abs=1e-6)
    inner, outer = units.spot_cones(math.radians(60.0), 0.15)
    cos_o = math.cos(outer)
    assert math.cos(inner) == pytest.approx(cos_o + 0.15 * (1.0 - cos_o))
    assert 0.0 < inner < outer


def test_area_shapes_keep_the_area():
    hu, hv = units.area_half_extents("SQUARE", 2.0, 5.0)
    assert (hu, hv) == (1.0, 1.0)
    hu, hv = units.area_half_extents("RECTANGLE", 2.0, 0.5)
    assert (hu, hv) == (1.0, 0.25)
    hu, hv = units.area_half_extents("DISK", 2.0, 9.0)
    assert 4.0 * hu * hv == pytest.approx(math.pi)  # a disk of diameter 2
    hu, hv = units.area_half_extents("ELLIPSE", 2.0, 1.0)
    assert 4.0 * hu * hv == pytest.approx(math.pi * 2.0 * 1.0 / 4.0)


def test_camera_fov_sensor_fit():
    # 50 mm on a 36 mm sensor, landscape: horizontal fit.
    t = units.camera_tan_half_fov_y(50.0, 36.0, 24.0, "AUTO", 1920, 1080)
    assert math.atan(t * 1920 / 1080) == pytest.approx(math.atan(18.0 / 50.0))
    # Portrait with AUTO: the sensor width fits the (larger) height.
    t = units.camera_tan_half_fov_y(50.0, 36.0, 24.0, "AUTO", 1080, 1920)
    assert t == pytest.approx(18.0 / 50.0)
    # VERTICAL uses the sensor height whatever the aspect.
    t = units.camera_tan_half_fov_y(50.0, 36.0, 24.0, "VERTICAL", 1920, 1080)
    assert t == pytest.approx(12.0 / 50.0)
    t = units.camera_tan_half_fov_y(50.0, 36.0, 24.0, "HORIZONTAL", 1000, 1000)
    assert t == pytest.approx(18.0 / 50.0)
    assert units.camera_fov_y_deg(50.0, 36.0, 24.0, "VERTICAL", 4, 3) == pytest.approx(
        math.degrees(2 * math.atan(0.24)))


def test_camera_shift_units():
    # Horizontal fit: Blender's shift is in image widths; the renderer's in heights.
    assert units.camera_shift(0.5, 0.1, "AUTO", 200, 100) == pytest.approx((1.0, 0.2))
    assert units.camera_shift(0.5, 0.1, "AUTO", 100, 200) == pytest.approx((0.5, 0.1))
    assert units.camera_shift(0.5, 0.1, "VERTICAL", 200, 100) == pytest.approx((0.5, 0.1))


def test_render_size():
    assert units.render_size(1920, 1080, 50) == (960, 540)
    assert units.render_size(3, 3, 1) == (1, 1)


def test_planar_depth():
    cos = units.pixel_cosines(4, 2, math.tan(math.radians(20.0)))
    assert cos.shape == (2, 4)
    assert np.all(cos <= 1.0) and np.all(cos > 0.8)
    assert cos[0, 0] == pytest.approx(cos[1, 3])  # symmetric about the centre
    ray = np.array([[2.0, np.inf, 3.0, 1.0], [1.0, 1.0, 1.0, 1.0]])
    z = units.planar_depth(ray, cos)
    assert z[0, 1] == units.BACKGROUND_DEPTH
    assert z[0, 0] == pytest.approx(2.0 * cos[0, 0])
    # A shifted camera: the shift moves the film, 2 tan per image height (kernel/core/camera.h).
    # Pixel (row 0, column 1) of a 4x2 image: sx = -0.5, so fx = (-0.5 + 2 * 0.25) * 0.5 = 0.
    shifted = units.pixel_cosines(4, 2, 0.5, shift_x=0.25)
    assert shifted[0, 1] == pytest.approx(1.0 / math.sqrt(1.0 + 0.25 ** 2))


def test_srgb_round_trip():
    x = np.linspace(0.0, 1.0, 101, dtype=np.float32)
    assert np.allclose(units.srgb_to_linear(units.linear_to_srgb(x)), x, atol=1e-5)
    assert units.linear_to_srgb(np.float32(0.5)) == pytest.approx(0.7353569, abs=1e-5)


def test_auto_camera_matches_cli_frame():
    # A unit cube around the origin: the camera sits 30 deg round from glTF +Z (Blender -Y)
    # towards +X and 20 deg up, at radius / sin(20 deg) for a landscape image.
    cam = units.auto_camera((-1, -1, -1), (1, 1, 1), 4.0 / 3.0)
    d = np.asarray(cam["position"]) - np.asarray(cam["look_at"])
    assert np.linalg.norm(d) == pytest.approx(math.sqrt(3.0) / math.sin(math.radians(20.0)))
    d /= np.linalg.norm(d)
    assert d[2] == pytest.approx(math.sin(math.radians(20.0)))
    assert d[0] > 0.0 and d[1] < 0.0
    assert math.degrees(math.atan2(d[0], -d[1])) == pytest.approx(30.0)
    sun = units.default_sun_direction()
    assert np.linalg.norm(sun) == pytest.approx(1.0) and sun[2] < 0.0


# --- node graphs ---------------------------------------------------------------------------

def _random_points(n=500, seed=1):
    return np.random.default_rng(seed).uniform(-2.0, 2.0, size=(n, 3))


def test_sinxyz_graph_is_exact():
    g = nodespec.displacement_graph("sinxyz", scale=0.02, freq=13.0)
    p = _random_points()
    h = 0.02 * np.sin(13 * p[:, 0]) * np.sin(13 * p[:, 1]) * np.sin(13 * p[:, 2])
    assert np.allclose(nodespec.evaluate_graph(g, p), 0.02 - h, atol=1e-12)
    assert g["offset"] == 0.02 and g["bound"] == 0.02
    g = nodespec.displacement_graph("sinxyz", scale=0.02, freq=13.0, offset=0.05)
    assert np.allclose(nodespec.evaluate_graph(g, p), 0.05 - h, atol=1e-12)


def _fake_noise(p):
    return 0.5 + 0.5 * np.sin(p[:, 0] * 1.3 + 2.0 * p[:, 1]) * np.cos(p[:, 2] * 0.7)


@pytest.mark.parametrize("op", ["fbm", "ridged"])
def test_octave_graphs_follow_the_kernel_sum(op):
    scale, freq, octaves, lac, gain, seed = 0.03, 5.0, 3, 2.5, 0.6, 7
    g = nodespec.displacement_graph(op, scale=scale, freq=freq, octaves=octaves, lacunarity=lac, gain=gain, seed=seed)
    p = _random_points()
    total, w_sum = 0.0, 0.0
    for k in range(octaves):
        n = 2.0 * _fake_noise(p * freq * lac ** k + np.asarray(nodespec.octave_offset(seed, k))) - 1.0
        term = 2.0 * np.abs(n) - 1.0 if op == "ridged" else n
        total = total + gain ** k * term
        w_sum += gain ** k
    h = np.clip(scale * total / w_sum, -scale, scale)
    assert np.allclose(nodespec.evaluate_graph(g, p, noise=_fake_noise), scale - h, atol=1e-12)


def test_cells_graph():
    g = nodespec.displacement_graph("cells", scale=0.05, freq=3.0)
    p = _random_points()

    def f1(q):
        return np.linalg.norm(q - np.round(q), axis=1)  # a stand-in distance field

    h = np.clip(0.05 * (1.0 - 2.0 * f1(3.0 * p) / nodespec.CELL_MAX), -0.05, 0.05)
    assert np.allclose(nodespec.evaluate_graph(g, p, voronoi=f1), 0.05 - h, atol=1e-12)


def test_none_graph_and_bad_op():
    g = nodespec.displacement_graph("none", scale=0.3)
    assert np.allclose(nodespec.evaluate_graph(g, _random_points(10)), 0.0)
    with pytest.raises(ValueError, match="op"):
        nodespec.displacement_graph("wobble")


def test_graph_nodes_are_known_types():
    for op in nodespec.OPS:
        g = nodespec.displacement_graph(op)
        names = {n["name"] for n in g["nodes"]}
        assert g["output"][0] in names
        for n in g["nodes"]:
            assert n["type"] in {"GEOMETRY", "SEPXYZ", "MATH", "VECTOR_MATH", "NOISE", "VORONOI"}
            for v in n["inputs"].values():
                if isinstance(v, tuple) and isinstance(v[0], str):
                    assert v[0] in names


# --- mesh data -----------------------------------------------------------------------------

def test_split_corners_only_at_seams():
    # Two triangles sharing an edge (vertices 1, 2); a UV seam at vertex 2.
    co = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=np.float32)
    loop_vertex = np.array([0, 1, 2, 1, 3, 2])
    tri_loops = np.array([[0, 1, 2], [3, 4, 5]])
    uv = np.array([[0, 0], [1, 0], [0, 1], [1, 0], [1, 1], [0.5, 1]], dtype=np.float32)
    out = meshdata.build_vertices(co, loop_vertex, tri_loops, loop_uv=uv)
    assert len(out["positions"]) == 5  # vertex 2 split in two, vertex 1 shared
    assert out["indices"].dtype == np.int32 and out["indices"].shape == (2, 3)
    for t in range(2):
        for c in range(3):
            l = tri_loops[t, c]
            i = out["indices"][t, c]
            assert np.array_equal(out["positions"][i], co[loop_vertex[l]])
            assert out["uvs"][i, 0] == uv[l, 0] and out["uvs"][i, 1] == pytest.approx(1.0 - uv[l, 1])
    plain = meshdata.build_vertices(co, loop_vertex, tri_loops)
    assert len(plain["positions"]) == 4 and plain["uvs"] is None and plain["normals"] is None


def test_split_corners_by_normal_and_negative_zero():
    loop_vertex = np.array([0, 0, 0])
    n = np.array([[0, 0, 1], [-0.0, 0, 1], [1, 0, 0]], dtype=np.float32)
    src, first, inv = meshdata.split_corners(loop_vertex, loop_normal=n)
    assert len(src) == 2 and inv[0] == inv[1] != inv[2]


def test_transforms():
    m = np.array([[2, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]], dtype=np.float64)
    p = meshdata.transform_points(m, [[1, 1, 1]])
    assert np.allclose(p, [[3, 3, 4]])
    n = meshdata.transform_normals(m, [[1, 1, 0]])
    assert np.allclose(n, np.array([[0.5, 1, 0]]) / np.linalg.norm([0.5, 1, 0]))


# --- metrics -------------------------------------------------------------------------------

def test_iou_and_depth_and_normals():
    a = np.zeros((4, 4), bool)
    b = np.zeros((4, 4), bool)
    a[:2] = True
    b[1:3] = True
    assert metrics.iou(a, b) == pytest.approx(4 / 12)
    assert metrics.iou(np.zeros((2, 2), bool), np.zeros((2, 2), bool)) == 1.0
    da = np.full((4, 4), 2.0)
    db = np.full((4, 4), 2.5)
    assert metrics.median_relative_depth_difference(da, db, a & b) == pytest.approx(0.2)
    assert math.isnan(metrics.median_relative_depth_difference(da, db, np.zeros((4, 4), bool)))
    na = np.zeros((4, 4, 3))
    na[..., 2] = 1.0
    nb = np.zeros((4, 4, 3))
    nb[..., 0] = 2.0
    nb[..., 2] = 2.0
    assert metrics.mean_normal_angle_deg(na, nb, a | b) == pytest.approx(45.0)
    assert np.array_equal(metrics.hit_mask_from_normal(nb), np.ones((4, 4), bool))
    assert not metrics.hit_mask_from_depth(np.array([1e10]))[0]


def test_rmse_psnr():
    a = np.zeros((2, 2, 4))
    b = np.zeros((2, 2, 4))
    b[..., :3] = 0.1
    b[..., 3] = 5.0  # alpha is ignored
    assert metrics.rmse(a, b) == pytest.approx(0.1)
    assert metrics.psnr(a, b) == pytest.approx(20.0)
    assert metrics.psnr(a, a) == float("inf")


# --- images --------------------------------------------------------------------------------

def test_exr_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    ch = {"R": rng.random((5, 7)).astype(np.float32), "Z": np.full((5, 7), 1e10, np.float32),
          "N.X": -rng.random((5, 7)).astype(np.float32)}
    path = str(tmp_path / "x.exr")
    imageio.write_exr(path, ch)
    back = imageio.read_exr(path)
    assert sorted(back) == sorted(ch)
    for k in ch:
        assert np.array_equal(back[k], ch[k])


def test_exr_zip_reader(tmp_path):
    # ZIP blocks built by hand the way OpenEXR does it (16 scanlines a block; a block that
    # does not shrink is stored raw).
    import struct
    import zlib

    w, h = 3, 17
    r = np.arange(w * h, dtype=np.float32).reshape(h, w)

    def zip_block(rows):
        raw = np.frombuffer(rows.astype("<f4").tobytes(), dtype=np.uint8)
        inter = np.concatenate([raw[0::2], raw[1::2]]).astype(np.int64)
        pred = inter.copy()
        pred[1:] = (inter[1:] - inter[:-1] + 128) % 256
        packed = zlib.compress(pred.astype(np.uint8).tobytes())
        return packed if len(packed) < raw.size else raw.tobytes()  # OpenEXR's rule

    def attr(name, type_, value):
        return name.encode() + b"\0" + type_.encode() + b"\0" + struct.pack("<i", len(value)) + value

    box = struct.pack("<iiii", 0, 0, w - 1, h - 1)
    header = (struct.pack("<ii", 20000630, 2) + attr("channels", "chlist", b"R\0" + struct.pack("<iB3xii", 2, 0, 1, 1) + b"\0")
              + attr("compression", "compression", b"\x03") + attr("dataWindow", "box2i", box)
              + attr("displayWindow", "box2i", box) + attr("lineOrder", "lineOrder", b"\0")
              + attr("pixelAspectRatio", "float", struct.pack("<f", 1)) + b"\0")
    blocks = [zip_block(r[0:16]), zip_block(r[16:17])]
    first = len(header) + 16
    offsets = struct.pack("<2Q", first, first + 8 + len(blocks[0]))
    body = b"".join(struct.pack("<ii", y, len(b)) + b for y, b in zip((0, 16), blocks))
    path = tmp_path / "z.exr"
    path.write_bytes(header + offsets + body)
    assert np.array_equal(imageio.read_exr(str(path))["R"], r)


def test_png_and_side_by_side(tmp_path):
    a = np.zeros((40, 60, 4), np.float32)
    a[..., :3] = 0.18
    b = a.copy()
    b[10:20, 10:20, :3] = 0.5
    img = sidebyside.side_by_side(a, b)
    assert img.shape == (40, 3 * 60 + 8, 3) and img.dtype == np.uint8
    diff_panel = img[:, 2 * 64:]
    assert diff_panel[15, 15].max() > 200  # |0.5 - 0.18| x 4 > 1: white
    assert diff_panel[30, 30].max() == 0
    assert sidebyside.text_mask("SDF 1.0").any()
    path = str(tmp_path / "s.png")
    imageio.write_png(path, img)
    assert imageio.read_png_size(path) == (img.shape[1], img.shape[0])


# --- module search -------------------------------------------------------------------------

def test_locate_prefers_env_then_bundled_then_build(tmp_path):
    clone = tmp_path / "clone"
    addon = clone / "addon" / "sdf_displace"
    (addon / "lib" / "sdfdisplace").mkdir(parents=True)
    (clone / "CMakeLists.txt").write_text("")
    (clone / "build" / "python" / "sdfdisplace").mkdir(parents=True)
    (clone / "build-x" / "python" / "sdfdisplace").mkdir(parents=True)
    env = tmp_path / "env"
    (env / "sdfdisplace").mkdir(parents=True)
    dirs = locate.candidate_dirs(str(addon), {locate.ENV_DIR: str(env)})
    assert dirs == [str(env), str(addon / "lib"), str(clone / "build" / "python"), str(clone / "build-x" / "python")]
    assert locate.clone_root(str(addon)) == str(clone)
    assert "sdfdisplace" in locate.describe_search(str(addon))
    assert locate.candidate_dirs(str(tmp_path / "nowhere" / "a" / "b"), {}) == []


def test_device_peak_from_stats_texts():
    peak = statsline.DevicePeak()
    peak(None)  # Blender 3.4 passes no text
    assert peak.peak_mb is None
    for text in ("Remaining: 00:00.00 | Mem: 2M | Sample 1/2", "Mem: 1.5G | Sample 2/2",
                 "Mem: 300M | Finished", "Synchronizing object | Suzanne"):
        peak(text, None)
    assert peak.peak_mb == pytest.approx(1536.0)


def test_numpy_2_is_refused_by_name():
    assert locate.numpy_problem("1.26.4") is None and locate.numpy_problem("1.24.2") is None
    assert "numpy 2.4.6" in locate.numpy_problem("2.4.6")


# --- height maps ---------------------------------------------------------------------------

def test_height_from_pixels_flips_and_weighs():
    px = np.zeros((2, 3, 4), np.float32)  # bottom row first, as Blender's buffers
    px[0, :, 0] = 1.0                       # bottom row red
    px[1, :, 1] = 1.0                       # top row green
    px[..., 3] = 0.25
    h = heightmap.height_from_pixels(px)
    np.testing.assert_allclose(h[0], 0.7152, rtol=1e-6)  # top row first: green's luminance weight
    np.testing.assert_allclose(h[1], 0.2126, rtol=1e-6)
    np.testing.assert_array_equal(heightmap.height_from_pixels(px, "Alpha"), np.full((2, 3), 0.25, np.float32))
    grey = np.repeat(np.array([[0.1], [0.7]], np.float32)[:, :, None], 3, axis=2)
    np.testing.assert_array_equal(heightmap.height_from_pixels(grey)[:, 0], np.float32([0.7, 0.1]))


def test_srgb_decode_and_scale():
    assert heightmap.srgb_to_linear(np.float32(0.5)) == pytest.approx(0.21404, abs=1e-5)
    assert heightmap.srgb_to_linear(np.float32(0.02)) == pytest.approx(0.02 / 12.92)
    px = np.full((1, 1, 3), 0.5, np.float32)
    assert heightmap.decode(px, False, "Non-Color")[0] is px
    assert heightmap.decode(px, True, "sRGB")[0] is px  # float buffers are linear already
    assert heightmap.decode(px, False, "Filmic Log")[1]
    m = np.diag([2.0, 2.0, 2.0, 1.0])
    assert heightmap.uniform_scale(m) == (pytest.approx(2.0), True)
    assert heightmap.uniform_scale(np.diag([1.0, 2.0, 4.0, 1.0]))[1] is False


def test_bilinear_sampling_at_texel_centres():
    h = np.arange(12, dtype=np.float32).reshape(3, 4)
    assert heightmap.sample_bilinear(h, 0.5 / 4, 1.0 - 0.5 / 3) == pytest.approx(0.0)
    assert heightmap.sample_bilinear(h, 1.0 / 4, 1.0 - 0.5 / 3) == pytest.approx(0.5)
    assert heightmap.array_digest(h) != heightmap.array_digest(h + 1) and heightmap.array_digest(None)
