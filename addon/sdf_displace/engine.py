"""The SDF Displace render engine: the only file that imports the native module.

render(depsgraph): export the render depsgraph (export.py) -> sdfdisplace.Scene ->
sdfdisplace.render on this thread (progress and Esc through the progress callback)
-> Combined, Depth and Normal passes of the render result, bottom row first. The
result is always ended, and every failure goes to self.report({'ERROR'}, ...).
"""
import importlib
import sys
import time
import traceback

import bpy
import numpy as np

from . import compat, export, properties
from .helpers import locate, memory, units
from .viewport import ViewportMixin

_native = None
# The last finished render: arrays top row first, for the Cycles comparison (comparison.py).
LAST_RENDER = None
# Tests only: a callable returning True to cancel, as Esc does.
test_break_hook = None


def native():
    """The sdfdisplace module, found as helpers/locate.py documents (ImportError if missing)."""
    global _native
    if _native is not None:
        return _native
    try:
        _native = importlib.import_module(locate.MODULE)
        return _native
    except ImportError:
        pass
    for d in locate.candidate_dirs():
        sys.path.insert(0, d)
        sys.modules.pop(locate.MODULE, None)
        try:
            _native = importlib.import_module(locate.MODULE)
            return _native
        except ImportError:
            sys.path.remove(d)
    raise ImportError(locate.describe_search())


def _clamp01(c):
    return tuple(min(max(float(v), 0.0), 1.0) for v in c)


def build_scene(sd, desc):
    """An sdfdisplace.Scene from a SceneDescription (export.py)."""
    scene = sd.Scene()
    materials = {}
    for key, m in desc["materials"].items():
        tex = m["texture"]["pixels"] if m["texture"] is not None else None
        materials[key] = sd.Material(base_color=_clamp01(m["base_color"]), roughness=min(max(m["roughness"], 0.0), 1.0),
                                     metallic=min(max(m["metallic"], 0.0), 1.0),
                                     emission=tuple(max(float(e), 0.0) for e in m["emission"]),
                                     base_color_texture=tex, name=key)
    for mesh in desc["meshes"]:
        scene.add_mesh(mesh["positions"], mesh["indices"], uvs=mesh["uvs"], normals=mesh["normals"],
                       materials=[materials[k] for k in mesh["materials"]], material_ids=mesh["material_ids"],
                       name=mesh["name"], displaced=mesh["displaced"])
    for light in desc["lights"]:
        kind, intensity = light["type"], max(light["intensity"], 0.0)
        if kind == "POINT":
            scene.add_light(sd.PointLight(light["position"], light["color"], intensity, light["radius"]))
        elif kind == "SPOT":
            scene.add_light(sd.SpotLight(light["position"], light["direction"], light["color"], intensity,
                                         light["inner_cone"], light["outer_cone"], light["radius"]))
        elif kind == "SUN":
            scene.add_light(sd.SunLight(light["direction"], light["color"], intensity, light["angle"]))
        elif kind == "AREA" and light["area"] > 0.0:
            scene.add_light(sd.AreaLight(light["position"], light["u_axis"], light["v_axis"], light["color"],
                                         intensity))
    env = desc["environment"]
    scene.set_environment(color=tuple(max(float(c), 0.0) for c in env["color"]), strength=max(env["strength"], 0.0))
    cam = desc["camera"]
    clip_far = cam["clip_far"] if cam["clip_far"] > cam["clip_near"] else float("inf")
    scene.set_camera(sd.Camera.from_matrix(cam["matrix"], fov_y_deg=cam["fov_y_deg"], shift_x=cam["shift_x"],
                                           shift_y=cam["shift_y"], clip_near=cam["clip_near"], clip_far=clip_far))
    return scene


def render_settings(sd, scene, width, height):
    """(sdfdisplace.RenderSettings, whether its alpha is the pixel coverage)."""
    s = scene.sdf_displace
    threads = scene.render.threads if scene.render.threads_mode == "FIXED" else 0
    kw = dict(width=width, height=height, spp=s.samples, bounces=s.bounces, mode=s.mode, de=s.de, seed=s.seed,
              threads=threads, strategy=s.strategy, smooth_shading=s.smooth_shading, time_limit=s.time_limit)
    try:  # alpha = coverage; the engine composites the film itself (Film > Transparent)
        return sd.RenderSettings(transparent_background=True, **kw), True
    except TypeError:  # a module without the option: alpha is the coverage only in older builds
        return sd.RenderSettings(**kw), False


# The native module names its render settings; say which add-on setting that is.
_SETTING_LABELS = {"spp": "Samples", "bounces": "Bounces", "time_limit": "Time Limit", "seed": "Seed",
                   "threads": "Threads", "width": "Resolution X", "height": "Resolution Y"}


def explain(error):
    """The message for the user: a render setting's range error gets its add-on label first."""
    msg = str(error) or type(error).__name__
    label = _SETTING_LABELS.get(msg.split(" ", 1)[0])
    return "%s: %s" % (label, msg) if label and " is out of range" in msg else msg


def film_pixels(color, environment, transparent):
    """The Combined pass from the renderer's RGBA (environment included, alpha = coverage):
    opaque, or with the directly seen background taken out (Film > Transparent; exact for the
    constant environments the add-on exports)."""
    out = color.copy()
    if transparent:
        bg = np.asarray(environment["color"], dtype=np.float32) * np.float32(environment["strength"])
        out[..., :3] = np.maximum(color[..., :3] - (1.0 - color[..., 3:4]) * bg, 0.0)
    else:
        out[..., 3] = 1.0
    return out


def _format_time(seconds):
    m, s = divmod(seconds, 60.0)
    return "%02d:%05.2f" % (int(m), s)


class SDFDisplaceRenderEngine(ViewportMixin, bpy.types.RenderEngine):  # view_update/view_draw: viewport.py
    bl_idname = "SDF_DISPLACE"
    bl_label = "SDF Displace"
    bl_use_preview = False
    bl_use_shading_nodes_custom = False  # Blender's own shader nodes (Principled BSDF, Image Texture)
    bl_use_eevee_viewport = True  # Material Preview in the viewport stays EEVEE
    bl_use_postprocess = True

    def update_render_passes(self, scene=None, renderlayer=None):
        self.register_pass(scene, renderlayer, "Combined", 4, "RGBA", "COLOR")
        self.register_pass(scene, renderlayer, "Depth", 1, "Z", "VALUE")
        self.register_pass(scene, renderlayer, "Normal", 3, "XYZ", "VECTOR")

    def render(self, depsgraph):
        global LAST_RENDER
        scene = depsgraph.scene
        width, height = units.render_size(scene.render.resolution_x, scene.render.resolution_y,
                                          scene.render.resolution_percentage)
        result = self.begin_result(0, 0, width, height, layer=depsgraph.view_layer.name)
        try:
            LAST_RENDER = None
            LAST_RENDER = self._render(depsgraph, result, width, height)
        except Exception as e:  # the message reaches the user (status bar) and scripts (RuntimeError)
            cancelled = type(e).__name__ == "Cancelled"
            if cancelled:
                self.update_stats("", "SDF Displace | Cancelled")
            else:
                traceback.print_exc()
                self.report({"ERROR"}, "SDF Displace: %s" % explain(e))
        finally:
            self.end_result(result)

    def _render(self, depsgraph, result, width, height):
        scene = depsgraph.scene
        settings = scene.sdf_displace
        self.update_stats("", "SDF Displace | Loading module")
        sd = native()
        t0 = time.perf_counter()
        peak = memory.PeakTracker()  # after the import: the module's own size is not the render's
        self.update_stats("", "SDF Displace | Exporting scene")
        desc = export.export_scene(depsgraph, smooth_shading=settings.smooth_shading)
        for w in desc["warnings"][:5]:
            self.report({"WARNING"}, w)
        if not desc["meshes"]:
            raise export.ExportError("nothing to render: the scene has no visible mesh objects")
        sd_scene = build_scene(sd, desc)
        displacement = sd.Displacement(**properties.displacement_kwargs(settings))
        rs, coverage_alpha = render_settings(sd, scene, width, height)
        t_export = time.perf_counter() - t0
        spp = settings.samples
        tris = export.triangle_count(desc)

        shown = {"sample": -1, "time": 0.0}

        def progress(fraction):
            self.update_progress(fraction)
            done, now = min(spp, int(fraction * spp)), time.perf_counter()
            if done != shown["sample"] or now - shown["time"] > 1.0:  # Blender prints each line in -b
                shown.update(sample=done, time=now)
                self.update_stats("", "SDF Displace | %s triangles | Sample %d/%d | Time %s"
                                  % (f"{tris:,}", done, spp, _format_time(now - t0)))
            if test_break_hook is not None and test_break_hook():
                return False
            return not self.test_break()

        t1 = time.perf_counter()
        img = sd.render(sd_scene, rs, displacement, progress=progress)
        t_render = time.perf_counter() - t1
        color = np.asarray(img.color, dtype=np.float32)
        if not coverage_alpha and np.all(color[..., 3] == 1.0):  # each pixel's first sample instead
            color = color.copy()
            color[..., 3] = np.isfinite(np.asarray(img.depth))
        cos = units.pixel_cosines(width, height, desc["camera"]["tan_half_fov_y"], desc["camera"]["shift_x"],
                                  desc["camera"]["shift_y"])
        depth = units.planar_depth(img.depth, cos)
        normal = np.asarray(img.normal, dtype=np.float32)
        film = film_pixels(color, desc["environment"], scene.render.film_transparent)
        layer = result.layers[0]
        for name, pixels in (("Combined", film), ("Depth", depth[..., None]), ("Normal", normal)):
            if name in layer.passes:  # rect rows go bottom to top
                compat.set_pass_pixels(layer.passes[name], pixels[::-1])
        stats = dict(img.stats)
        total = time.perf_counter() - t0
        self.update_stats("", "SDF Displace | %s triangles | %d samples | Time %s | %.2f Mrays/s"
                          % (f"{tris:,}", stats.get("samples_done", spp), _format_time(total),
                             stats.get("rays_per_second", 0.0) / 1e6))
        return {"color": color, "depth": depth, "normal": normal, "width": width, "height": height, "stats": stats,
                "export_seconds": t_export, "render_seconds": t_render, "total_seconds": total,
                "peak_memory_bytes": peak.peak_increase(), "triangles": tris, "environment": desc["environment"]}


# Blender's panels that stay visible with this engine: those made for every engine
# ('BLENDER_RENDER' compatible: output, light, camera, world colour) plus EEVEE's
# material and world surface panels, which show the node inputs the engine reads.
_EXCLUDE_PANELS = {"VIEWLAYER_PT_filter", "VIEWLAYER_PT_layer_passes", "RENDER_PT_freestyle"}


def _compatible_panels():
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if engines is None or panel.__name__ in _EXCLUDE_PANELS:
            continue
        if "BLENDER_RENDER" in engines or panel.__name__ in compat.EXTRA_PANELS:
            yield panel


def register():
    bpy.utils.register_class(SDFDisplaceRenderEngine)
    for panel in _compatible_panels():
        panel.COMPAT_ENGINES.add(SDFDisplaceRenderEngine.bl_idname)


def unregister():
    for panel in _compatible_panels():
        panel.COMPAT_ENGINES.discard(SDFDisplaceRenderEngine.bl_idname)
    bpy.utils.unregister_class(SDFDisplaceRenderEngine)
