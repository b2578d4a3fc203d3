"""sdfdisplace.Renderer (build once, render many), previews, keep_partial, progress with phases
and cancelling a million-triangle build."""
import threading
import time

import numpy as np
import pytest

import sdfdisplace as sd
from conftest import quad_arrays

DISP = sd.Displacement("fbm", scale=0.05, freq=4)


def settings(**kw):
    kw.setdefault("spp", 2)
    return sd.RenderSettings(width=48, height=36, bounces=2, **kw)


def same(a, b):
    for name in ("color", "depth", "normal", "albedo", "prim_id"):
        x, y = getattr(a, name), getattr(b, name)
        if x.shape != y.shape or x.tobytes() != y.tobytes():
            return False
    return True


def two_quads(color=(0.8, 0.8, 0.8), sun=2.0, camera=None):
    scene = sd.Scene()
    p, i = quad_arrays()
    scene.add_mesh(p, i, material=sd.Material(base_color=color, roughness=0.5))
    scene.add_mesh(p * 0.5 + np.float32([0.3, 0.2, 0.3]), i, material=sd.Material(base_color=(0.2, 0.5, 0.9)))
    scene.set_camera(camera or sd.Camera(position=(0, 0, 3), look_at=(0, 0, 0)))
    scene.add_light(sd.SunLight(direction=(0.2, -0.3, -1), intensity=sun))
    return scene


def test_renderer_equals_render():
    scene = two_quads()
    r = sd.Renderer(scene, DISP, settings())
    assert r.prim_count == 4 and r.build_seconds > 0
    assert same(r.render(settings()), sd.render(scene, settings(), DISP))
    # Per-frame fields without a rebuild, a region among them.
    t = settings(spp=3, seed=7, region=(0.2, 0.9, 0.1, 0.7))
    assert same(r.render(t), sd.render(scene, t, DISP))
    assert same(r.render(), sd.render(scene, settings(), DISP))  # None: the construction settings


def test_build_fields_must_match():
    r = sd.Renderer(two_quads(), DISP, settings())
    for field, value in [("mode", "triangles"), ("strategy", "reference"), ("smooth_shading", False),
                         ("max_edge", 0.1), ("de", "sphere"), ("compact_shell", True),
                         ("lazy_build", False)]:
        s = settings()
        setattr(s, field, value)
        with pytest.raises(ValueError, match=field):
            r.render(s)


def test_camera_override_equals_a_scene_with_that_camera():
    cam = sd.Camera(position=(1.5, 1.0, 2.5), look_at=(0, 0, 0), fov_y_deg=30)
    r = sd.Renderer(two_quads(), DISP, settings())
    over = r.render(settings(), camera=cam)
    assert same(over, sd.render(two_quads(camera=cam), settings(), DISP))
    assert not same(over, r.render(settings()))
    with pytest.raises(TypeError, match="camera"):
        r.render(settings(), camera="front")


def test_update_shading_equals_a_fresh_render_of_the_changed_scene():
    scene = two_quads()
    r = sd.Renderer(scene, DISP, settings())
    before = r.render(settings())
    changed = two_quads(color=(0.9, 0.1, 0.1), sun=4.0)
    r.update_shading(changed)
    after = r.render(settings())
    assert same(after, sd.render(changed, settings(), DISP))
    assert not np.array_equal(after.color, before.color)
    # The scene the Renderer was built from may change or go: it keeps its own copy.
    scene.clear_lights()
    scene.add_light(sd.PointLight(position=(0, 0, 1), intensity=50.0))
    scene.set_camera(sd.Camera(position=(1, 1, 3), look_at=(0, 0, 0)))
    assert same(r.render(settings()), after)
    del scene
    assert same(r.render(settings()), after)


def test_update_shading_refuses_other_geometry():
    r = sd.Renderer(two_quads(), DISP, settings())
    moved = sd.Scene()
    p, i = quad_arrays()
    moved.add_mesh(p + np.float32([0, 0, 0.01]), i)
    moved.add_mesh(p * 0.5 + np.float32([0.3, 0.2, 0.3]), i)
    with pytest.raises(ValueError, match="geometry changed: build a new Renderer"):
        r.update_shading(moved)
    fewer = sd.Scene()
    fewer.add_mesh(p, i)
    with pytest.raises(ValueError, match="geometry changed"):
        r.update_shading(fewer)


def test_previews_equal_renders_of_their_sample_counts(quad_scene):
    s = sd.RenderSettings(width=160, height=120, spp=6, bounces=2)
    r = sd.Renderer(quad_scene, DISP, s)
    seen = []
    main = threading.get_ident()

    def preview(img):
        assert threading.get_ident() == main
        seen.append(img)

    final = r.render(s, preview=preview, preview_interval=0.0)
    assert seen, "no preview"
    counts = [p.stats["samples_done"] for p in seen]
    assert counts == sorted(set(counts)) and counts[-1] < 6
    for p, n in zip(seen, counts):
        assert same(p, r.render(sd.RenderSettings(width=160, height=120, spp=n, bounces=2)))
    assert final.stats["samples_done"] == 6
    # An interval longer than the render: no preview.
    seen.clear()
    r.render(s, preview=preview, preview_interval=60.0)
    assert not seen
    with pytest.raises(ValueError, match="preview_interval"):
        r.render(s, preview=preview, preview_interval=-1.0)
    with pytest.raises(TypeError, match="preview"):
        r.render(s, preview=3)


def test_keep_partial_returns_the_samples_done(quad_scene):
    s = sd.RenderSettings(width=64, height=48, spp=65536, bounces=2)
    start = time.perf_counter()
    img = sd.render(quad_scene, s, DISP, progress=lambda f: time.perf_counter() - start < 0.5, keep_partial=True)
    assert img.stats["cancelled"] and not img.stats["time_limited"]
    m = img.stats["samples_done"]
    assert 0 < m < 65536
    # Every pixel has m or m + 1 samples and equals the render of that many.
    at_m = sd.render(quad_scene, sd.RenderSettings(width=64, height=48, spp=m, bounces=2), DISP)
    at_m1 = sd.render(quad_scene, sd.RenderSettings(width=64, height=48, spp=m + 1, bounces=2), DISP)
    eq_m = np.all(img.color == at_m.color, axis=2)
    eq_m1 = np.all(img.color == at_m1.color, axis=2)
    assert eq_m.any() and np.all(eq_m | eq_m1)
    with pytest.raises(sd.Cancelled):
        sd.render(quad_scene, s, DISP, progress=lambda f: False)


def test_progress_with_phase():
    calls = []
    scene = two_quads()
    sd.render(scene, settings(spp=256), DISP, progress=lambda f, phase: calls.append((f, phase)))
    phases = [p for _, p in calls]
    assert set(phases) <= {"packing", "shell_pieces", "bvh", "rendering"}
    assert phases[-1] == "rendering" and calls[-1][0] == 1.0
    # One-argument callables and *args still work.
    got = []
    sd.render(scene, settings(), DISP, progress=lambda f: got.append(f))
    assert got and all(isinstance(f, float) for f in got)
    sd.render(scene, settings(), DISP, progress=lambda *a: got.append(a))
    assert len(got[-1]) == 2


def grid(n):
    """A height-field grid of n x n vertices over [-1, 1]^2: 2 (n - 1)^2 triangles."""
    u = np.linspace(-1, 1, n, dtype=np.float32)
    x, y = np.meshgrid(u, u)
    z = 0.1 * np.sin(3 * x) * np.cos(2 * y)
    p = np.stack([x, y, z], axis=-1).reshape(-1, 3).astype(np.float32)
    k = np.arange(n * n, dtype=np.int32).reshape(n, n)[:-1, :-1].ravel()
    i = np.concatenate([np.stack([k, k + 1, k + n + 1], 1), np.stack([k, k + n + 1, k + n], 1)])
    return p, i


def subdivided_suzanne(models, levels):
    """Suzanne's triangles, each split into 4 by its edge midpoints `levels` times (unwelded:
    shared edges get bit-identical midpoints, (a + b) / 2 being symmetric)."""
    tris = sd.Tracer(sd.Scene.load(models / "suzanne.glb"), DISP, mode="triangles").triangles()
    for _ in range(levels):
        a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
        ab, bc, ca = (a + b) * np.float32(0.5), (b + c) * np.float32(0.5), (c + a) * np.float32(0.5)
        tris = np.stack([np.stack(t, 1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))], 1)
        tris = tris.reshape(-1, 3, 3)
    scene = sd.Scene()
    scene.add_mesh(tris.reshape(-1, 3), np.arange(tris.shape[0] * 3, dtype=np.int32).reshape(-1, 3))
    return scene


def test_cancel_a_million_triangle_build_within_a_second(quad_scene, models):
    scene = subdivided_suzanne(models, 5)
    assert scene.triangle_count > 990_000

    def cancel_after(delay, phase_wanted, make):
        """Cancels `delay` s after the first report of phase_wanted (None: after the start);
        returns the seconds from the request to the raise and the phases seen."""
        requested, phases, times, began = [], [], [], [None if phase_wanted else time.perf_counter()]

        def progress(fraction, phase):
            phases.append(phase)
            times.append(time.perf_counter())
            if phase_wanted and phase != phase_wanted:
                return True
            began[0] = began[0] or time.perf_counter()
            if time.perf_counter() - began[0] < delay:
                return True
            requested.append(time.perf_counter())
            return False

        with pytest.raises(sd.Cancelled):
            make(progress)
        assert len(requested) == 1  # not called again after cancelling
        # Reported at least 4 times a second while building.
        assert len(times) >= 3 and max(np.diff(times)) < 0.25
        return time.perf_counter() - requested[0], sorted(set(phases))

    # The eager build's cancel: lazy, the build before the first sample is
    # the triangles' order and the regions' boxes, 0.3 s in all.
    eager = settings(lazy_build=False)
    for what, phase, make in [
        ("render() 0.2 s in", None, lambda p: sd.render(scene, eager, DISP, p)),
        ("Renderer() 0.2 s in", None, lambda p: sd.Renderer(scene, DISP, eager, p)),
        ("Renderer() 0.2 s into the shell pieces", "shell_pieces", lambda p: sd.Renderer(scene, DISP, eager, p)),
    ]:
        latency, phases = cancel_after(0.2, phase, make)
        print(f"{what}: cancelled {latency:.3f} s after the request, phases seen {phases}")
        assert latency < 1.0 and "rendering" not in phases
    # Still usable.
    assert sd.render(quad_scene, settings(), DISP).stats["samples_done"] == 2


def test_renderer_refuses_a_second_thread(quad_scene):
    r = sd.Renderer(quad_scene, DISP, settings())
    long = sd.RenderSettings(width=48, height=36, spp=65536)
    errors = []
    go = threading.Event()

    def other():
        go.wait()
        try:
            r.render(settings())
        except RuntimeError as e:
            errors.append(str(e))

    t = threading.Thread(target=other)
    t.start()
    start = time.perf_counter()

    def progress(f):
        go.set()
        return time.perf_counter() - start < 0.5

    with pytest.raises(sd.Cancelled):
        r.render(long, progress=progress)
    t.join()
    assert errors and "another thread" in errors[0]


class Stop(Exception):
    pass


def test_exceptions_from_callbacks_propagate(quad_scene):
    s = sd.RenderSettings(width=64, height=48, spp=64, bounces=1)

    def preview(img):
        raise Stop("from preview")

    with pytest.raises(Stop, match="from preview"):
        sd.render(quad_scene, s, DISP, preview=preview, preview_interval=0.0)

    def progress(fraction, phase):
        if phase != "rendering":
            raise Stop(phase)

    scene = sd.Scene()
    scene.add_mesh(*grid(400))
    # Eager: its pieces take seconds, so the 50 ms progress poll reports during the build (the
    # lazy build before the first sample took 40 ms here).
    with pytest.raises(Stop):
        sd.Renderer(scene, DISP, settings(lazy_build=False), progress)
    assert sd.render(quad_scene, settings(), DISP).stats["samples_done"] == 2
