"""Displacement: every operator, its bound and Lipschitz constant, the offset rule,
parameter validation and the batch evaluator."""
import numpy as np
import pytest

import sdfdisplace as sd


def test_ops():
    assert sd.Displacement.ops == ("none", "sinxyz", "fbm", "cells", "ridged")


def test_defaults():
    d = sd.Displacement()
    assert (d.op, d.scale, d.freq, d.octaves, d.lacunarity, d.gain, d.seed) == ("sinxyz", 0.01, 40.0, 4, 2.0, 0.5, 0)
    assert d.bound == 0.01 and d.offset == 0.01  # offset None: r = H
    assert d.lipschitz == pytest.approx(0.4)  # scale * freq for sinxyz
    assert "sinxyz" in repr(d)


@pytest.mark.parametrize("op", sd.Displacement.ops)
def test_every_op(op):
    d = sd.Displacement(op, scale=0.05, freq=3.0, octaves=3, seed=7)
    assert d.op == op
    rng = np.random.default_rng(1)
    pts = rng.uniform(-2, 2, (2000, 3)).astype(np.float32)
    h, g = d.evaluate(pts, gradient=True)
    assert h.shape == (2000,) and g.shape == (2000, 3) and h.dtype == np.float32
    if op == "none":
        assert d.bound == 0 and d.lipschitz == 0 and np.all(h == 0)
        return
    assert d.bound == pytest.approx(0.05)
    assert np.all(np.abs(h) <= d.bound * (1 + 1e-6))
    assert h.std() > 0.002  # not flat
    # The gradient is bounded by the Lipschitz constant ...
    assert np.all(np.linalg.norm(g, axis=1) <= d.lipschitz * (1 + 1e-4))
    # ... and matches central differences where h is smooth (cells and ridged have creases).
    eps = 1e-3
    fd = np.stack([(d.evaluate(pts + eps * e) - d.evaluate(pts - eps * e)) / (2 * eps) for e in np.eye(3, dtype=np.float32)], 1)
    close = np.linalg.norm(fd - g, axis=1) <= 0.02 * d.lipschitz
    assert close.mean() > 0.9


def test_sinxyz_formula():
    d = sd.Displacement("sinxyz", scale=0.2, freq=5.0)
    p = np.random.default_rng(2).uniform(-1, 1, (100, 3)).astype(np.float32)
    ref = 0.2 * np.sin(5 * p[:, 0]) * np.sin(5 * p[:, 1]) * np.sin(5 * p[:, 2])
    assert np.allclose(d.evaluate(p), ref, atol=1e-6)


def test_explicit_offset():
    d = sd.Displacement("fbm", scale=0.1, freq=2.0, offset=0.25)
    assert d.offset == 0.25 and d.bound == pytest.approx(0.1)
    assert sd.Displacement("none", offset=0.0).offset == 0.0


@pytest.mark.parametrize(
    "kwargs, error, pattern",
    [
        (dict(op="wobble"), ValueError, "op: unknown operator 'wobble'.*sinxyz"),
        (dict(scale=-1.0), ValueError, "scale = -1 is out of range"),
        (dict(scale=float("inf")), ValueError, "scale"),
        (dict(freq=0.0), ValueError, r"freq = 0 is out of range.*\(0, 1e\+?0?6\]"),
        (dict(op="fbm", octaves=0), ValueError, r"octaves = 0 is out of range.*\[1, 16\]"),
        (dict(op="ridged", octaves=17), ValueError, "octaves"),
        (dict(op="fbm", lacunarity=0.5), ValueError, "lacunarity"),
        (dict(op="fbm", gain=1.5), ValueError, "gain"),
        (dict(offset=-0.1), ValueError, "offset = -0.1 is out of range"),
        (dict(offset="big"), TypeError, "offset"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(seed=2**32), ValueError, "seed"),
    ],
)
def test_bad_parameters(kwargs, error, pattern):
    with pytest.raises(error, match=pattern):
        sd.Displacement(**kwargs)


def test_evaluate_errors():
    with pytest.raises(ValueError, match="points"):
        sd.Displacement().evaluate(np.zeros((3, 2), np.float32))
    with pytest.raises(TypeError, match="points"):
        sd.Displacement().evaluate("here")
