"""Viewport "Rendered" shading: view_update / view_draw for the SDF Displace engine.

ViewportMixin goes first in the engine's bases. Per engine (one per 3D view in Rendered
mode) a Session holds the exported scene and a viewport_worker.Worker that renders off the
main thread: a coarse image first, then full-size passes whose samples add up to Viewport
Samples. view_update classifies the depsgraph's updates (viewport_updates.py): geometry,
transforms, visibility and displacement settings rebuild the scene; materials, lights and
the world re-shade it; render settings restart. view_draw restarts for a new view (the
region's own matrices: free, orthographic and camera views alike), uploads the newest pass
as a GPU texture and draws it in scene-linear (Blender's viewport applies the view
transform). A timer on the main thread tags the Rendered 3D views for redraw while passes
are coming: the worker thread never calls into Blender.
Nothing escapes view_update / view_draw: an error is shown in the viewport and printed once.
"""
import atexit
import collections
import time
import traceback
import weakref

import bpy
import numpy as np

from . import export, scene_build
from . import viewport_updates as updates
from .helpers import viewplan
from .viewport_worker import Job, Worker

POLL_SECONDS = 0.05
_sessions = weakref.WeakSet()  # every live Session, for atexit
# Tests and the GUI probe: one entry per pass drawn for the first time (plain dicts), the
# newest DRAW_LOG_LIMIT; with KEEP_PIXELS the first two and the last pass of each job keep
# their pixels (the probe's checks; tens of MB each at full size).
DRAW_LOG_LIMIT = 200
draw_log = collections.deque(maxlen=DRAW_LOG_LIMIT)
KEEP_PIXELS = False


def _engine_module():
    from . import engine  # engine.py imports this module: import it at call time

    return engine


def pixel_divisor(engine, scene):
    """Render > Performance > Viewport > Pixel Size, AUTO resolved by Blender where it can."""
    get = getattr(engine, "get_preview_pixel_size", None)
    if get is not None:
        return max(int(get(scene)), 1)
    size = getattr(scene.render, "preview_pixel_size", "AUTO")
    return int(size) if size.isdigit() else 1


def base_settings(sd, scene, view_layer):
    """The final render's RenderSettings (as the engine builds them) with no time limit."""
    from . import scene_build
    from .helpers import frame as framing

    rs = scene_build.render_settings(sd, scene, framing.Frame(64, 64, 100), view_layer)
    rs.time_limit = 0.0
    return rs


def pass_settings(settings, seed):
    """make_settings for a Job: one RenderSettings, set for each pass in turn (only the
    worker thread touches it once the Job is submitted)."""

    def make_settings(width, height, spp, pass_index):
        settings.width, settings.height, settings.spp = width, height, spp
        settings.seed = (seed + 7919 * pass_index) % (1 << 32)  # other samples in every pass
        return settings

    return make_settings


def film(rgba, transparent):
    """The pixels to draw from the renderer's RGBA (alpha = coverage): opaque, or as they are
    for Film > Transparent (the kernel leaves the background out: RenderSettings.film_transparent)."""
    out = np.array(rgba, dtype=np.float32, copy=True)
    if not transparent:
        out[..., 3] = 1.0
    return out


def native_camera(sd, view, lens=None):
    """(sdfdisplace.Camera, warning or None) for a viewplan.view_camera() dict and optional
    thin-lens arguments. An orthographic view needs the module's projection='orthographic';
    without it the view is drawn in perspective from view['fallback_distance'] away, with a
    warning. A module without the thin lens draws a pinhole."""
    m = view["matrix"]
    clip = dict(clip_near=view["clip_near"], clip_far=view["clip_far"])
    lens = dict(lens or {})
    if not view["perspective"]:
        for extra in (lens, {}):
            try:
                return sd.Camera.from_matrix(m, projection="orthographic", ortho_scale=view["ortho_scale"], **extra,
                                             **clip), None
            except TypeError:
                pass
        d = view.get("fallback_distance") or view["ortho_scale"]
        half_h = 0.5 * view["ortho_scale"] * view["height"] / view["width"]
        p = m.copy()
        focus = view.get("fallback_focus", d)
        p[:3, 3] = m[:3, 3] - m[:3, 2] * (focus - d)  # back from the focus plane by d
        cam = sd.Camera.from_matrix(p, fov_y_deg=float(np.degrees(2.0 * np.arctan(half_h / d))),
                                    clip_near=max(1e-4, view["clip_near"]), clip_far=view["clip_far"])
        return cam, "this sdfdisplace module has no orthographic camera: the view is drawn in perspective"
    kw = dict(fov_y_deg=view["fov_y_deg"], shift_x=view["shift_x"], shift_y=view["shift_y"], **clip)
    if lens:
        try:
            return sd.Camera.from_matrix(m, **kw, **lens), None
        except TypeError:
            pass  # no thin lens in this module: a pinhole
    return sd.Camera.from_matrix(m, **kw), None


def camera_lens(scene, depsgraph, rv3d, width, height):
    """The scene camera's depth of field (export_camera.py's native Camera arguments) when the
    view looks through it, else {} (a pinhole)."""
    cam_ob = scene.camera
    if rv3d.view_perspective != "CAMERA" or cam_ob is None or cam_ob.type != "CAMERA":
        return {}
    try:
        from . import export_camera
    except ImportError:  # an add-on without it: no depth of field in the viewport
        return {}
    try:
        return export_camera.camera_values(cam_ob.evaluated_get(depsgraph), width, height).get("lens") or {}
    except ValueError:  # a camera the renderer cannot reproduce: the view is drawn as a pinhole
        return {}


class Session:
    """The viewport state of one engine; holds no reference to the engine itself."""

    def __init__(self, sd):
        self.sd = sd
        self.worker = Worker(sd)
        self.snapshot = None
        self.geometry = self.shading = 0
        self.scene = self.displacement = None
        self.settings = None
        self.seed, self.film_transparent, self.max_samples = 0, False, 1
        self.pending = True
        self.view_key = None
        self.texture = self.uploaded = None
        self.export_error = self.settings_error = None  # shown instead of the samples until mended
        self.printed = set()
        self.timer = None
        self.updates_seen = []  # (action, reasons) per view_update, newest last (tests)
        _sessions.add(self)

    # --- view_update ---------------------------------------------------------------------

    def update(self, depsgraph):
        if self.snapshot is None:
            action, reasons, after = updates.REBUILD, ["first update"], updates.snapshot(depsgraph)
        else:
            action, reasons, after = updates.classify(depsgraph, self.snapshot)
        self.snapshot = after
        self._apply(depsgraph, action, reasons)

    def check_settings(self, depsgraph):
        """Settings edited without a depsgraph update reaching view_update (view_draw)."""
        if self.snapshot is None:
            return
        key = updates.settings_key(depsgraph.scene)
        if key != self.snapshot["settings"]:
            action, reasons = updates.compare_settings(self.snapshot["settings"], key)
            self.snapshot["settings"] = key
            self._apply(depsgraph, action, reasons)

    def _apply(self, depsgraph, action, reasons):
        self.updates_seen = (self.updates_seen + [(action, reasons)])[-50:]
        exported = action >= updates.SHADING or self.scene is None
        if exported:
            self._export(depsgraph, rebuild=action >= updates.REBUILD or self.scene is None)
        if action >= updates.RESTART or exported:
            self._capture_settings(depsgraph.scene, depsgraph.view_layer)
            self.pending = True

    def _export(self, depsgraph, rebuild):
        engine = _engine_module()
        s = depsgraph.scene.sdf_displace
        self.export_error = None
        try:
            desc = export.export_scene(depsgraph, smooth_shading=s.smooth_shading)
            scene = engine.build_scene(self.sd, desc)
            displacement = self.sd.Displacement(**scene_build.displacement_kwargs(s, desc)) if rebuild else None
        except Exception as e:  # shown in the viewport until an edit makes the scene renderable
            self.export_error = "SDF Displace: %s" % engine.explain(e)
            self.scene = None
            self.print_once(self.export_error, e)
            return
        for w in desc["warnings"][:5]:
            self.print_once("SDF Displace: %s" % w)
        self.scene = scene
        if rebuild:
            self.displacement = displacement
            self.geometry += 1
        self.shading += 1

    def _capture_settings(self, scene, view_layer):
        """The RenderSettings for the next Job (the worker sets each pass's size, samples and
        seed on it), read here on the main thread."""
        try:
            self.settings, self.settings_error = base_settings(self.sd, scene, view_layer), None
        except Exception as e:  # a setting the module rejects: shown until it is changed
            self.settings = None
            self.settings_error = "SDF Displace: %s" % _engine_module().explain(e)
            self.print_once(self.settings_error, e)
            return
        self.seed = int(scene.sdf_displace.seed)
        self.film_transparent = bool(scene.render.film_transparent)
        self.max_samples = int(scene.sdf_displace.viewport_samples)

    # --- view_draw -----------------------------------------------------------------------

    def draw(self, engine, context, depsgraph):
        region, rv3d, scene = context.region, context.region_data, depsgraph.scene
        div = pixel_divisor(engine, scene)
        width, height = max(region.width // div, 1), max(region.height // div, 1)
        key = (tuple(map(tuple, rv3d.view_matrix)), tuple(map(tuple, rv3d.window_matrix)), width, height,
               rv3d.view_perspective)
        if self.snapshot is None:
            self.update(depsgraph)  # a draw before any view_update
        self.check_settings(depsgraph)
        if (self.pending or key != self.view_key) and self.scene is not None and self.settings is not None:
            self._start(scene, depsgraph, rv3d, width, height)
            self.view_key, self.pending = key, False
        frame = self.worker.latest()
        if frame is not None and (frame.generation, frame.pass_index) != self.uploaded:
            self._upload(frame)
        if self.texture is not None:
            draw_texture(engine, scene, self.texture, region.width, region.height)
        self._status(engine, frame)
        self._ensure_timer()

    def _start(self, scene, depsgraph, rv3d, width, height):
        view = viewplan.view_camera(rv3d.view_matrix, rv3d.window_matrix, width, height)
        if not view["perspective"]:
            loc = np.array(rv3d.view_location, dtype=np.float64)
            forward = -view["matrix"][:3, 2]
            focus = float(np.dot(loc - view["matrix"][:3, 3], forward))
            view["fallback_focus"] = focus if focus > 0.0 else view["ortho_scale"]
            view["fallback_distance"] = max(float(rv3d.view_distance), 1e-3)
        camera, warning = native_camera(self.sd, view, camera_lens(scene, depsgraph, rv3d, width, height))
        if warning:
            self.print_once("SDF Displace: " + warning)
        transparent = self.film_transparent
        passes = viewplan.schedule(self.max_samples, width, height)
        job = Job(self.scene, self.displacement, camera, self.geometry, self.shading, passes,
                  pass_settings(self.settings, self.seed), lambda rgba: film(rgba, transparent))
        self.worker.submit(job)

    def _upload(self, frame):
        import gpu

        flat = np.ascontiguousarray(frame.pixels[::-1]).reshape(-1)  # GPU rows go bottom to top
        buf = gpu.types.Buffer("FLOAT", flat.size, flat)
        self.texture = gpu.types.GPUTexture((frame.width, frame.height), format="RGBA16F", data=buf)
        self.uploaded = (frame.generation, frame.pass_index)
        keep = KEEP_PIXELS and (frame.pass_index <= 1 or frame.finished)
        draw_log.append({"time": time.perf_counter(), "submitted": frame.submitted, "generation": frame.generation,
                         "pass": frame.pass_index, "samples": frame.samples, "width": frame.width,
                         "height": frame.height, "finished": frame.finished, "ready": frame.time,
                         "render_seconds": frame.render_seconds, "started": frame.started,
                         "build_seconds": frame.build_seconds,
                         "pixels": frame.pixels if keep else None})

    def _status(self, engine, frame):
        error = self.export_error or self.settings_error or self.worker.error()
        if error:
            engine.update_stats("", error)
            self.print_once(error)
        elif frame is not None:
            state = "Done" if frame.finished and not self.worker.busy() else "Rendering"
            engine.update_stats("", "SDF Displace | Sample %d/%d | %s" % (frame.samples, frame.max_samples, state))

    def _ensure_timer(self):
        if self.timer is not None or not self.worker.busy():
            return
        ref = weakref.ref(self)
        seen = [self.uploaded]

        def poll():
            session = ref()
            if session is None:
                return None
            frame = session.worker.latest()
            if frame is not None and (frame.generation, frame.pass_index) != seen[0]:
                seen[0] = (frame.generation, frame.pass_index)
                tag_rendered_views()
            if session.worker.busy() or (frame is not None and seen[0] != session.uploaded):
                return POLL_SECONDS
            tag_rendered_views()  # the last pass, or an error to show
            session.timer = None
            return None

        self.timer = poll
        bpy.app.timers.register(poll, first_interval=POLL_SECONDS)

    def print_once(self, message, error=None):
        if message in self.printed:
            return
        self.printed.add(message)
        print(message)
        if error is not None and not isinstance(error, export.ExportError):
            traceback.print_exception(type(error), error, error.__traceback__)

    def close(self, wait=0.0):
        self.texture = None
        return self.worker.stop(wait)


def tag_rendered_views():
    """Redraw every 3D view in Rendered shading (from the main thread only)."""
    wm = bpy.context.window_manager
    for window in wm.windows if wm is not None else ():
        for area in window.screen.areas:
            if area.type == "VIEW_3D" and area.spaces.active.shading.type == "RENDERED":
                area.tag_redraw()


def draw_texture(engine, scene, texture, width, height):
    """Draw a scene-linear texture over the region, premultiplied alpha, as Blender's
    custom engine template does (bind_display_space_shader where the version has it)."""
    import gpu
    from gpu_extras.presets import draw_texture_2d

    gpu.state.blend_set("ALPHA_PREMULT")
    bind = getattr(engine, "bind_display_space_shader", None)
    if bind is not None:
        bind(scene)
    try:
        draw_texture_2d(texture, (0, 0), width, height)
    finally:
        if bind is not None:
            engine.unbind_display_space_shader()
        gpu.state.blend_set("NONE")


class ViewportMixin:
    """view_update / view_draw for a RenderEngine subclass (put it first in the bases)."""

    def _sdf_viewport(self):
        session = self.__dict__.get("_sdf_viewport_session")
        if session is None:
            session = Session(_engine_module().native())
            self.__dict__["_sdf_viewport_session"] = session
        return session

    def _sdf_viewport_fail(self, error):
        message = "SDF Displace viewport: %s" % (_engine_module().explain(error))
        session = self.__dict__.get("_sdf_viewport_session")
        try:
            self.update_stats("", message)
        except Exception:
            pass
        if session is None or message not in session.printed:
            if session is not None:
                session.printed.add(message)
            print(message)
            traceback.print_exception(type(error), error, error.__traceback__)

    def view_update(self, context, depsgraph):
        try:
            self._sdf_viewport().update(depsgraph)
        except Exception as e:
            self._sdf_viewport_fail(e)

    def view_draw(self, context, depsgraph):
        try:
            self._sdf_viewport().draw(self, context, depsgraph)
        except Exception as e:
            self._sdf_viewport_fail(e)

    def __del__(self):
        try:
            session = self.__dict__.pop("_sdf_viewport_session", None)
            if session is not None:
                session.close()
        except Exception:
            pass
        parent = getattr(super(), "__del__", None)
        if parent is not None:
            parent()


@atexit.register
def _stop_all():
    """Quit: cancel every render thread and give each a moment to leave the native code."""
    for session in list(_sessions):
        session.close(wait=2.0)
