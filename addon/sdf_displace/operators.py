"""Operators: Compare with Cycles."""
import time

import bpy

from .comparison import Comparison


def _summary(report):
    m, s, c = report["metrics"], report["sdf_displace"], report["cycles"]
    return ("Silhouette IoU %.3f, PSNR %.1f dB, depth diff %.2f%%, normal angle %.1f deg; SDF Displace %.2f s, "
            "Cycles %.2f s. Report: %s" % (m["silhouette_iou"], m["psnr_linear_rgb_db"],
                                           100.0 * m["median_relative_depth_difference"], m["mean_normal_angle_deg"],
                                           s["total_seconds"], c["render_seconds"], report["images"]["side_by_side_png"]))


def _show_in_image_editor(context, image_name):
    img = bpy.data.images.get(image_name)
    screen = context.window.screen if context.window else None
    if img is None or screen is None:
        return
    for area in screen.areas:
        if area.type == "IMAGE_EDITOR":
            area.spaces.active.image = img
            return


class SDF_DISPLACE_OT_compare_cycles(bpy.types.Operator):
    bl_idname = "sdf_displace.compare_cycles"
    bl_label = "Compare with Cycles"
    bl_description = ("Render the scene with SDF Displace and with Cycles' true displacement of the same "
                      "operator (on a temporary copy), then write a side-by-side image and a report")

    _job = None
    _timer = None

    @classmethod
    def poll(cls, context):
        return context.scene is not None and context.engine == "SDF_DISPLACE"

    def execute(self, context):
        try:
            report = Comparison(context.scene).run()
        except Exception as e:
            self.report({"ERROR"}, "Compare with Cycles: %s" % e)
            return {"CANCELLED"}
        self.report({"INFO"}, _summary(report))
        return {"FINISHED"}

    def invoke(self, context, event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        job = Comparison(context.scene)
        try:
            job.render_sdf()
            job.start_cycles()
        except Exception as e:
            job.cancel()
            self.report({"ERROR"}, "Compare with Cycles: %s" % e)
            return {"CANCELLED"}
        self._job = job
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.25, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC":
            job.cancel()
            self._end(context)
            self.report({"WARNING"}, "Compare with Cycles: cancelled")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if job.poll() is None:
            context.workspace.status_text_set("Compare with Cycles: Cycles is rendering the copy, %.0f s (Esc cancels)"
                                              % (time.perf_counter() - job.started))
            return {"PASS_THROUGH"}
        self._end(context)
        try:
            report = job.finish()
        except Exception as e:
            self.report({"ERROR"}, "Compare with Cycles: %s" % e)
            return {"CANCELLED"}
        _show_in_image_editor(context, "SDF Displace vs Cycles")
        self.report({"INFO"}, _summary(report))
        return {"FINISHED"}


classes = (SDF_DISPLACE_OT_compare_cycles,)

register, unregister = bpy.utils.register_classes_factory(classes)
