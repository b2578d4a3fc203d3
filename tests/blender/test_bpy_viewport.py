"""The Rendered viewport's logic that works without a window (headless Blender): which edits
rebuild, re-shade or only restart (on real depsgraph updates), the view camera against
Blender's own projection, the pass schedule, the render thread's passes and its cancel.
The drawing itself needs a window: test_gui_viewport.py runs Blender under Xvfb."""
import time

import numpy as np
import pytest

from conftest import add_camera, add_light, add_suzanne, add_world, bpy

if bpy is not None:
    from mathutils import Vector
    from sdf_displace import engine, export, properties, viewport
    from sdf_displace import viewport_updates as updates
    from sdf_displace.helpers import viewplan
    from sdf_displace.viewport_worker import Job, Worker

A = updates


def suzanne_scene(scene):
    ob = add_suzanne(scene)
    ob.modifiers.new("Subdivision", "SUBSURF").levels = 1
    mat = bpy.data.materials.new("Grey")
    mat.use_nodes = True
    ob.data.materials.append(mat)
    add_camera(scene, (0.0, -6.0, 0.5), (0.0, 0.0, 0.0))
    add_light(scene, "SUN", (2.0, -2.0, 4.0), energy=3.0, target=(0.0, 0.0, 0.0))
    add_world(scene, (0.05, 0.05, 0.05))
    bpy.context.view_layer.update()
    return ob, mat


class Updates:
    """classify() on the depsgraph Blender hands its update handler, as view_update gets it."""

    def __init__(self):
        self.snap = updates.snapshot(bpy.context.evaluated_depsgraph_get())
        self.seen = []
        bpy.app.handlers.depsgraph_update_post.append(self)

    def __call__(self, scene, depsgraph):
        action, reasons, self.snap = updates.classify(depsgraph, self.snap)
        self.seen.append((action, reasons))

    def after(self, edit):
        self.seen.clear()
        edit()
        bpy.context.view_layer.update()
        return max((a for a, _ in self.seen), default=A.NONE)

    def close(self):
        bpy.app.handlers.depsgraph_update_post.remove(self)


@pytest.fixture
def watch(scene):
    ob, mat = suzanne_scene(scene)
    w = Updates()
    yield w, ob, mat
    w.close()


def test_edits_are_classified(watch):
    w, ob, mat = watch
    scene = bpy.context.scene
    cam, light = scene.camera, next(o for o in scene.objects if o.type == "LIGHT")
    bsdf = mat.node_tree.nodes["Principled BSDF"]

    def tagged(owner, prop, value):  # a script's property edit, tagged as the UI tags it
        return lambda: (setattr(owner, prop, value), owner.id_data.update_tag())

    expected = [
        ("move Suzanne", lambda: setattr(ob, "location", (0.3, 0.0, 0.0)), A.REBUILD),
        ("subdivision level", lambda: setattr(ob.modifiers[0], "levels", 2), A.REBUILD),
        ("displacement scale", tagged(scene.sdf_displace, "scale", 0.05), A.REBUILD),
        ("operator", tagged(scene.sdf_displace, "op", "fbm"), A.REBUILD),
        ("estimator", tagged(scene.sdf_displace, "de", "sphere"), A.REBUILD),
        ("hide Suzanne", lambda: ob.hide_set(True), A.REBUILD),
        ("show Suzanne", lambda: ob.hide_set(False), A.REBUILD),
        ("Displace toggle", tagged(ob.sdf_displace, "displace", False), A.REBUILD),
        ("base colour", lambda: setattr(bsdf.inputs["Base Color"], "default_value", (1, 0, 0, 1)), A.SHADING),
        ("roughness", lambda: setattr(bsdf.inputs["Roughness"], "default_value", 0.9), A.SHADING),
        ("light power", lambda: setattr(light.data, "energy", 7.0), A.SHADING),
        ("light move", lambda: setattr(light, "location", (1.0, 1.0, 5.0)), A.SHADING),
        ("world colour", lambda: setattr(scene.world.node_tree.nodes["Background"].inputs["Color"],
                                         "default_value", (0.2, 0.1, 0.1, 1)), A.SHADING),
        ("camera move", lambda: setattr(cam, "location", (0.0, -7.0, 0.5)), A.RESTART),
        ("camera lens", lambda: setattr(cam.data, "lens", 35.0), A.RESTART),
        ("viewport samples", tagged(scene.sdf_displace, "viewport_samples", 8), A.RESTART),
        ("bounces", tagged(scene.sdf_displace, "bounces", 2), A.RESTART),
        ("select Suzanne", lambda: ob.select_set(not ob.select_get()), A.NONE),
    ]
    got = [(name, A.NAMES[w.after(edit)]) for name, edit, _ in expected]
    assert got == [(name, A.NAMES[a]) for name, _, a in expected]


def test_settings_edit_without_an_update(watch):
    """A property set from a script tags nothing: view_draw compares settings_key()."""
    w, ob, mat = watch
    scene = bpy.context.scene
    before = updates.settings_key(scene)
    scene.sdf_displace.freq = 20.0
    assert updates.compare_settings(before, updates.settings_key(scene))[0] == A.REBUILD
    before = updates.settings_key(scene)
    scene.sdf_displace.lazy_build = False  # a build field: the session's Renderer would refuse it
    assert updates.compare_settings(before, updates.settings_key(scene))[0] == A.REBUILD
    before = updates.settings_key(scene)
    scene.render.film_transparent = True
    assert updates.compare_settings(before, updates.settings_key(scene))[0] == A.RESTART
    assert updates.compare_settings(updates.settings_key(scene), updates.settings_key(scene))[0] == A.NONE


def test_session_rebuilds_only_for_geometry(watch):
    """Session.update on real updates: the scene's geometry version moves for geometry and
    displacement, the shading version for materials, neither for the camera."""
    w, ob, mat = watch
    scene = bpy.context.scene
    session = viewport.Session(engine.native())
    handler = lambda _scene, depsgraph: session.update(depsgraph)  # noqa: E731
    bpy.app.handlers.depsgraph_update_post.append(handler)
    try:
        def versions(edit):
            edit()
            bpy.context.view_layer.update()
            assert session.export_error is None and session.settings_error is None
            return session.geometry, session.shading, session.pending

        session.update(bpy.context.evaluated_depsgraph_get())
        g, s = session.geometry, session.shading
        assert (g, s) == (1, 1) and session.scene is not None
        session.pending = False
        bsdf = mat.node_tree.nodes["Principled BSDF"]
        assert versions(lambda: setattr(bsdf.inputs["Roughness"], "default_value", 0.2)) == (g, s + 1, True)
        session.pending = False
        assert versions(lambda: setattr(scene.camera, "location", (0.0, -8.0, 0.5))) == (g, s + 1, True)
        session.pending = False
        assert versions(lambda: setattr(ob, "location", (0.0, 0.0, 0.2))) == (g + 1, s + 2, True)
        scene.sdf_displace.scale = 0.07
        scene.update_tag()
        assert versions(lambda: None)[0] == g + 2
        assert session.displacement.scale == pytest.approx(0.07)
    finally:
        bpy.app.handlers.depsgraph_update_post.remove(handler)
        session.close()


def test_export_errors_are_kept_until_mended(watch):
    """A scene the export refuses (no camera) leaves the session without a scene and with the
    message to show; the next edit that mends it brings the scene back."""
    w, ob, mat = watch
    scene = bpy.context.scene
    session = viewport.Session(engine.native())
    try:
        cam = scene.camera
        scene.camera = None
        session.update(bpy.context.evaluated_depsgraph_get())
        assert session.scene is None and "camera" in session.export_error
        scene.camera = cam
        session.update(bpy.context.evaluated_depsgraph_get())
        assert session.scene is not None and session.export_error is None and session.pending
    finally:
        session.close()


# --- the view camera -----------------------------------------------------------------------

def projected(proj, view, p, w, h):
    """Brute force: pixel coordinates (from the top-left) of world point p under Blender's
    view and projection matrices."""
    c = np.array(proj) @ np.array(view) @ np.array([p[0], p[1], p[2], 1.0])
    ndc = c[:3] / c[3]
    return (ndc[0] + 1.0) * 0.5 * w, (1.0 - ndc[1]) * 0.5 * h


def ray_miss(cam, px, py, p):
    o, d = viewplan.camera_ray(cam, px, py)
    v = np.asarray(p) - o
    return float(np.linalg.norm(v - d * np.dot(v, d)))


POINTS = [(0.0, 0.0, 0.0), (1.5, 0.5, 0.3), (-1.5, 2.0, -0.6), (0.8, 1.0, -0.9), (3.0, 1.0, -1.8), (1.2, 0.5, 0.8)]


@pytest.mark.parametrize("kind", ["PERSP", "ORTHO"])
def test_view_camera_matches_blender_projection(scene, kind):
    w, h = 96, 64
    cam = add_camera(scene, (1.0, -6.0, 1.5), (0.0, 0.0, 0.0), lens=35.0)
    cam.data.type = kind
    cam.data.ortho_scale = 5.0
    cam.data.shift_x, cam.data.shift_y = 0.3, -0.2
    dg = bpy.context.evaluated_depsgraph_get()
    view, proj = cam.matrix_world.inverted(), cam.calc_matrix_camera(dg, x=w, y=h)
    vc = viewplan.view_camera(view, proj, w, h)
    assert vc["perspective"] == (kind == "PERSP")
    for p in POINTS:
        px, py = projected(proj, view, p, w, h)
        assert ray_miss(vc, px, py, p) < 1e-6
    # A viewport camera view: Blender scales and offsets the frustum for its zoom and pan.
    zoomed = np.array(proj)
    zoomed[0, :] *= 1.7
    zoomed[1, :] *= 1.7
    zoomed[0, 2 if kind == "PERSP" else 3] += 0.4
    zc = viewplan.view_camera(view, zoomed, w, h)
    for p in POINTS:
        px, py = projected(zoomed, view, p, w, h)
        assert ray_miss(zc, px, py, p) < 1e-6


@pytest.mark.parametrize("kind", ["PERSP", "ORTHO"])
def test_native_camera_sees_points_where_blender_projects_them(scene, kind):
    """An emissive square at each point, rendered through native_camera(): its pixels'
    centroid is where Blender's projection puts the point."""
    w, h = 96, 64
    cam = add_camera(scene, (1.0, -6.0, 1.5), (0.0, 0.0, 0.0), lens=35.0)
    cam.data.shift_x, cam.data.shift_y = 0.3, -0.2
    cam.data.type, cam.data.ortho_scale = kind, 7.0
    if kind == "ORTHO":
        try:
            engine.native().Camera.from_matrix(np.eye(4), projection="orthographic", ortho_scale=1.0)
        except TypeError:
            pytest.skip("this sdfdisplace module has no orthographic camera")
    mat = bpy.data.materials.new("Glow")
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    emission = bsdf.inputs.get("Emission Color") or bsdf.inputs["Emission"]
    emission.default_value = (1.0, 1.0, 1.0, 1.0)
    bsdf.inputs["Emission Strength"].default_value = 5.0
    dg = bpy.context.evaluated_depsgraph_get()
    view, proj = cam.matrix_world.inverted(), cam.calc_matrix_camera(dg, x=w, y=h)
    sd = engine.native()
    inside = [p for p in POINTS if 3 < projected(proj, view, p, w, h)[0] < w - 3
              and 3 < projected(proj, view, p, w, h)[1] < h - 3]
    assert len(inside) >= 4
    for p in inside:
        for ob in [o for o in scene.objects if o.type == "MESH"]:
            bpy.data.objects.remove(ob)
        bpy.ops.mesh.primitive_plane_add(size=0.25, location=p)
        plane = bpy.context.object
        plane.rotation_mode = "QUATERNION"
        plane.rotation_quaternion = (Vector(cam.location) - Vector(p)).to_track_quat("Z", "Y")
        plane.data.materials.append(mat)
        dg = bpy.context.evaluated_depsgraph_get()
        sd_scene = engine.build_scene(sd, export.export_scene(dg))
        camera, warning = viewport.native_camera(sd, viewplan.view_camera(view, proj, w, h))
        assert warning is None
        sd_scene.set_camera(camera)
        img = sd.render(sd_scene, sd.RenderSettings(width=w, height=h, spp=4, bounces=0, mode="triangles"),
                        sd.Displacement(op="none"))
        lum = np.asarray(img.color)[..., :3].sum(axis=-1)
        ys, xs = np.nonzero(lum > 0.5 * lum.max())
        weights = lum[ys, xs]
        centroid = (np.average(xs + 0.5, weights=weights), np.average(ys + 0.5, weights=weights))
        px, py = projected(proj, view, p, w, h)
        assert abs(centroid[0] - px) < 0.75 and abs(centroid[1] - py) < 0.75, (p, centroid, (px, py))


# --- the pass schedule and the render thread -------------------------------------------------

def test_schedule():
    assert viewplan.schedule(32, 400, 300) == [(100, 75, 1, False), (400, 300, 1, False), (400, 300, 1, True),
                                               (400, 300, 2, True), (400, 300, 4, True), (400, 300, 8, True),
                                               (400, 300, 16, True)]
    assert viewplan.schedule(1, 400, 300) == [(100, 75, 1, False), (400, 300, 1, False)]
    assert viewplan.schedule(5, 400, 300)[1:] == [(400, 300, 1, False), (400, 300, 1, True), (400, 300, 2, True),
                                                  (400, 300, 1, True)]
    assert viewplan.schedule(3, 6, 5) == [(6, 5, 1, False), (6, 5, 1, True), (6, 5, 1, True)]  # no coarse pass
    for n in (1, 2, 7, 32, 100):
        full = [p for p in viewplan.schedule(n, 640, 480) if p[0] == 640]
        assert sum(p[2] for p in full) == n and not full[0][3] and all(p[3] for p in full[1:])


def test_accumulate_is_the_mean_of_all_samples():
    rng = np.random.default_rng(1)
    batches = [(rng.random((4, 5, 4), dtype=np.float32), n) for n in (1, 2, 3, 5)]  # not only doubling (w = 1/2)
    mean, count = None, 0
    for image, n in batches:
        mean = viewplan.accumulate(mean, count, image, n)
        count += n
    expected = sum(image * n for image, n in batches) / count
    np.testing.assert_allclose(mean, expected, rtol=1e-5)


def make_job(scene, width, height, samples):
    """A Job as view_draw builds it, for a view that is NOT the scene camera: from the side,
    Suzanne left of the image centre. Returns (job, Suzanne's pixel (x, y) from the top-left)."""
    sd = engine.native()
    dg = bpy.context.evaluated_depsgraph_get()
    desc = export.export_scene(dg)
    eye, target = Vector((2.0, -8.0, 0.2)), Vector((2.0, 0.0, 0.2))
    view = (eye - target).to_track_quat("Z", "Y").to_matrix().to_4x4()
    view.translation = eye
    view = view.inverted()
    proj = np.array(bpy.context.scene.camera.calc_matrix_camera(dg, x=width, y=height))
    vc = viewplan.view_camera(view, proj, width, height)
    camera, _ = viewport.native_camera(sd, vc)
    job = Job(engine.build_scene(sd, desc), sd.Displacement(**properties.displacement_kwargs(scene.sdf_displace)),
              camera, 1, 1, viewplan.schedule(samples, width, height),
              viewport.pass_settings(viewport.base_settings(sd, scene, dg.view_layer), 0),
              lambda rgba: viewport.film(rgba, False))
    return job, projected(proj, view, (0.0, 0.0, 0.0), width, height)


def run_to_end(worker, job, limit=60.0):
    seen, t0 = [], time.perf_counter()
    worker.submit(job)
    while time.perf_counter() - t0 < limit:
        frame = worker.latest()
        if frame is not None and (not seen or seen[-1] is not frame):
            seen.append(frame)
            if frame.finished:
                return seen
        assert worker.error() is None, worker.error()
        time.sleep(0.002)
    raise AssertionError("no finished frame in %.0f s" % limit)


@pytest.mark.parametrize("use_renderer", [True, False])
def test_worker_passes_coarse_first_then_accumulate(scene, use_renderer):
    suzanne_scene(scene)
    worker = Worker(engine.native())
    if use_renderer and not worker.use_renderer:
        pytest.skip("this sdfdisplace module has no Renderer")
    worker.use_renderer = use_renderer
    try:
        job, (sx, sy) = make_job(scene, 160, 120, 4)
        frames = run_to_end(worker, job)
    finally:
        worker.stop(wait=5.0)
    assert (frames[0].width, frames[0].height, frames[0].samples) == (40, 30, 1)
    last = frames[-1]
    assert (last.width, last.height, last.samples, last.finished) == (160, 120, 4, True)
    assert [f.samples for f in frames] == sorted(f.samples for f in frames)
    px = last.pixels
    assert np.isfinite(px).all() and np.all(px[..., 3] == 1.0)
    assert sx < 60  # Suzanne is well left of the centre in this view
    suzanne, centre = px[int(sy), int(sx), :3], px[60, 80, :3]
    np.testing.assert_allclose(centre, 0.05, atol=1e-4)  # the world: the view camera, not the scene's
    assert abs(suzanne - 0.05).max() > 0.05
    assert worker.passes_run == 4  # coarse, then 1 + 1 + 2 samples


def test_cancel_stops_the_worker_within_a_second(scene):
    suzanne_scene(scene)
    worker = Worker(engine.native())
    worker.submit(make_job(scene, 960, 720, 256)[0])
    t0 = time.perf_counter()
    while worker.passes_run < 2 and time.perf_counter() - t0 < 30.0:  # the first full-size pass runs
        time.sleep(0.01)
    time.sleep(0.2)
    assert worker.busy()
    t1 = time.perf_counter()
    ended = worker.stop(wait=5.0)
    elapsed = time.perf_counter() - t1
    assert ended and not worker.busy()
    assert elapsed < 1.0, elapsed


def test_a_new_job_supersedes_the_running_one(scene):
    suzanne_scene(scene)
    worker = Worker(engine.native())
    try:
        first = worker.submit(make_job(scene, 960, 720, 256)[0])
        t0 = time.perf_counter()
        while worker.passes_run < 2 and time.perf_counter() - t0 < 30.0:
            time.sleep(0.01)
        t1 = time.perf_counter()
        frames = run_to_end(worker, make_job(scene, 64, 48, 1)[0], limit=10.0)
        elapsed = time.perf_counter() - t1
    finally:
        worker.stop(wait=5.0)
    assert frames[-1].generation == first + 1 and frames[-1].width == 64
    assert elapsed < 2.0, elapsed  # the cancel (< 1 s) and a tiny render
