"""Array arguments: wrong dtypes and shapes raise TypeError / ValueError naming the argument;
float32 / int32 / uint32 C-contiguous input is read in place (no conversion), anything else
numeric is converted."""
import numpy as np
import pytest

import sdfdisplace as sd
from conftest import quad_arrays

conversions = sd._native._conversion_count


def test_zero_copy_input_is_not_converted():
    p, i = quad_arrays()
    uv = np.ascontiguousarray(p[:, :2])
    n = np.zeros_like(p)
    n[:, 2] = 1
    s = sd.Scene()
    before = conversions()
    s.add_mesh(p, i, uvs=uv, normals=n)
    s.add_mesh(p, i.astype(np.uint32))
    assert conversions() == before
    sd.intersect(s, sd.Displacement("none"), p + np.float32([0, 0, 1]), np.tile(np.float32([0, 0, -1]), (4, 1)))
    assert conversions() == before
    sd.Displacement().evaluate(p)
    assert conversions() == before


@pytest.mark.parametrize(
    "make",
    [
        lambda p: p.astype(np.float64),
        lambda p: np.asfortranarray(p),
        lambda p: p.astype(">f4"),
        lambda p: p.tolist(),
        lambda p: np.repeat(p, 2, axis=0)[::2],  # non-contiguous view
    ],
    ids=["float64", "fortran", "big-endian", "list", "strided"],
)
def test_other_inputs_are_converted(make):
    p, i = quad_arrays()
    s = sd.Scene()
    before = conversions()
    s.add_mesh(make(p), i)
    assert conversions() == before + 1
    assert s.bounds() == ((-0.5, -0.5, 0.0), (0.5, 0.5, 0.0))


def test_index_dtypes():
    p, i = quad_arrays()
    s = sd.Scene()
    before = conversions()
    s.add_mesh(p, i.astype(np.int64))
    s.add_mesh(p, i.astype(np.uint16))
    assert conversions() == before + 2
    with pytest.raises(TypeError, match="indices.*int32 or uint32"):
        s.add_mesh(p, i.astype(np.float32))
    with pytest.raises(ValueError, match="indices.*negative"):
        s.add_mesh(p, -i)
    with pytest.raises(ValueError, match=r"indices: value 4 is out of range \[0, 3\]"):
        s.add_mesh(p, i + 1)
    with pytest.raises(ValueError, match="indices.*32 bits"):
        s.add_mesh(p, i.astype(np.int64) + 2**33)
    assert s.mesh_count == 2


@pytest.mark.parametrize(
    "kwargs, error, pattern",
    [
        (dict(positions=np.zeros((4, 2), np.float32)), ValueError, r"positions: expected .* shape \(N, 3\), got shape \(4, 2\)"),
        (dict(positions=np.zeros(12, np.float32)), ValueError, r"positions: .*got shape \(12,\)"),
        (dict(positions=np.array([["a", "b", "c"]] * 4)), TypeError, "positions: expected a float32 array"),
        (dict(positions="hello"), TypeError, "positions"),
        (dict(positions=None), TypeError, "positions"),
        (dict(positions=[[0, 0, 0], [1, 0]]), TypeError, "positions"),
        (dict(indices=np.zeros((2, 4), np.int32)), ValueError, r"indices: .*\(N, 3\)"),
        (dict(indices=np.zeros((2, 3), bool)), TypeError, "indices"),
        (dict(uvs=np.zeros((4, 3), np.float32)), ValueError, r"uvs: .*\(N, 2\)"),
        (dict(uvs=np.zeros((3, 2), np.float32)), ValueError, r"uvs: expected 4 rows \(one per position\)"),
        (dict(normals=np.zeros((5, 3), np.float32)), ValueError, "normals: expected 4 rows"),
        (dict(normals=object()), TypeError, "normals"),
    ],
)
def test_bad_arrays_name_the_argument(kwargs, error, pattern):
    p, i = quad_arrays()
    args = dict(positions=p, indices=i)
    args.update(kwargs)
    s = sd.Scene()
    with pytest.raises(error, match=pattern):
        s.add_mesh(**args)
    assert s.mesh_count == 0


def test_vectors():
    with pytest.raises(ValueError, match="position: .*3 numbers"):
        sd.PointLight(position=(0, 1))
    with pytest.raises(TypeError, match="position"):
        sd.PointLight(position="abc")
    with pytest.raises(TypeError, match="position"):
        sd.PointLight(position=5)
    with pytest.raises(ValueError, match="position.*not finite"):
        sd.PointLight(position=(0, float("nan"), 0))
    light = sd.PointLight(position=np.array([1, 2, 3], np.float64))
    assert light.position == (1, 2, 3)


def test_degenerate_input_does_not_crash(tiny):
    s = sd.Scene()
    s.add_mesh(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32))
    assert s.triangle_count == 0
    with pytest.raises(ValueError, match="no triangles"):
        sd.render(s, tiny)
    p, i = quad_arrays()
    bad = p.copy()
    bad[0] = np.nan  # triangles touching vertex 0 are dropped when packed
    s.add_mesh(bad, i)
    s.add_mesh(np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.int32))  # zero area
    with pytest.raises(ValueError, match="no triangles"):
        sd.render(s, tiny)
    s.add_mesh(p + np.float32([0, 0, -1]), i)
    img = sd.render(s, tiny)
    assert np.isfinite(img.color).all()
    tracer = sd.Tracer(s, sd.Displacement())
    assert tracer.prim_count == 2 and any("degenerate" in w for w in tracer.warnings)
