"""Material (and its texture), light validation, Camera (and from_matrix)."""
import math

import numpy as np
import pytest

import sdfdisplace as sd


def test_material_defaults_and_values():
    m = sd.Material()
    assert m.base_color == (0.8, 0.8, 0.8) and m.roughness == 0.5 and m.metallic == 0.0
    assert m.emission == (0, 0, 0) and m.base_color_texture is None and m.name == ""
    e = sd.Material(base_color=(1, 0, 0), roughness=0.2, metallic=1, emission=(5, 5, 5), name="lamp")
    assert e.emission == (5, 5, 5) and e.roughness == 0.2 and e.name == "lamp"
    assert "lamp" in repr(e)


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(roughness=1.5), r"roughness = 1.5 is out of range \[0, 1\]"),
        (dict(metallic=-0.1), r"metallic = -0.1 is out of range \[0, 1\]"),
        (dict(base_color=(2, 0, 0)), r"base_color .* \[0, 1\]"),
        (dict(emission=(-1, 0, 0)), "emission"),
        (dict(base_color=(1, 0)), "base_color"),
    ],
)
def test_material_errors(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        sd.Material(**kwargs)


def test_material_texture_from_arrays():
    rgb8 = np.full((4, 8, 3), 255, np.uint8)
    m = sd.Material(base_color_texture=rgb8)
    tex = m.base_color_texture
    assert tex.shape == (4, 8, 3) and tex.dtype == np.float32 and np.allclose(tex, 1.0)
    half = np.full((2, 2, 4), 0.5, np.float32)  # floats are linear, kept as they are
    assert np.allclose(sd.Material(base_color_texture=half).base_color_texture, 0.5)
    srgb_mid = sd.Material(base_color_texture=np.full((1, 1, 3), 188, np.uint8)).base_color_texture
    assert srgb_mid[0, 0, 0] == pytest.approx(0.5, abs=0.01)  # sRGB 188 is linear ~0.5
    grey = sd.Material(base_color_texture=np.zeros((3, 3), np.uint8)).base_color_texture
    assert grey.shape == (3, 3, 1)
    with pytest.raises(ValueError, match="base_color_texture.*shape"):
        sd.Material(base_color_texture=np.zeros((4, 4, 5), np.uint8))
    with pytest.raises(TypeError, match="base_color_texture"):
        sd.Material(base_color_texture=np.zeros((4, 4, 3), np.int8))


def test_material_texture_from_file(tmp_path):
    path = tmp_path / "tex.png"
    sd.Image.from_color(np.full((4, 4, 3), 0.5, np.float32)).save(path)
    m = sd.Material(base_color_texture=path)
    assert m.base_color_texture == str(path)
    with pytest.raises(FileNotFoundError):
        sd.Material(base_color_texture=tmp_path / "missing.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    with pytest.raises(OSError):
        sd.Material(base_color_texture=bad)


def test_textured_material_renders(tiny):
    s = sd.Scene()
    p = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    i = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    red = np.zeros((2, 2, 3), np.uint8)
    red[..., 0] = 255
    mat = sd.Material(base_color=(1, 1, 1), base_color_texture=red)
    s.add_mesh(p, i, uvs=uv, material=mat)
    s.add_mesh(p + np.float32([0, 0, -0.5]), i, uvs=uv, material=mat)  # the texture is stored once
    s.set_camera(sd.Camera((0, 0, 3), (0, 0, 0)))
    img = sd.render(s, tiny, sd.Displacement("none"))
    albedo = img.albedo[img.prim_id >= 0]
    assert albedo[:, 0].mean() > 0.9 and albedo[:, 1].max() < 0.05


@pytest.mark.parametrize(
    "make, pattern",
    [
        (lambda: sd.PointLight((0, 0, 0), intensity=-1), "intensity"),
        (lambda: sd.PointLight((0, 0, 0), radius=-1), "radius"),
        (lambda: sd.PointLight((0, 0, 0), color=(-1, 1, 1)), "color"),
        (lambda: sd.SpotLight((0, 0, 0), (0, 0, 0)), "direction.*non-zero"),
        (lambda: sd.SpotLight((0, 0, 0), (0, -1, 0), outer_cone=2.0), "outer_cone"),
        (lambda: sd.SpotLight((0, 0, 0), (0, -1, 0), inner_cone=0.9, outer_cone=0.5), "inner_cone"),
        (lambda: sd.SunLight((0, -1, 0), angle=-0.1), "angle"),
        (lambda: sd.AreaLight((0, 0, 0), (1, 0, 0), (2, 0, 0)), "u_axis, v_axis"),
    ],
)
def test_light_errors(make, pattern):
    with pytest.raises(ValueError, match=pattern):
        make()


def test_light_base_class_is_abstract():
    with pytest.raises(TypeError):
        sd.Light()


def test_camera():
    c = sd.Camera(position=(1, 2, 3), look_at=(0, 0, 0), up=(0, 0, 1), fov_y_deg=50, clip_near=0.01)
    assert c.position == (1, 2, 3) and c.look_at == (0, 0, 0) and c.up == (0, 0, 1)
    assert c.fov_y_deg == 50 and c.clip_near == 0.01 and math.isinf(c.clip_far)
    assert c.shift_x == 0 and c.shift_y == 0


def test_camera_matrix_round_trip():
    c = sd.Camera(position=(1, 2, 3), look_at=(0, 0.5, 0), up=(0, 1, 0), fov_y_deg=35)
    m = c.matrix()
    assert m.shape == (4, 4) and np.allclose(m[3], (0, 0, 0, 1))
    assert np.allclose(m[:3, :3] @ m[:3, :3].T, np.eye(3), atol=1e-6)
    forward = -m[:3, 2]
    assert np.allclose(forward, np.subtract((0, 0.5, 0), (1, 2, 3)) / np.linalg.norm((1, 1.5, 3)), atol=1e-6)
    c2 = sd.Camera.from_matrix(m, fov_y_deg=35)
    assert c2.position == pytest.approx(c.position)
    assert np.allclose(c2.matrix(), m, atol=1e-6)


def test_camera_from_blender_like_matrix():
    # Blender: Z up; a camera at (0, -5, 0) looking along +Y has local -Z = +Y, local +Y = +Z.
    m = np.array([[1, 0, 0, 0], [0, 0, -1, -5], [0, 1, 0, 0], [0, 0, 0, 1]], float)
    c = sd.Camera.from_matrix(m)
    assert c.position == (0, -5, 0)
    assert np.allclose(np.subtract(c.look_at, c.position), (0, 1, 0))
    assert c.up == pytest.approx((0, 0, 1))


@pytest.mark.parametrize(
    "make, error, pattern",
    [
        (lambda: sd.Camera((0, 0, 0), (0, 0, 0)), ValueError, "look_at"),
        (lambda: sd.Camera((0, 0, 0), (0, 1, 0)), ValueError, "up.*parallel"),
        (lambda: sd.Camera((0, 0, 1), (0, 0, 0), fov_y_deg=180), ValueError, "fov_y_deg"),
        (lambda: sd.Camera((0, 0, 1), (0, 0, 0), clip_near=2, clip_far=1), ValueError, "clip_far"),
        (lambda: sd.Camera.from_matrix(np.eye(3)), ValueError, "matrix.*4x4"),
        (lambda: sd.Camera.from_matrix(np.ones((4, 4))), ValueError, "matrix.*last row"),
        (lambda: sd.Camera.from_matrix("eye"), TypeError, "matrix"),
    ],
)
def test_camera_errors(make, error, pattern):
    with pytest.raises(error, match=pattern):
        make()
