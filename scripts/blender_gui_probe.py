"""Drives SDF Displace's Rendered viewport in a real Blender window and measures it.

    BLENDER_USER_SCRIPTS=$PWD/addon SDF_DISPLACE_MODULE_DIR=$PWD/build/python \\
      xvfb-run -a -s "-screen 0 1600x1000x24" blender --factory-startup --addons sdf_displace \\
      --python scripts/blender_gui_probe.py -- --out out/gui [--repeats 5] [--samples 32] [--docs docs]

Sets up Suzanne (Subdivision Surface, viewport level 2), a camera, a sun and a grey world,
SDF Displace as the engine and the Standard view transform, switches the 3D view to
RENDERED, then from bpy.app.timers alternately moves Suzanne and changes the displacement
scale (`repeats` times each). For each edit it records the time to the first image
view_draw draws for it (the coarse pass), to the first full-size pass and to the last
pass, from viewport.draw_log. Then screenshots of the 3D view and of the Render
Properties, the displayed pixels at Suzanne's centre and in a corner (read back from the
screenshot), and everything into <out>/viewport.json. Quits when done (exit code 0) or
after a time limit (exit code 1, the JSON says which step failed).
"""
import argparse
import json
import os
import statistics
import sys
import threading
import time
import traceback

import bpy
import mathutils
import numpy as np

WORLD = 0.05  # linear grey: the Standard view transform shows it as sRGB 63/255


def parse():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--out", required=True)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--samples", type=int, default=32)
    p.add_argument("--docs", default="", help="also write viewport_rendered.png and render_properties.png here")
    p.add_argument("--timeout", type=float, default=240.0)
    return p.parse_args(argv)


def setup(samples):
    scene = bpy.context.scene
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    bpy.ops.mesh.primitive_monkey_add(location=(0.0, 0.0, 0.0))
    suzanne = bpy.context.object
    mod = suzanne.modifiers.new("Subdivision", "SUBSURF")
    mod.levels, mod.render_levels = 2, 2
    bpy.ops.object.shade_smooth()
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (0.0, -5.5, 1.0), (1.39, 0.0, 0.0)
    scene.camera = cam
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy = 3.0
    sun.rotation_euler = (0.9, 0.0, 0.5)  # from the front, above and to the left: the face lit
    scene.collection.objects.link(sun)
    world = scene.world or bpy.data.worlds.new("World")
    scene.world = world
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (WORLD, WORLD, WORLD, 1.0)
    bg.inputs["Strength"].default_value = 1.0
    scene.render.engine = "SDF_DISPLACE"
    scene.view_settings.view_transform = "Standard"
    scene.sdf_displace.viewport_samples = samples
    return suzanne


def patch_differs(pixels, x, y, r=20):
    """The fraction of the pixels within r of region pixel (x, y) (from the bottom-left) that
    are not the world colour: the object seen there."""
    h = pixels.shape[0]
    row, col = h - 1 - int(y), int(x)
    patch = pixels[max(row - r, 0):row + r + 1, max(col - r, 0):col + r + 1, :3]
    return float((abs(patch - WORLD).max(axis=-1) > 0.02).mean())


def patch_covered(pixels, x, y, r=20):
    """The mean coverage (alpha) within r of region pixel (x, y) (from the bottom-left)."""
    h = pixels.shape[0]
    row, col = h - 1 - int(y), int(x)
    return float(pixels[max(row - r, 0):row + r + 1, max(col - r, 0):col + r + 1, 3].mean())


def rendered_box(pixels):
    """(x0, y0, x1, y1), pixels from the top-left, of what the object covers (alpha: Film >
    Transparent is on for this)."""
    ys, xs = (pixels[..., 3] > 0.0).nonzero()
    return [int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1] if len(xs) else None


def projected_box(region, rv3d, ob):
    """The same box from Blender's own projection of the evaluated mesh's vertices."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d

    ev = ob.evaluated_get(bpy.context.evaluated_depsgraph_get())
    me = ev.to_mesh()
    try:
        pts = [location_3d_to_region_2d(region, rv3d, ev.matrix_world @ v.co) for v in me.vertices]
    finally:
        ev.to_mesh_clear()
    xs, ys = [p.x for p in pts if p is not None], [region.height - p.y for p in pts if p is not None]
    return [min(xs), min(ys), max(xs), max(ys)]


def view3d():
    win = bpy.context.window_manager.windows[0]
    area = max((a for a in win.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)
    region = next(r for r in area.regions if r.type == "WINDOW")
    return win, area, region


def screenshot(win, area, path):
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.screen.screenshot_area(filepath=path)


def crop_png(path, width, height):
    """Keep the top-left width x height pixels of a PNG (Blender's images: rows bottom first)."""
    img = bpy.data.images.load(path, check_existing=False)
    try:
        w, h = img.size
        width, height = min(width, w), min(height, h)
        px = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
        top = px.reshape(h, w, 4)[h - height:, :width]
        out = bpy.data.images.new("crop", width, height, alpha=True)
        out.pixels.foreach_set(np.ascontiguousarray(top).reshape(-1))
        out.filepath_raw, out.file_format = path, "PNG"
        out.save()
        bpy.data.images.remove(out)
    finally:
        bpy.data.images.remove(img)


def screen_pixel(path, area, region, x, y):
    """The displayed sRGB colour (0..1) at region pixel (x, y), read from an area screenshot."""
    img = bpy.data.images.load(path, check_existing=False)
    try:
        w, h = img.size
        px = img.pixels[:]
        ax, ay = region.x - area.x + int(x), region.y - area.y + int(y)  # both from the bottom-left
        i = (min(max(ay, 0), h - 1) * w + min(max(ax, 0), w - 1)) * img.channels
        return [round(v, 4) for v in px[i:i + 3]]
    finally:
        bpy.data.images.remove(img)


def run(args, out):
    from bpy_extras.view3d_utils import location_3d_to_region_2d
    from sdf_displace import viewport

    viewport.KEEP_PIXELS = True
    suzanne = setup(args.samples)
    win, area, region = view3d()
    space = area.spaces.active
    space.shading.type = "RENDERED"
    for a in win.screen.areas:  # the Properties editor on the Render tab, for its screenshot
        if a.type == "PROPERTIES":
            a.spaces.active.context = "RENDER"
    space.overlay.show_floor = False
    space.overlay.show_axis_x = space.overlay.show_axis_y = False
    for ob in bpy.context.view_layer.objects:
        ob.select_set(False)
    rv3d = space.region_3d
    rv3d.view_perspective = "PERSP"
    rv3d.view_location, rv3d.view_distance = (0.0, 0.0, 0.0), 6.0
    out["region"] = [region.width, region.height]
    out["steps"].append("setup")

    def wait(cond, what, limit=60.0):
        t0 = time.perf_counter()
        while not cond():
            if time.perf_counter() - t0 > limit:
                raise TimeoutError("waited %.0f s for %s" % (limit, what))
            yield 0.02

    def entries_after(t):
        return [e for e in viewport.draw_log if e["submitted"] >= t]

    yield from wait(lambda: any(e["finished"] for e in viewport.draw_log), "the first finished image", 120.0)
    out["first_render_s"] = viewport.draw_log[-1]["time"] - viewport.draw_log[0]["submitted"]
    out["steps"].append("first image")
    scene = bpy.context.scene
    edits = []
    for k in range(2 * args.repeats):
        kind = "move" if k % 2 == 0 else "scale"
        t_edit = time.perf_counter()
        if kind == "move":
            suzanne.location.x += 0.15 if k % 4 == 0 else -0.15
        else:
            scene.sdf_displace.scale += 0.01 if k % 4 == 1 else -0.01
            scene.update_tag()  # what the UI's property edit does: a Scene update and a redraw of every region
            area.tag_redraw()
        yield from wait(lambda: any(e["width"] == region.width for e in entries_after(t_edit)), "a full pass")
        new = entries_after(t_edit)
        full = next(e for e in new if e["width"] == region.width)
        edits.append({"kind": kind, "first_image_s": new[0]["time"] - t_edit, "first_pixels": new[0]["width"],
                      "full_image_s": full["time"] - t_edit, "generation": new[0]["generation"],
                      "job_start_s": new[0]["submitted"] - t_edit, "first_ready_s": new[0]["ready"] - t_edit,
                      "first_render_s": new[0]["render_seconds"], "full_render_s": full["render_seconds"],
                      "thread_took_s": new[0]["started"] - t_edit, "build_s": new[0]["build_seconds"]})
        yield 0.3  # the next edit cancels the samples now accumulating
    out["edits"] = edits
    for kind in ("move", "scale"):
        vals = [e["first_image_s"] for e in edits if e["kind"] == kind]
        fulls = [e["full_image_s"] for e in edits if e["kind"] == kind]
        out["median_first_image_s_" + kind] = statistics.median(vals)
        out["median_full_image_s_" + kind] = statistics.median(fulls)
    out["steps"].append("edits")
    # The views, as plain triangles (Geometry: Plain Triangles) so that the silhouette is the
    # mesh's: the free perspective view, through the scene camera, and orthographic (drawn in
    # perspective, with a warning, where the module has no orthographic camera).
    t_edit_mode = time.perf_counter()
    scene.sdf_displace.mode = "triangles"
    scene.render.film_transparent = True  # alpha: the coverage, whatever the shading
    scene.update_tag()
    area.tag_redraw()
    for mode in ("PERSP", "CAMERA", "ORTHO"):
        t_view = time.perf_counter() if mode != "PERSP" else t_edit_mode
        rv3d.view_perspective = mode
        yield from wait(lambda: any(e["width"] == region.width for e in entries_after(t_view)), mode + " view")
        yield 0.5  # Blender may still settle the view (a second restart): take the newest job's pass
        last_gen = viewport.draw_log[-1]["generation"]

        # A full-size pass of the newest job whose pixels the log kept (the first two passes
        # and the last: a drawn pass 2 or later keeps none when pass 1 was never drawn).
        def settled(e):
            return e["width"] == region.width and e["generation"] == last_gen and e["pixels"] is not None

        yield from wait(lambda: any(settled(e) for e in viewport.draw_log), mode + " view, settled")
        full = next(e for e in viewport.draw_log if settled(e))
        out.setdefault("view_generations", {})[mode] = [e["generation"] for e in entries_after(t_view)]
        c = location_3d_to_region_2d(region, rv3d, suzanne.matrix_world.translation)
        px = full["pixels"]
        out["view_" + mode.lower()] = {"first_full_s": full["time"] - t_view,
                                       "centre_covered": patch_covered(full["pixels"], c.x, c.y),
                                       "rendered_box": rendered_box(full["pixels"]),
                                       "projected_box": projected_box(region, rv3d, suzanne)}
        yield 0.3
        screenshot(win, area, os.path.join(args.out, "viewport_%s.png" % mode.lower()))
    rv3d.view_perspective = "PERSP"
    scene.sdf_displace.mode = "sdf"
    scene.render.film_transparent = False
    scene.update_tag()
    out["steps"].append("views")
    t_last = time.perf_counter()
    # One more restart, then let it finish: a three-quarter view, and a wider Properties editor
    # (its labels are cut at the factory width) for the screenshots.
    rv3d.view_rotation = mathutils.Euler((1.3, 0.0, 0.35)).to_quaternion()
    rv3d.view_location, rv3d.view_distance = (0.0, 0.0, 0.0), 7.0
    props = next(a for a in win.screen.areas if a.type == "PROPERTIES")
    yield from wait(lambda: any(e["finished"] for e in entries_after(t_last)), "the final image", 180.0)
    final = [e for e in entries_after(t_last) if e["finished"]][0]
    out["final_image_s"] = final["time"] - t_last
    out["final_samples"] = final["samples"]
    centre = location_3d_to_region_2d(region, rv3d, suzanne.matrix_world.translation)
    out["centre_px"] = [float(centre.x), float(centre.y)]
    pixels = final["pixels"]  # top row first, scene-linear RGBA
    h, w = pixels.shape[:2]
    out["rendered_centre"] = [float(v) for v in pixels[h - 1 - int(centre.y), int(centre.x), :4]]
    out["rendered_centre_differs"] = patch_differs(pixels, centre.x, centre.y)
    try:
        viewport._engine_module().native().Camera.from_matrix(np.eye(4), projection="orthographic", ortho_scale=1.0)
        out["native_ortho"] = True
    except TypeError:
        out["native_ortho"] = False
    out["rendered_corner"] = [float(v) for v in pixels[2, 2, :4]]
    out["rendered_differs_fraction"] = float((abs(pixels[..., :3] - WORLD).max(axis=-1) > 0.02).mean())
    os.makedirs(args.out, exist_ok=True)
    # The displayed pixels, overlays off (the origin dot, the 3D cursor and the text sit on top).
    space.overlay.show_overlays = False
    yield 0.5
    check = os.path.join(args.out, "viewport_check.png")
    screenshot(win, area, check)
    out["screen_centre"] = screen_pixel(check, area, region, centre.x, centre.y)
    out["screen_corner"] = screen_pixel(check, area, region, 4, 4)
    out["draws_before_overlays"] = len(viewport.draw_log)
    space.overlay.show_overlays = True
    yield 0.5
    out["overlay_restarted"] = len(viewport.draw_log) != out["draws_before_overlays"]
    screenshot(win, area, os.path.join(args.out, "viewport_rendered.png"))
    if args.docs:
        import shutil

        shutil.copy(os.path.join(args.out, "viewport_rendered.png"), os.path.join(args.docs, "viewport_rendered.png"))
    out["steps"].append("screenshots")
    # Leaving Rendered shading frees the engine: its render thread must end.
    space.shading.type = "SOLID"
    t_solid = time.perf_counter()
    yield from wait(lambda: not any(t.name == "sdf_displace viewport" for t in threading.enumerate()),
                    "the render thread to end", 5.0)
    out["thread_ended_s"] = time.perf_counter() - t_solid
    # The Render Properties, maximised (its labels are cut at the factory width), the top 700 rows.
    with bpy.context.temp_override(window=win, area=props):
        bpy.ops.screen.screen_full_area()
    yield 0.5
    props = next(a for a in win.screen.areas if a.type == "PROPERTIES")
    path = os.path.join(args.out, "render_properties.png")
    screenshot(win, props, path)
    crop_png(path, 100000, 700)
    if args.docs:
        import shutil

        shutil.copy(path, os.path.join(args.docs, "render_properties.png"))
    out["ok"] = True


def main():
    args = parse()
    bpy.context.preferences.view.show_splash = False  # read before the splash would open, after this script
    out = {"ok": False, "steps": [], "blender": bpy.app.version_string}
    os.makedirs(args.out, exist_ok=True)
    steps = run(args, out)
    t0 = time.perf_counter()

    def finish(code):
        out["draws"] = len(__import__("sdf_displace.viewport", fromlist=["x"]).draw_log)
        with open(os.path.join(args.out, "viewport.json"), "w") as f:
            json.dump(out, f, indent=1)
        print("blender_gui_probe:", json.dumps({k: v for k, v in out.items() if k != "edits"}))
        if code:
            os._exit(code)
        bpy.ops.wm.quit_blender()  # a clean quit with the viewport engine alive (its atexit stop)

    def tick():
        try:
            if time.perf_counter() - t0 > args.timeout:
                raise TimeoutError("the probe ran past %.0f s" % args.timeout)
            return next(steps)
        except StopIteration:
            finish(0)
        except Exception:
            out["error"] = traceback.format_exc()
            finish(1)
        return None

    bpy.app.timers.register(tick, first_interval=1.0)


main()
