"""Scene: construction, add_mesh (arrays, transform, materials), lights, environment, camera,
bounds and glTF loading."""
import numpy as np
import pytest

import sdfdisplace as sd
from conftest import quad_arrays


def test_empty_scene():
    s = sd.Scene()
    assert s.mesh_count == 0 and s.triangle_count == 0 and s.material_count == 0
    assert s.bounds() is None
    assert s.camera is None and s.lights == [] and s.warnings == []
    assert "Scene(" in repr(s)


def test_add_mesh_and_bounds():
    s = sd.Scene()
    p, i = quad_arrays(2.0, z=0.5)
    assert s.add_mesh(p, i, name="quad") == 0
    assert s.add_mesh(p + 10, i.astype(np.uint32)) == 1
    assert s.mesh_count == 2 and s.triangle_count == 4 and s.mesh_names == ["quad", ""]
    lo, hi = s.bounds()
    assert lo == pytest.approx((-1, -1, 0.5)) and hi == pytest.approx((11, 11, 10.5))


def test_add_mesh_with_uvs_normals():
    s = sd.Scene()
    p, i = quad_arrays()
    uv = p[:, :2] + 0.5
    n = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    s.add_mesh(p, i, uvs=uv, normals=n)
    assert s.triangle_count == 2


def test_transform_is_numpy_convention():
    s = sd.Scene()
    p, i = quad_arrays(1.0)
    m = np.eye(4)
    m[:3, 3] = (5, 0, 0)  # translate x by 5
    m[:3, :3] *= 2  # then scale 2 (M @ [x, y, z, 1])
    s.add_mesh(p, i, transform=m)
    lo, hi = s.bounds()
    assert lo == pytest.approx((4, -1, 0)) and hi == pytest.approx((6, 1, 0))


def test_mirror_transform_keeps_geometry():
    s = sd.Scene()
    p, i = quad_arrays(1.0)
    s.add_mesh(p + np.float32([0, 0, 1]), i, transform=np.diag([1.0, 1.0, -1.0, 1.0]))
    lo, hi = s.bounds()
    assert lo[2] == pytest.approx(-1) and hi[2] == pytest.approx(-1)


def test_bad_transform():
    s = sd.Scene()
    p, i = quad_arrays()
    with pytest.raises(ValueError, match="transform"):
        s.add_mesh(p, i, transform=np.eye(3))
    with pytest.raises(ValueError, match="transform.*last row"):
        m = np.eye(4)
        m[3, 0] = 1
        s.add_mesh(p, i, transform=m)
    with pytest.raises(ValueError, match="transform.*singular"):
        s.add_mesh(p, i, transform=np.diag([1.0, 0.0, 1.0, 1.0]))
    with pytest.raises(TypeError, match="transform"):
        s.add_mesh(p, i, transform="identity")
    assert s.mesh_count == 0


def test_materials_per_triangle():
    s = sd.Scene()
    p, i = quad_arrays()
    red, blue = sd.Material(base_color=(1, 0, 0)), sd.Material(base_color=(0, 0, 1))
    s.add_mesh(p, i, materials=[red, blue], material_ids=np.array([0, 1], np.int32))
    assert s.material_count == 2
    s.add_mesh(p, i, material=red)
    s.add_mesh(p, i, materials=[blue])
    s.add_mesh(p, i)  # the default material, added once
    s.add_mesh(p, i)
    assert s.material_count == 5


def test_material_argument_errors():
    s = sd.Scene()
    p, i = quad_arrays()
    m = sd.Material()
    with pytest.raises(ValueError, match="material"):
        s.add_mesh(p, i, material=m, materials=[m])
    with pytest.raises(ValueError, match="material_ids"):
        s.add_mesh(p, i, material_ids=[0, 0])
    with pytest.raises(ValueError, match="material_ids.*required"):
        s.add_mesh(p, i, materials=[m, m])
    with pytest.raises(ValueError, match=r"material_ids.*out of range \[0, 1\]"):
        s.add_mesh(p, i, materials=[m, m], material_ids=[0, 2])
    with pytest.raises(ValueError, match="material_ids.*2 rows"):
        s.add_mesh(p, i, materials=[m, m], material_ids=[0, 1, 1])
    with pytest.raises(TypeError, match="material"):
        s.add_mesh(p, i, material="red")
    with pytest.raises(TypeError, match="materials"):
        s.add_mesh(p, i, materials=[m, 3], material_ids=[0, 1])
    with pytest.raises(ValueError, match="materials.*empty"):
        s.add_mesh(p, i, materials=[])
    assert s.mesh_count == 0 and s.material_count == 0


def test_lights():
    s = sd.Scene()
    lights = [
        sd.PointLight((0, 1, 0), color=(1, 0.5, 0.5), intensity=3, radius=0.1),
        sd.SpotLight((0, 2, 0), (0, -1, 0), intensity=5, inner_cone=0.2, outer_cone=0.5),
        sd.SunLight((0, -2, 0), intensity=2, angle=0.02),
        sd.AreaLight((0, 3, 0), u_axis=(0.5, 0, 0), v_axis=(0, 0, 0.5), intensity=4),
    ]
    for k, light in enumerate(lights):
        assert s.add_light(light) == k
    got = s.lights
    assert [type(l) for l in got] == [sd.PointLight, sd.SpotLight, sd.SunLight, sd.AreaLight]
    assert all(isinstance(l, sd.Light) for l in got)
    assert got[0].position == (0, 1, 0) and got[0].radius == pytest.approx(0.1) and got[0].intensity == 3
    assert got[1].direction == (0, -1, 0) and got[1].outer_cone == pytest.approx(0.5)
    assert got[2].direction == (0, -1, 0) and got[2].angle == pytest.approx(0.02)
    assert got[3].direction == pytest.approx((0, -1, 0))  # cross(u, v) = cross(x, z) = -y
    assert "SpotLight(" in repr(got[1])
    s.clear_lights()
    assert s.lights == []
    with pytest.raises(TypeError, match="light"):
        s.add_light("sun")


def test_environment(tmp_path):
    s = sd.Scene()
    s.set_environment(color=(0.1, 0.2, 0.3), strength=2.0)
    sky = np.zeros((8, 16, 3), np.float32) + 0.5
    path = tmp_path / "sky.exr"
    sd.Image.from_color(sky).save(path)
    s.set_environment(path=path)
    s.set_environment(path=str(path), color=(1, 1, 1))
    with pytest.raises(ValueError, match="color, path"):
        s.set_environment()
    with pytest.raises(ValueError, match="strength"):
        s.set_environment(color=(1, 1, 1), strength=-1)
    with pytest.raises(ValueError, match="color"):
        s.set_environment(color=(-1, 0, 0))
    with pytest.raises(FileNotFoundError):
        s.set_environment(path=tmp_path / "missing.exr")


def test_camera_set_and_clear():
    s = sd.Scene()
    cam = sd.Camera((0, 0, 5), (0, 0, 0), fov_y_deg=30)
    s.set_camera(cam)
    assert s.camera.position == (0, 0, 5) and s.camera.fov_y_deg == 30
    s.set_camera(None)
    assert s.camera is None
    with pytest.raises(TypeError, match="camera"):
        s.set_camera((0, 0, 5))


def test_load_gltf(models):
    s = sd.Scene.load(models / "suzanne.glb")
    assert s.triangle_count == 968
    lo, hi = s.bounds()
    assert np.all(np.array(hi) - np.array(lo) > 1.0)
    textured = sd.Scene.load(str(models / "spot.glb"))  # str or PathLike
    assert textured.triangle_count == 5856 and textured.material_count >= 1


def test_load_errors(tmp_path):
    with pytest.raises(FileNotFoundError) as e:
        sd.Scene.load(tmp_path / "nope.glb")
    assert e.value.filename.endswith("nope.glb")
    with pytest.raises(IsADirectoryError):
        sd.Scene.load(tmp_path)
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"this is not a glTF file")
    with pytest.raises(OSError, match="bad.glb"):
        sd.Scene.load(bad)
    with pytest.raises(TypeError):
        sd.Scene.load(42)


def test_default_scene():
    s = sd.Scene.default()
    assert s.mesh_count == 2 and s.camera is not None and len(s.lights) >= 1
