"""Child-process entry of the comparison: renders a temporary copy of the scene with
Cycles' true displacement.

    blender -b --factory-startup COPY.blend --python cycles_worker.py -- CONFIG.json
    python cycles_worker.py --open COPY.blend --threads N -- CONFIG.json   (Blender as the bpy module)

CONFIG (written by comparison.py): scene, objects (names to displace), displacement
(nodespec.displacement_graph arguments), samples, seed, bounces, subdivision,
subdivision_type, adaptive, dicing_rate, addon_parent, exr, report. Writes the
render as a multilayer EXR (Combined, Depth, Normal) and a JSON report with the
render time and peak memory; Cycles' own memory figures are in its stats lines on
stdout, which the parent reads from the log (helpers/statsline.py).
"""
import json
import sys
import time

import bpy


def main():
    cfg = json.load(open(sys.argv[sys.argv.index("--") + 1]))
    sys.path.insert(0, cfg["addon_parent"])
    from sdf_displace import compat, cycles_setup

    compat.open_from_child_arguments(sys.argv)
    from sdf_displace.helpers import memory, statsline

    scene = bpy.data.scenes[cfg["scene"]]
    cycles_setup.configure_render(scene, cfg)
    cycles_setup.displace_objects(scene, cfg["objects"], cfg)
    device_peak = statsline.DevicePeak()
    bpy.app.handlers.render_stats.append(device_peak)
    tracker = memory.PeakTracker()
    t0 = time.perf_counter()
    bpy.ops.render.render(scene=scene.name)
    seconds = time.perf_counter() - t0
    peak = tracker.peak_increase()
    settings = scene.render.image_settings
    compat.set_multilayer_exr(settings)
    bpy.data.images["Render Result"].save_render(cfg["exr"], scene=scene)
    report = {"render_seconds": seconds, "peak_memory_bytes": peak}
    if device_peak.peak_mb is not None:
        report["cycles_peak_mb"] = device_peak.peak_mb
    with open(cfg["report"], "w") as f:
        json.dump(report, f, indent=1)


main()  # run with --python-exit-code 1: an exception fails the child
