"""The device setting from Python: names, errors for devices a build or machine lacks, and the
portable device (the GPU backends' BVH traversal, on the CPU) giving the Embree device's hits
and images."""
import numpy as np
import pytest

import sdfdisplace as sd


def suzanne(models):
    return sd.Scene.load(str(models / "suzanne.glb"))


def test_compiled_devices_lists_the_cpu_ones():
    names = sd.compiled_devices()
    assert names[:2] == ["embree", "portable"]
    assert set(names) <= {"embree", "portable", "cuda", "metal"}


def test_settings_device_round_trips_and_rejects_unknown_names():
    s = sd.RenderSettings(device="portable")
    assert s.device == "portable" and "device='portable'" in repr(s)
    s.device = "embree"
    assert s.device == "embree"
    with pytest.raises(ValueError, match="device: unknown device 'gpu'"):
        s.device = "gpu"
    with pytest.raises(ValueError, match="unknown device"):
        sd.Tracer(sd.Scene.default(), sd.Displacement("none"), device="vulkan")


@pytest.mark.parametrize("name", ["cuda", "metal"])
def test_a_missing_gpu_device_is_named(name):
    """A device not compiled in is a ValueError; a compiled one without its GPU a RuntimeError;
    both name the device. On a machine that has the GPU there is nothing to check here."""
    try:
        sd.Tracer(sd.Scene.default(), sd.Displacement("none"), device=name)
    except ValueError as e:
        assert name not in sd.compiled_devices()
        assert f"device '{name}'" in str(e)
        return
    except RuntimeError as e:
        assert name in sd.compiled_devices()
        assert f"device '{name}'" in str(e)
        return
    pytest.skip(f"this machine has a {name} GPU: see the device's own tests")


def test_portable_tracer_gives_embree_hits(models):
    scene = suzanne(models)
    disp = sd.Displacement("ridged", scale=0.02, freq=8.0)
    embree = sd.Tracer(scene, disp)
    assert embree.device == "embree"
    points = embree.triangles().reshape(-1, 3)
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, scale = (lo + hi) / 2, np.linalg.norm(hi - lo)
    # From a sphere around the mesh towards points of its box: hits, grazes and misses.
    rng = np.random.default_rng(5)
    v = rng.normal(size=(20000, 3))
    origins = centre + 1.5 * scale * v / np.linalg.norm(v, axis=1, keepdims=True)
    dirs = rng.uniform(lo, hi, (20000, 3)) - origins
    a = embree.intersect(origins, dirs)
    b = sd.Tracer(scene, disp, device="portable").intersect(origins, dirs)
    hit = np.isfinite(a["t"])
    assert 0.2 < hit.mean() < 0.95
    assert np.array_equal(hit, np.isfinite(b["t"]))
    assert np.max(np.abs(a["t"][hit] - b["t"][hit]) * np.linalg.norm(dirs[hit], axis=1)) <= 1e-5 * scale


def test_portable_render_matches_embree(models):
    scene = suzanne(models)
    disp = sd.Displacement("sinxyz", scale=0.02, freq=20.0)
    s = sd.RenderSettings(width=64, height=48, spp=2, bounces=2)
    a = sd.render(scene, s, disp)
    s.device = "portable"
    b = sd.render(scene, s, disp)
    ca, cb = a.color[..., :3], b.color[..., :3]
    assert np.isfinite(cb).all()
    close = np.max(np.abs(ca - cb), axis=-1) <= 1e-3
    assert close.mean() >= 0.99
    assert np.abs(ca - cb).mean() <= 1e-3 * np.abs(ca).mean()
