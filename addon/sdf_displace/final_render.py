"""F12 and animation renders: export -> native render of the render region -> render result.

One view layer per call (Blender calls RenderEngine.render once per layer). The result is the
render region's size (helpers/frame.py). While samples accumulate, the Render Result is
refreshed every PREVIEW_SECONDS with the samples done; Esc keeps those samples as the final
image (the renderer returns them instead of failing). Esc during the export, the packing or
the BVH build stops within a second: the export polls between objects, the native build polls
the same progress callback. The result is always ended, so a failure never takes Blender down.
A render with the geometry and displacement of an earlier one reuses its build (build_cache.py).
"""
import time

import numpy as np

from . import build_cache, export, passes, scene_build
from .helpers import frame as framing
from .helpers import memory, units

PREVIEW_SECONDS = 2.0
_PHASES = {"packing": "Packing triangles", "shell_pieces": "Building shell pieces", "bvh": "Building BVH"}


def _format_time(seconds):
    m, s = divmod(seconds, 60.0)
    return "%02d:%05.2f" % (int(m), s)


class _Frame(framing.Frame):
    """The frame with the exported camera, for the Depth pass."""

    def __init__(self, rd, camera):
        b = (rd.border_min_x, rd.border_max_x, rd.border_min_y, rd.border_max_y) if rd.use_border else None
        super().__init__(rd.resolution_x, rd.resolution_y, rd.resolution_percentage, b)
        self.camera = camera

    def pixel_cosines(self):
        return self.depth_cosines(self.camera)


class FinalRender:
    def __init__(self, engine, depsgraph, should_stop):
        self.engine, self.depsgraph, self.should_stop = engine, depsgraph, should_stop
        self.scene = depsgraph.scene
        self.settings = self.scene.sdf_displace
        self.t0 = time.perf_counter()
        self.shown = {"sample": -1, "time": 0.0}
        self.triangles = 0

    def stats(self, text):
        self.engine.update_stats("", "SDF Displace | " + text)

    def warn(self, text):
        self.engine.report({"WARNING"}, "SDF Displace: " + text)

    # --- progress -------------------------------------------------------------------------

    def progress(self, fraction, phase=None):
        """The native callback (>= 4 times a second, on this thread): progress, stats, Esc."""
        self.engine.update_progress(fraction)
        now = time.perf_counter()
        if phase in _PHASES:
            if now - self.shown["time"] > 1.0 or phase != self.shown.get("phase"):
                self.shown.update(time=now, phase=phase)
                self.stats("%s | Time %s" % (_PHASES[phase], _format_time(now - self.t0)))
        else:
            spp = self.settings.samples
            done = min(spp, int(fraction * spp))
            if done != self.shown["sample"] or now - self.shown["time"] > 1.0:  # -b prints each line
                self.shown.update(sample=done, time=now, phase="render")
                self.stats("%s triangles | Sample %d/%d | Time %s"
                           % (f"{self.triangles:,}", done, spp, _format_time(now - self.t0)))
        return not self.should_stop()

    # --- the render -----------------------------------------------------------------------

    def _renderer(self, sd, key, sd_scene, displacement, rs):
        """(sdfdisplace.Renderer, whether it came from the build cache): the cached build for
        `key` with this render's shading, else a new build (Esc cancels it: sd.Cancelled)."""
        renderer = build_cache.CACHE.take(key) if key is not None else None
        if renderer is not None:
            try:
                renderer.update_shading(sd_scene)
                return renderer, True
            except ValueError:  # its triangles differ after all: build anew
                renderer = None
        return sd.Renderer(sd_scene, displacement, settings=rs, progress=self.progress), False

    def run(self, sd):
        scene, settings = self.scene, self.settings
        peak = memory.PeakTracker()  # after the module import: its size is not the render's
        self.stats("Exporting scene")
        desc = export.export_scene(self.depsgraph, smooth_shading=settings.smooth_shading,
                                   should_stop=self.should_stop)
        for w in dict.fromkeys(desc["warnings"]):  # each once, in order
            self.warn(w)
        frame = _Frame(scene.render, desc["camera"])
        sd_scene = scene_build.build_scene(sd, desc)
        disp_kwargs = scene_build.displacement_kwargs(settings, desc)
        displacement = sd.Displacement(**disp_kwargs)
        rs = scene_build.render_settings(sd, scene, frame, self.depsgraph.view_layer)
        limit = max(int(settings.build_cache_mb), 0) * 1024 * 1024
        build_cache.CACHE.trim(limit)
        key = build_cache.build_key(desc, disp_kwargs, rs) if limit > 0 else None
        self.triangles = export.triangle_count(desc)
        t_export = time.perf_counter() - self.t0
        width, height = frame.size
        result = self.engine.begin_result(0, 0, width, height, layer=self.depsgraph.view_layer.name)
        try:
            layer = result.layers[0]

            def preview(image):
                passes.write_passes(layer, scene_build.film_pixels(image, rs), image, frame)
                self.engine.update_result(result)

            t1 = time.perf_counter()
            try:
                renderer, cached = self._renderer(sd, key, sd_scene, displacement, rs)
                image = renderer.render(rs, progress=self.progress, preview=preview,
                                        preview_interval=PREVIEW_SECONDS, keep_partial=True)
            except sd.Cancelled:  # Esc during the packing or the BVH build: no sample to keep
                raise export.Stopped() from None
            t_render = time.perf_counter() - t1
            if key is not None and not image.stats.get("cancelled"):
                build_cache.CACHE.put(key, renderer, build_cache.built_bytes(image.stats), limit)
            del renderer
            combined = scene_build.film_pixels(image, rs)
            passes.write_passes(layer, combined, image, frame)
        finally:
            self.engine.end_result(result)
        stats = dict(image.stats)
        stats["build_cached"] = cached
        total = time.perf_counter() - self.t0
        state = "Cancelled, kept %d samples" % stats.get("samples_done", 0) if stats.get("cancelled") else \
            "%d samples" % stats.get("samples_done", settings.samples)
        if cached:
            state += " | cached build"
        self.stats("%s triangles | %s | Time %s | %.2f Mrays/s" % (f"{self.triangles:,}", state, _format_time(total),
                                                                  stats.get("rays_per_second", 0.0) / 1e6))
        color = np.asarray(image.color, dtype=np.float32)
        return {"color": color, "depth": units.planar_depth(image.depth, frame.pixel_cosines()),
                "normal": np.asarray(image.normal, dtype=np.float32), "width": width, "height": height,
                "region": frame.region, "full_size": (frame.width, frame.height), "stats": stats,
                "export_seconds": t_export, "render_seconds": t_render, "total_seconds": total,
                "peak_memory_bytes": peak.peak_increase(), "triangles": self.triangles,
                "environment": desc["environment"], "height_maps": scene_build.height_maps(desc)}
