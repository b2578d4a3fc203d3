"""Compare with Cycles: the scene rendered by SDF Displace here and by Cycles with true
displacement in a child Blender on a temporary copy, then the side-by-side PNG, the
images and a JSON report (see README "Compare with Cycles").

Comparison(scene, out_dir).run() does it all; the operator drives the same steps
(render_sdf, start_cycles, poll, finish) from a modal timer so Esc stays live.
"""
import json
import os
import shutil
import subprocess
import tempfile
import time

import bpy
import numpy as np

from . import compat, cycles_setup, engine, export, properties
from .helpers import imageio, metrics, sidebyside, statsline, units

IMAGE_NAMES = ("SDF Displace", "Cycles", "Difference x4", "SDF Displace vs Cycles")
GEOMETRY_TYPES = export.GEOMETRY_TYPES


class ComparisonError(Exception):
    pass


def output_dir(scene):
    path = scene.sdf_displace.compare_dir or "//sdf_compare/"
    if path.startswith("//") and not bpy.data.filepath:
        return os.path.join(tempfile.gettempdir(), "sdf_compare")
    return os.path.abspath(bpy.path.abspath(path))


def _channels(exr, suffixes):
    """The (H, W, n) stack of the channels of `exr` whose names end with `suffixes`."""
    out = []
    for suffix in suffixes:
        names = [n for n in exr if n.endswith(suffix)]
        if not names:
            raise ComparisonError("Cycles EXR: no channel '*%s' (has %s)" % (suffix, ", ".join(sorted(exr))))
        out.append(exr[sorted(names, key=len)[0]])
    return np.stack(out, axis=-1)


def cycles_passes(path, background):
    """Combined (composited over the constant background, as the SDF side renders it),
    Depth, geometric normal (the True Normal AOV; the Normal pass, which is the shading
    normal, for EXRs without it) and coverage from the child's EXR, row 0 at the top."""
    exr = imageio.read_exr(path)
    color = _channels(exr, (".Combined.R", ".Combined.G", ".Combined.B", ".Combined.A"))
    alpha = color[..., 3]
    color = color.copy()
    color[..., :3] += (1.0 - alpha[..., None]) * np.asarray(background, np.float32)
    aov = ".%s." % cycles_setup.TRUE_NORMAL_AOV
    normal = (_channels(exr, tuple(aov + c for c in "RGB")) if any(aov in n for n in exr)
              else _channels(exr, (".Normal.X", ".Normal.Y", ".Normal.Z")))
    return {"color": color, "alpha": alpha, "depth": _channels(exr, (".Depth.Z",))[..., 0], "normal": normal}


def geometric_figures(sdf, cyc):
    """Report figures: coverage > 0.5 is a hit (the silhouette); depth and normals are
    compared where both sides cover the pixel fully (no edge averaging)."""
    a = {"color": sdf["color"], "depth": sdf["depth"], "normal": sdf["normal"], "hit": sdf["alpha"] > 0.5}
    b = {"color": cyc["color"], "depth": cyc["depth"], "normal": cyc["normal"], "hit": cyc["alpha"] > 0.5}
    figures = metrics.compare_passes(a, b)
    solid = (sdf["alpha"] > 0.999) & (cyc["alpha"] > 0.999)
    figures["median_relative_depth_difference"] = metrics.median_relative_depth_difference(
        sdf["depth"], cyc["depth"], solid)
    figures["mean_normal_angle_deg"] = metrics.mean_normal_angle_deg(sdf["normal"], cyc["normal"], solid)
    figures["median_normal_angle_deg"] = metrics.median_normal_angle_deg(sdf["normal"], cyc["normal"], solid)
    figures["solid_pixels"] = int(np.count_nonzero(solid))
    return figures


def _load_image(path, name):
    img = bpy.data.images.get(name)
    if img is not None:
        bpy.data.images.remove(img)
    img = bpy.data.images.load(path)
    img.name = name
    return img


def _mesh_bounds(scene):
    """World-space bounds of every visible mesh vertex (the renderer's scene bounds)."""
    dg = bpy.context.evaluated_depsgraph_get()
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for ob in scene.objects:
        if ob.type not in GEOMETRY_TYPES or ob.hide_render:
            continue
        ev = ob.evaluated_get(dg)
        me = ev.to_mesh()
        try:
            if me is None or not len(me.vertices):
                continue
            co = np.empty(len(me.vertices) * 3, dtype=np.float32)
            me.vertices.foreach_get("co", co)
            p = np.asarray(co, np.float64).reshape(-1, 3) @ np.array(ev.matrix_world)[:3, :3].T
            p += np.array(ev.matrix_world)[:3, 3]
            lo, hi = np.minimum(lo, p.min(axis=0)), np.maximum(hi, p.max(axis=0))
        finally:
            ev.to_mesh_clear()
    return lo, hi


def _point_down(ob, direction):
    from mathutils import Vector

    ob.rotation_mode = "QUATERNION"
    ob.rotation_quaternion = Vector(direction).to_track_quat("-Z", "Y")


def add_automatic_camera_and_light(scene):
    """The command line's automatic camera (a scene without one) and sun and sky (a scene
    without lights and World), in Blender's frame: helpers/units.py. Returns what it added."""
    added = []
    if scene.camera is None:
        lo, hi = _mesh_bounds(scene)
        if not np.all(np.isfinite(lo)):
            lo, hi = -np.ones(3), np.ones(3)
        w, h = units.render_size(scene.render.resolution_x, scene.render.resolution_y,
                                 scene.render.resolution_percentage)
        auto = units.auto_camera(lo, hi, w / h)
        cam = bpy.data.cameras.new("SDF Auto Camera")
        cam.sensor_fit = "VERTICAL"
        cam.lens = 0.5 * cam.sensor_height / np.tan(np.radians(0.5 * auto["fov_y_deg"]))
        cam.clip_start = auto["clip_near"]
        cam.clip_end = max(100.0, 100.0 * auto["distance"])
        ob = bpy.data.objects.new(cam.name, cam)
        scene.collection.objects.link(ob)
        ob.location = auto["position"]
        _point_down(ob, np.asarray(auto["look_at"]) - np.asarray(auto["position"]))
        scene.camera = ob
        added.append("camera")
    has_lights = any(ob.type == "LIGHT" and not ob.hide_render for ob in scene.objects)
    if not has_lights and scene.world is None:
        sun = bpy.data.lights.new("SDF Default Sun", "SUN")
        sun.energy = units.DEFAULT_SUN_IRRADIANCE
        sun.color = units.DEFAULT_SUN_COLOR
        sun.angle = 2.0 * units.DEFAULT_SUN_ANGULAR_RADIUS
        ob = bpy.data.objects.new(sun.name, sun)
        scene.collection.objects.link(ob)
        _point_down(ob, units.default_sun_direction())
        world = bpy.data.worlds.new("SDF Default Sky")
        bg = compat.node_tree(world, create=True).nodes["Background"]
        bg.inputs["Color"].default_value = tuple(units.DEFAULT_SKY_COLOR) + (1.0,)
        bg.inputs["Strength"].default_value = 1.0
        scene.world = world
        added += ["sun", "sky"]
    return added


def displaced_objects(scene):
    """Names of the objects SDF Displace displaces, instanced ones included."""
    dg = bpy.context.evaluated_depsgraph_get()
    names = set()
    for inst in dg.object_instances:
        ob = inst.object.original
        if inst.object.type in GEOMETRY_TYPES and ob.sdf_displace.displace:
            names.add(ob.name)
    return sorted(names)


def write_height_maps(maps, folder):
    """The height maps SDF Displace rendered (scene_build.height_maps), each written to a float
    EXR for the Cycles child: both renderers then read one map. Returns the child's entries."""
    entries = []
    for i, (key, h) in enumerate(sorted(maps.items())):
        path = os.path.join(folder, "height_%d.exr" % i)
        px = np.ascontiguousarray(h["pixels"], dtype=np.float32)
        imageio.write_exr(path, {"R": px, "G": px, "B": px})  # grey: Cycles' colour-to-float is then exact
        entries.append({"key": key, "exr": path, "material": h["material"], "object": h["object"],
                        "kind": h["kind"], "midlevel": h["midlevel"], "node_scale": h["node_scale"],
                        "space": h["space"]})
    return entries


class Comparison:
    def __init__(self, scene, out_dir=None):
        self.scene = scene
        self.out_dir = out_dir or output_dir(scene)
        self.proc = None
        self.sdf = None
        self.tmp = None
        self.started = None
        self.report = None
        s = scene.sdf_displace
        self.cfg = {
            "scene": scene.name,
            "objects": displaced_objects(scene),
            "displacement": properties.displacement_kwargs(s) if s.mode == "sdf" else {"op": "none", "scale": 0.0},
            "samples": s.cycles_samples or s.samples, "seed": s.seed, "bounces": s.bounces,
            "exposure": s.exposure,
            "subdivision": s.cycles_subdivision, "subdivision_type": s.cycles_subdivision_type,
            "adaptive": s.cycles_adaptive, "dicing_rate": s.cycles_dicing_rate,
            "interpolated_normals": bool(s.cycles_interpolated_normals),
            "addon_parent": os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
        }

    # --- steps ---------------------------------------------------------------------------

    def render_sdf(self):
        """Renders the scene with SDF Displace (the Render Result shows it too)."""
        if self.scene.render.engine != engine.SDFDisplaceRenderEngine.bl_idname:
            raise ComparisonError("select SDF Displace as the render engine first")
        engine.LAST_RENDER = None
        # Both sides sample the pixel centres only (cycles_setup.configure_render): the geometry
        # is compared ray for ray. With a wider filter Cycles averages its normal and depth over
        # the pixel while the SDF side's come from its first sample, which alone gave a mean
        # normal angle of 3-6 degrees on flat-faceted meshes.
        s = self.scene.sdf_displace
        film = s.filter_type, s.filter_width
        s.filter_type, s.filter_width = "BOX", 0.01  # the smallest width
        try:
            bpy.ops.render.render(scene=self.scene.name)
        finally:
            s.filter_type, s.filter_width = film
        if engine.LAST_RENDER is None:
            raise ComparisonError("the SDF Displace render did not finish")
        self.sdf = engine.LAST_RENDER
        self.sdf["alpha"] = self.sdf["color"][..., 3]

    def start_cycles(self):
        """Saves a temporary copy of the file and starts the Cycles child on it."""
        os.makedirs(self.out_dir, exist_ok=True)
        self.tmp = tempfile.mkdtemp(prefix="sdf_compare_")
        blend = os.path.join(self.tmp, "scene.blend")
        bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True, relative_remap=True, check_existing=False)
        self.cfg.update(exr=os.path.join(self.out_dir, "cycles.exr"), report=os.path.join(self.tmp, "cycles.json"))
        self.cfg["height_maps"] = write_height_maps(self.sdf.get("height_maps") or {}, self.tmp)
        if self.cfg["height_maps"]:
            self.cfg["displacement"] = {"space": "surface", "materials": sorted({e["material"] for e in
                                                                                 self.cfg["height_maps"]})}
        cfg_path = os.path.join(self.tmp, "config.json")
        with open(cfg_path, "w") as f:
            json.dump(self.cfg, f, indent=1)
        worker = os.path.join(os.path.dirname(os.path.abspath(__file__)), "cycles_worker.py")
        threads = self.scene.render.threads if self.scene.render.threads_mode == "FIXED" else 0
        cmd = compat.child_blender_command(blend, worker, [cfg_path], threads)
        self.log_path = os.path.join(self.out_dir, "cycles.log")
        self.log = open(self.log_path, "w")
        self.started = time.perf_counter()
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT)

    def poll(self):
        """None while Cycles runs, else its exit code."""
        return self.proc.poll()

    def cancel(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self._cleanup()

    def _cleanup(self):
        if getattr(self, "log", None):
            self.log.close()
            self.log = None
        if self.tmp:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None

    def finish(self):
        """Reads the Cycles result, writes the outputs and loads the images; returns the report."""
        try:
            code = self.proc.wait()
            wall = time.perf_counter() - self.started
            if code != 0:
                raise ComparisonError("the Cycles render failed (exit code %d); see %s" % (code, self.log_path))
            with open(self.cfg["report"]) as f:
                cyc_report = json.load(f)
            self.log.flush()
            with open(self.log_path) as f:
                cyc_report.update(statsline.last_stats(f.read()))
        finally:
            self._cleanup()
        env = self.sdf["environment"]
        background = np.asarray(env["color"], np.float32) * np.float32(env["strength"])
        cyc = cycles_passes(self.cfg["exr"], background)
        if cyc["color"].shape[:2] != self.sdf["color"].shape[:2]:
            raise ComparisonError("Cycles rendered %s, SDF Displace %s" % (cyc["color"].shape[:2],
                                                                          self.sdf["color"].shape[:2]))
        figures = geometric_figures(self.sdf, cyc)
        paths = self._write_images(cyc)
        self.report = self._report(figures, cyc_report, wall, paths)
        with open(os.path.join(self.out_dir, "report.json"), "w") as f:
            json.dump(self.report, f, indent=1)
        for key, name in zip(("sdf_png", "cycles_png", "difference_png", "side_by_side_png"), IMAGE_NAMES):
            _load_image(paths[key], name)
        return self.report

    def run(self):
        self.render_sdf()
        self.start_cycles()
        return self.finish()

    # --- outputs -------------------------------------------------------------------------

    def _write_images(self, cyc):
        d = self.out_dir
        paths = {k: os.path.join(d, f) for k, f in (("sdf_png", "sdf.png"), ("cycles_png", "cycles.png"),
                                                    ("difference_png", "difference.png"),
                                                    ("side_by_side_png", "side_by_side.png"),
                                                    ("sdf_exr", "sdf.exr"), ("cycles_exr", "cycles.exr"))}
        a, b = self.sdf["color"], cyc["color"]
        imageio.write_png(paths["sdf_png"], sidebyside.to_display(a))
        imageio.write_png(paths["cycles_png"], sidebyside.to_display(b))
        imageio.write_png(paths["difference_png"], sidebyside.to_display(sidebyside.difference(a, b)))
        imageio.write_png(paths["side_by_side_png"], sidebyside.side_by_side(a, b))
        channels = {c: a[..., i] for i, c in enumerate("RGBA")}
        channels["Z"] = self.sdf["depth"]
        channels.update({"N.%s" % c: self.sdf["normal"][..., i] for i, c in enumerate("XYZ")})
        imageio.write_exr(paths["sdf_exr"], channels)
        return paths

    def _report(self, figures, cyc_report, wall, paths):
        s = self.sdf
        mb = 1.0 / (1024.0 * 1024.0)

        def to_mb(b):
            return None if b is None else b * mb

        stats = {k: (v if isinstance(v, (int, float, bool, str)) else str(v)) for k, v in s["stats"].items()}
        return {
            "scene": self.scene.name,
            "file": bpy.data.filepath,
            "resolution": [s["width"], s["height"]],
            "samples": {"sdf_displace": self.scene.sdf_displace.samples, "cycles": self.cfg["samples"]},
            "displacement": self.cfg["displacement"],
            "displaced_objects": self.cfg["objects"],
            "cycles_setup": {k: self.cfg[k] for k in ("subdivision", "subdivision_type", "adaptive", "dicing_rate",
                                                      "interpolated_normals")},
            "sdf_displace": {"render_seconds": s["render_seconds"], "total_seconds": s["total_seconds"],
                             "export_seconds": s["export_seconds"],
                             "peak_memory_mb": to_mb(s["peak_memory_bytes"]), "triangles": s["triangles"],
                             "stats": stats},
            "cycles": {"render_seconds": cyc_report["render_seconds"], "process_seconds": wall,
                       "peak_memory_mb": to_mb(cyc_report.get("peak_memory_bytes")),
                       "cycles_reported_peak_mb": cyc_report.get("cycles_peak_mb"),
                       "blender_reported_peak_mb": cyc_report.get("blender_peak_mb"),
                       "stats": cyc_report.get("line", "")},
            "metrics": figures,
            "notes": {"peak_memory_mb": "rise of the process's peak resident memory during the render "
                                        "(export, BVH and sampling included)",
                      "psnr_linear_rgb_db": "20 log10(1 / RMSE) on linear RGB, background included",
                      "silhouette_iou": "pixels covered more than half, SDF Displace vs Cycles",
                      "depth_normal": "median |dz|/z and mean normal angle over pixels both cover fully"},
            "images": paths,
        }
