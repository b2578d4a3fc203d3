"""Time F12 re-renders with and without the build cache: the first render builds, the next ones
move the camera (and brighten the light), which changes neither geometry nor displacement.

    blender -b --factory-startup --python examples/blender/rerender_timing.py -- \\
        [--subdivision N] [--op sinxyz] [--scale S] [--freq F] [--size WxH] [--samples N] [--renders N]

The scene is Suzanne with a Simple subdivision of N levels (default 5: about 1M triangles at
render time) under a sun. Prints, per render, the wall time of bpy.ops.render.render() and
whether the build came from the cache; first with the cache off (Build Cache 0), then on.
"""
import argparse
import os
import statistics
import sys
import time

import bpy

CLONE = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.join(CLONE, "addon"))


def parse_args(argv):
    p = argparse.ArgumentParser(prog="rerender_timing.py", description=__doc__.split("\n")[0])
    p.add_argument("--subdivision", type=int, default=5)
    p.add_argument("--op", default="sinxyz", choices=["none", "sinxyz", "fbm", "cells", "ridged"])
    p.add_argument("--scale", type=float, default=0.02)
    p.add_argument("--freq", type=float, default=20.0)
    p.add_argument("--size", default="64x48")
    p.add_argument("--samples", type=int, default=1)
    p.add_argument("--renders", type=int, default=4)
    return p.parse_args(argv)


def main():
    args = parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import sdf_displace
    import sdf_displace.engine as engine

    sdf_displace.register()
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_monkey_add()
    mod = bpy.context.object.modifiers.new("Subdivision", "SUBSURF")
    mod.subdivision_type, mod.levels, mod.render_levels = "SIMPLE", 0, args.subdivision
    bpy.ops.object.camera_add(location=(0.0, -6.0, 0.3), rotation=(1.52, 0.0, 0.0))
    scene.camera = bpy.context.object
    bpy.ops.object.light_add(type="SUN", location=(0, 0, 5))
    sun = bpy.context.object
    w, h = (int(v) for v in args.size.lower().split("x"))
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = w, h, 100
    scene.render.engine = "SDF_DISPLACE"
    s = scene.sdf_displace
    s.op, s.scale, s.freq, s.samples = args.op, args.scale, args.freq, args.samples
    for limit_mb in (0, 4096):
        s.build_cache_mb = limit_mb
        times = []
        for i in range(args.renders):
            scene.camera.location.x = 0.1 * i
            sun.data.energy = 1.0 + i
            t0 = time.perf_counter()
            bpy.ops.render.render()
            times.append(time.perf_counter() - t0)
            r = engine.LAST_RENDER
            print("rerender_timing: cache %d MB, render %d: %.2f s, %s triangles, build %s"
                  % (limit_mb, i, times[-1], f"{r['triangles']:,}", "cached" if r["stats"]["build_cached"] else "built"),
                  flush=True)
        print("rerender_timing: cache %d MB: first %.2f s, median of the rest %.2f s"
              % (limit_mb, times[0], statistics.median(times[1:]) if len(times) > 1 else float("nan")), flush=True)


main()
