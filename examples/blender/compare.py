"""Render a scene with SDF Displace and with Cycles' true displacement of the same operator.

    blender -b --factory-startup --python examples/blender/compare.py -- SCENE --out DIR \\
        [--op sinxyz] [--scale S] [--freq F] [--offset R] [--octaves N] [--subdivision N] \\
        [--subdivision-type SIMPLE|CATMULL_CLARK] [--adaptive [--dicing-rate PX]] \\
        [--size WxH] [--samples N] [--cycles-samples N] [--bounces N] [--seed N] \\
        [--height-map IMAGE | --height-waves N] [--amplitude FRACTION] [--midlevel M] [--bake-resolution N]

--height-map / --height-waves render surface-space displacement instead of an operator: every
mesh material gets Cycles' Displacement node (examples/blender/height_materials.py) fed by the
image or by a procedural sin(f x) sin(f y) sin(f z) of N waves across the object (which SDF
Displace bakes), with the amplitude a fraction of the bounding-box diagonal (default 0.003);
Cycles renders the same height maps through an Image Texture on its subdivided mesh.

SCENE is a .blend file or a glTF file (.glb / .gltf). A scene without a camera gets the
command line's automatic camera, one without lights and World its sun and sky. Writes
DIR/side_by_side.png (SDF Displace | Cycles | difference x4), sdf.png, cycles.png,
difference.png, sdf.exr, cycles.exr and report.json (times, memory, RMSE, PSNR, silhouette
IoU, depth and normal agreement). Runs from a built clone with no set-up: the add-on comes
from <clone>/addon and the module from <clone>/build*/python (or PYTHONPATH).
"""
import argparse
import json
import os
import sys

import bpy
import numpy as np

CLONE = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.join(CLONE, "addon"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # height_materials.py


def parse_args(argv):
    p = argparse.ArgumentParser(prog="compare.py", description=__doc__.split("\n")[0])
    p.add_argument("scene", help=".blend, .glb or .gltf file")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--op", default=None, choices=["none", "sinxyz", "fbm", "cells", "ridged"])
    p.add_argument("--scale", type=float, default=None, help="amplitude H in world units")
    p.add_argument("--freq", type=float, default=None, help="frequency per world unit")
    p.add_argument("--offset", type=float, default=None, help="shell offset r (default: r = H)")
    p.add_argument("--octaves", type=int, default=None)
    p.add_argument("--subdivision", type=int, default=None, help="Cycles' Subdivision Surface render levels")
    p.add_argument("--subdivision-type", choices=["SIMPLE", "CATMULL_CLARK"], default=None)
    p.add_argument("--adaptive", action="store_true", help="Cycles' adaptive subdivision instead of levels")
    p.add_argument("--dicing-rate", type=float, default=None)
    p.add_argument("--size", default=None, help="WxH (default: the scene's; 480x360 for glTF)")
    p.add_argument("--samples", type=int, default=None)
    p.add_argument("--cycles-samples", type=int, default=None)
    p.add_argument("--bounces", type=int, default=None)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--height-map", default=None,
                   help="surface space: this image (Non-Color) as every material's height")
    p.add_argument("--height-waves", type=float, default=None,
                   help="surface space: a procedural height of this many waves across the object (baked)")
    p.add_argument("--amplitude", type=float, default=0.003,
                   help="surface space: max |displacement| as a fraction of the bounding-box diagonal")
    p.add_argument("--midlevel", type=float, default=0.5)
    p.add_argument("--bake-resolution", type=int, default=None, help="height map size of a baked procedural")
    p.add_argument("--cycles-interpolated-normals", action="store_true",
                   help="surface space: Cycles displaces along the interpolated base normal (Vector Displacement)")
    return p.parse_args(argv)


def load_scene(path):
    ext = os.path.splitext(path)[1].lower()
    if not os.path.isfile(path):
        raise SystemExit("compare.py: %s: no such file" % path)
    if ext == ".blend":
        bpy.ops.wm.open_mainfile(filepath=path)
        return False
    if ext not in (".glb", ".gltf"):
        raise SystemExit("compare.py: %s: expected a .blend, .glb or .gltf file" % path)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import numpy

    numpy.bool = bool  # Blender 3.4's glTF importer still uses numpy.bool (removed in numpy 1.24)
    bpy.ops.import_scene.gltf(filepath=path)
    bpy.context.scene.world = None  # glTF has no World: the automatic sky stands in, as on the command line
    return True


def main():
    args = parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
    is_gltf = load_scene(os.path.abspath(args.scene))
    import sdf_displace
    from sdf_displace import comparison

    sdf_displace.register()
    scene = bpy.context.scene
    if args.size:
        w, h = (int(v) for v in args.size.lower().split("x"))
        scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = w, h, 100
    elif is_gltf:
        scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 480, 360, 100
    print("compare.py: added", comparison.add_automatic_camera_and_light(scene) or "nothing")
    scene.render.engine = "SDF_DISPLACE"
    s = scene.sdf_displace
    for arg, prop in (("op", "op"), ("scale", "scale"), ("freq", "freq"), ("octaves", "octaves"),
                      ("subdivision", "cycles_subdivision"), ("subdivision_type", "cycles_subdivision_type"),
                      ("dicing_rate", "cycles_dicing_rate"), ("samples", "samples"),
                      ("cycles_samples", "cycles_samples"), ("bounces", "bounces"), ("seed", "seed")):
        if getattr(args, arg) is not None:
            setattr(s, prop, getattr(args, arg))
    if args.offset is not None:
        s.use_auto_offset, s.offset = False, args.offset
    if args.adaptive:
        s.cycles_adaptive = True
    s.cycles_interpolated_normals = args.cycles_interpolated_normals
    height_setup = None
    if args.height_map or args.height_waves is not None:
        import height_materials

        if args.bake_resolution:
            s.height_bake_resolution = args.bake_resolution
        lo, hi = comparison._mesh_bounds(scene)
        height_setup = height_materials.add_displacement(
            scene, float(np.linalg.norm(hi - lo)), args.amplitude, args.midlevel,
            image_path=os.path.abspath(args.height_map) if args.height_map else None, waves=args.height_waves)
        print("compare.py: surface displacement", json.dumps(height_setup))
    report = comparison.Comparison(scene, out_dir=os.path.abspath(args.out)).run()
    if height_setup is not None:
        report["height_setup"] = height_setup
        with open(os.path.join(os.path.abspath(args.out), "report.json"), "w") as f:
            json.dump(report, f, indent=1)
    m = report["metrics"]
    print(json.dumps({"metrics": m, "sdf_displace": {k: report["sdf_displace"][k] for k in
                                                     ("total_seconds", "render_seconds", "peak_memory_mb")},
                      "cycles": {k: report["cycles"][k] for k in ("render_seconds", "peak_memory_mb",
                                                                   "cycles_reported_peak_mb")}}, indent=1))
    print("compare.py: wrote", report["images"]["side_by_side_png"])


main()
