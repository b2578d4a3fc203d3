"""Compare SDF Displace's Albedo pass with Cycles' base colour on a textured glTF model.

    blender -b --factory-startup --python examples/blender/compare_albedo.py -- MODEL.glb --out DIR \\
        [--size WxH] [--samples N] [--cycles-samples N] [--view X,Y,Z] [--texture-mode hit|centroid]

No displacement (triangles mode). Cycles renders every material's Base Color input (the
image textures and factors Blender's glTF importer wired into the Principled BSDF) as an
Emission of strength 1 seen directly: noise-free but for anti-aliasing, and it is the base
colour everywhere, metals included (Cycles' Diffuse Color pass is black on metals). Both
renderers use a 1-pixel box filter and the same camera (looking at the model's bounding-box
centre from direction --view, glTF axes). The comparison counts covered pixels only (alpha 1
in both: silhouette pixels mix in the background differently) and reports the mean absolute
difference of the sRGB-encoded colours in 8-bit steps (out of 255), and of the linear ones.

Writes DIR/report.json, DIR/sdf_albedo.png, DIR/cycles_albedo.png, DIR/difference_x8.png and
DIR/side_by_side.png (SDF Displace | Cycles | difference x8). The module comes from
<clone>/build*/python (or PYTHONPATH); Blender 3.4 (Debian) and 5.x both run it.
"""
import argparse
import glob
import json
import math
import os
import sys
import time

import bpy
import numpy as np

CLONE = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def import_module():
    for d in sorted(glob.glob(os.path.join(CLONE, "build*", "python"))):
        if os.path.isdir(os.path.join(d, "sdfdisplace")) and d not in sys.path:
            sys.path.insert(0, d)
    import sdfdisplace

    return sdfdisplace


def parse_args(argv):
    p = argparse.ArgumentParser(prog="compare_albedo.py", description=__doc__.split("\n")[0])
    p.add_argument("model", help=".glb or .gltf file")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--size", default="512x512", help="WxH")
    p.add_argument("--samples", type=int, default=64, help="SDF Displace samples per pixel")
    p.add_argument("--cycles-samples", type=int, default=64)
    p.add_argument("--view", default="0.6,0.35,1.0", help="camera direction from the centre (glTF axes: +Y up)")
    p.add_argument("--fov", type=float, default=35.0, help="vertical field of view, degrees")
    p.add_argument("--texture-mode", default="hit", choices=["hit", "centroid"])
    return p.parse_args(argv)


def gltf_to_blender(v):
    # Blender's glTF importer: Blender (x, y, z) = glTF (x, -z, y).
    return (v[0], -v[2], v[1])


def blender_to_gltf(v):
    return (v[0], v[2], -v[1])


def model_bounds():
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for ob in bpy.context.scene.objects:
        if ob.type != "MESH":
            continue
        for corner in ob.bound_box:
            w = ob.matrix_world @ __import__("mathutils").Vector(corner)
            g = np.array(blender_to_gltf(w))
            lo = np.minimum(lo, g)
            hi = np.maximum(hi, g)
    return lo, hi


def base_color_as_emission():
    """Every material's surface becomes Emission(whatever feeds Principled's Base Color)."""
    for mat in bpy.data.materials:
        if not mat.use_nodes:
            continue
        nt = mat.node_tree
        bsdf = next((n for n in nt.nodes if n.type == "BSDF_PRINCIPLED"), None)
        out = next((n for n in nt.nodes if n.type == "OUTPUT_MATERIAL"), None)
        if bsdf is None or out is None:
            print("compare_albedo: material %s has no Principled BSDF; left as is" % mat.name)
            continue
        em = nt.nodes.new("ShaderNodeEmission")
        em.inputs["Strength"].default_value = 1.0
        base = bsdf.inputs["Base Color"]
        if base.is_linked:
            nt.links.new(base.links[0].from_socket, em.inputs["Color"])
        else:
            em.inputs["Color"].default_value = base.default_value
        nt.links.new(em.outputs["Emission"], out.inputs["Surface"])


def setup_cycles(scene, width, height, samples):
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 0
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.filter_width = 1.0
    scene.render.film_transparent = True
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    if scene.world is None:
        scene.world = bpy.data.worlds.new("black")
    scene.world.use_nodes = True
    bg = next((n for n in scene.world.node_tree.nodes if n.type == "BACKGROUND"), None)
    if bg is not None:
        bg.inputs["Strength"].default_value = 0.0
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGBA"


def add_camera(scene, pos_gltf, target_gltf, fov_deg):
    import mathutils

    cam_data = bpy.data.cameras.new("compare")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle_y = math.radians(fov_deg)
    cam_data.clip_start = 1e-3
    cam_data.clip_end = 1e4
    cam = bpy.data.objects.new("compare", cam_data)
    scene.collection.objects.link(cam)
    pos = mathutils.Vector(gltf_to_blender(pos_gltf))
    target = mathutils.Vector(gltf_to_blender(target_gltf))
    # Blender cameras look down -Z with +Y up; glTF +Y is Blender +Z.
    cam.matrix_world = mathutils.Matrix.Translation(pos) @ (target - pos).to_track_quat("-Z", "Y").to_matrix().to_4x4()
    scene.camera = cam


def render_cycles(path):
    scene = bpy.context.scene
    scene.render.filepath = path
    t = time.time()
    bpy.ops.render.render(write_still=True)
    seconds = time.time() - t
    img = bpy.data.images.load(path)
    w, h = img.size
    px = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(px)
    return px.reshape(h, w, 4)[::-1].copy(), seconds  # top row first


def srgb8(linear):
    c = np.clip(linear, 0.0, 1.0)
    s = np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return s * 255.0


def main(argv):
    args = parse_args(argv)
    sd = import_module()
    width, height = (int(v) for v in args.size.lower().split("x"))
    os.makedirs(args.out, exist_ok=True)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    if bpy.app.version < (3, 6, 0):
        np.bool = bool  # Blender 3.4's glTF importer still uses numpy.bool (removed in numpy 1.24)
    bpy.ops.import_scene.gltf(filepath=args.model)
    lo, hi = model_bounds()
    centre = (lo + hi) * 0.5
    radius = float(np.linalg.norm(hi - lo)) * 0.5
    view = np.array([float(v) for v in args.view.split(",")])
    view /= np.linalg.norm(view)
    dist = radius / math.sin(math.radians(args.fov) * 0.5) * 1.02
    pos = centre + view * dist

    scene = bpy.context.scene
    setup_cycles(scene, width, height, args.cycles_samples)
    add_camera(scene, tuple(pos), tuple(centre), args.fov)
    base_color_as_emission()
    cycles_rgba, cycles_seconds = render_cycles(os.path.join(args.out, "cycles.exr"))

    sd_scene = sd.Scene.load(args.model)
    cam = sd.Camera(position=tuple(pos), look_at=tuple(centre), up=(0.0, 1.0, 0.0), fov_y_deg=args.fov,
                    clip_near=1e-3)
    settings = sd.RenderSettings(width=width, height=height, spp=args.samples, bounces=0, mode="triangles",
                                 transparent_background=True, texture_mode=args.texture_mode)
    t = time.time()
    sd_scene.set_camera(cam)
    image = sd.render(sd_scene, settings, sd.Displacement("none"))
    sdf_seconds = time.time() - t
    albedo = np.asarray(image.albedo, dtype=np.float32)
    alpha = np.asarray(image.color, dtype=np.float32)[..., 3]

    covered = (alpha >= 0.999) & (cycles_rgba[..., 3] >= 0.999)
    ours8, theirs8 = srgb8(albedo), srgb8(cycles_rgba[..., :3])
    diff8 = np.abs(ours8 - theirs8)
    diff_lin = np.abs(albedo - cycles_rgba[..., :3])
    n = int(covered.sum())
    report = {
        "model": os.path.abspath(args.model),
        "size": [width, height],
        "samples": args.samples,
        "cycles_samples": args.cycles_samples,
        "texture_mode": args.texture_mode,
        "blender": bpy.app.version_string,
        "camera": {"position": [float(v) for v in pos], "look_at": [float(v) for v in centre], "fov_y_deg": args.fov},
        "covered_pixels": n,
        "mad_srgb8": float(diff8[covered].mean()) if n else None,
        "mad_linear_x255": float(diff_lin[covered].mean() * 255.0) if n else None,
        "p99_srgb8": float(np.percentile(diff8[covered].max(axis=-1), 99)) if n else None,
        "coverage_iou": float(((alpha >= 0.5) & (cycles_rgba[..., 3] >= 0.5)).sum() /
                              max(1, ((alpha >= 0.5) | (cycles_rgba[..., 3] >= 0.5)).sum())),
        "sdf_seconds": sdf_seconds,
        "cycles_seconds": cycles_seconds,
        "sdf_scene_warnings": list(sd_scene.warnings),
    }
    with open(os.path.join(args.out, "report.json"), "w") as f:
        json.dump(report, f, indent=2)

    def save_png(rgb_linear, name):
        sd.Image.from_color(np.ascontiguousarray(rgb_linear, dtype=np.float32)).save(os.path.join(args.out, name))

    def srgb_to_lin(s):
        s = np.clip(s / 255.0, 0.0, 1.0)
        return np.where(s <= 0.04045, s / 12.92, np.power((s + 0.055) / 1.055, 2.4))

    diff_vis = srgb_to_lin(np.clip(diff8 * 8.0, 0, 255)) * covered[..., None]
    save_png(albedo, "sdf_albedo.png")
    save_png(cycles_rgba[..., :3], "cycles_albedo.png")
    save_png(diff_vis, "difference_x8.png")
    save_png(np.concatenate([albedo, cycles_rgba[..., :3], diff_vis], axis=1), "side_by_side.png")
    print("compare_albedo: " + json.dumps({k: report[k] for k in ("covered_pixels", "mad_srgb8", "mad_linear_x255",
                                                                  "p99_srgb8", "coverage_iou")}))


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        main(argv)
    except SystemExit:
        raise
    except Exception as e:  # noqa: BLE001 - report and fail the Blender process
        import traceback

        traceback.print_exc()
        print("compare_albedo: %s" % e, file=sys.stderr)
        sys.exit(1)
