"""Compare with Cycles: the operator on Suzanne, and the headless script on a .glb."""
import json
import os
import subprocess
import sys
import tempfile

import bpy
import pytest
from conftest import CLONE, MODELS, add_suzanne, blender_command

import numpy as np

from sdf_displace import comparison, compat, engine
from sdf_displace.helpers import imageio, units


def _blender_to_gltf(v):
    x, y, z = v
    return (x, z, -y)


def test_automatic_camera_and_light_match_the_module():
    """helpers/units.py restates kernel/scene/scene.cpp's automatic camera and default sun and
    sky in Blender's frame: renders with them given explicitly equal the module's own."""
    sd = engine.native()
    rng = np.random.default_rng(3)
    pos = (rng.uniform(-1.0, 1.0, (60, 3)) * (1.5, 0.7, 1.0) + (0.3, -0.2, 0.5)).astype(np.float32)  # glTF frame
    idx = rng.integers(0, 60, (40, 3)).astype(np.int32)
    idx = idx[(idx[:, 0] != idx[:, 1]) & (idx[:, 1] != idx[:, 2]) & (idx[:, 0] != idx[:, 2])]
    settings = sd.RenderSettings(width=48, height=36, spp=2, bounces=1)
    none = sd.Displacement("none", 0.0)
    auto = sd.Scene()
    auto.add_mesh(pos, idx)
    explicit = sd.Scene()
    explicit.add_mesh(pos, idx)
    used = pos[np.unique(idx)]
    lo_b = np.min([units.gltf_to_blender(p) for p in used], axis=0)
    hi_b = np.max([units.gltf_to_blender(p) for p in used], axis=0)
    cam = units.auto_camera(lo_b, hi_b, 48 / 36)
    explicit.set_camera(sd.Camera(_blender_to_gltf(cam["position"]), _blender_to_gltf(cam["look_at"]),
                                  up=(0.0, 1.0, 0.0), fov_y_deg=cam["fov_y_deg"], clip_near=cam["clip_near"]))
    sun = units.DEFAULT_SUN_DIRECTION_GLTF
    explicit.add_light(sd.SunLight(sun, units.DEFAULT_SUN_COLOR, units.DEFAULT_SUN_IRRADIANCE,
                                   2.0 * units.DEFAULT_SUN_ANGULAR_RADIUS))
    explicit.set_environment(color=units.DEFAULT_SKY_COLOR)
    a = sd.render(auto, settings, none)
    b = sd.render(explicit, settings, none)
    assert np.allclose(np.asarray(a.depth)[np.isfinite(a.depth)], np.asarray(b.depth)[np.isfinite(a.depth)],
                       rtol=1e-4)
    assert np.array_equal(np.isfinite(a.depth), np.isfinite(b.depth))
    assert np.allclose(np.asarray(a.color), np.asarray(b.color), atol=1e-4)


def test_operator_on_suzanne_small_displacement(scene):
    add_suzanne(scene)
    added = comparison.add_automatic_camera_and_light(scene)
    assert added == ["camera", "sun", "sky"]
    s = scene.sdf_displace
    s.op, s.scale, s.freq = "sinxyz", 0.01, 10.0
    s.samples, s.cycles_subdivision = 8, 4
    s.compare_dir = tempfile.mkdtemp(prefix="sdf_cmp_test_")
    materials_before = {m.name for m in bpy.data.materials}
    assert bpy.ops.sdf_displace.compare_cycles() == {"FINISHED"}
    with open(os.path.join(s.compare_dir, "report.json")) as f:
        report = json.load(f)
    m = report["metrics"]
    print("COMPARE suzanne:", json.dumps({k: m[k] for k in ("silhouette_iou", "median_relative_depth_difference",
                                                             "mean_normal_angle_deg", "median_normal_angle_deg",
                                                             "psnr_linear_rgb_db")}),
          "times", report["sdf_displace"]["total_seconds"], report["cycles"]["render_seconds"],
          "memory MB", report["sdf_displace"]["peak_memory_mb"], report["cycles"]["peak_memory_mb"])
    assert m["silhouette_iou"] >= 0.95
    assert m["median_relative_depth_difference"] < 0.005
    assert m["median_normal_angle_deg"] < 3.0
    assert m["psnr_linear_rgb_db"] > 20.0
    for side in ("sdf_displace", "cycles"):
        assert report[side]["render_seconds"] > 0.0 and report[side]["peak_memory_mb"] is not None
    assert report["cycles"]["cycles_reported_peak_mb"] > 0.0
    # The outputs: the side-by-side (three panels) and the images loaded in Blender.
    w, h = imageio.read_png_size(report["images"]["side_by_side_png"])
    assert (w, h) == (3 * 160 + 8, 120)
    for name in comparison.IMAGE_NAMES:
        assert name in bpy.data.images and bpy.data.images[name].size[0] > 0
    # The user's scene is untouched: no new materials, no modifiers, Cycles not selected.
    assert {m.name for m in bpy.data.materials} == materials_before
    assert not scene.objects["Suzanne"].modifiers and scene.render.engine == "SDF_DISPLACE"


def test_headless_script_on_glb(tmp_path):
    glb = os.path.join(MODELS, "suzanne.glb")
    if not os.path.isfile(glb):
        pytest.skip("no %s" % glb)
    cmd = blender_command(os.path.join(CLONE, "examples", "blender", "compare.py"),
                          [glb, "--out", str(tmp_path), "--scale", "0.02", "--freq", "8", "--subdivision", "3",
                           "--size", "120x90", "--samples", "4"])
    env = dict(os.environ)
    env.pop("BLENDER_USER_SCRIPTS", None)  # the script finds the add-on in the clone by itself
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=240)
    sys.stdout.write(proc.stdout[-3000:])
    assert proc.returncode == 0, proc.stderr[-3000:]
    with open(tmp_path / "report.json") as f:
        report = json.load(f)
    assert report["resolution"] == [120, 90]
    assert report["metrics"]["silhouette_iou"] >= 0.9
    for name in ("side_by_side.png", "sdf.png", "cycles.png", "difference.png", "sdf.exr", "cycles.exr"):
        assert (tmp_path / name).is_file()


@pytest.mark.parametrize("op", ["none", "sinxyz", "fbm", "cells", "ridged"])
def test_cycles_graph_builds_for_every_operator(scene, op):
    from sdf_displace import cycles_setup
    from sdf_displace.helpers import nodespec

    mat = bpy.data.materials.new("M")
    graph = nodespec.displacement_graph(op, scale=0.02, freq=5.0, octaves=3, seed=2)
    cycles_setup.add_true_displacement(mat, graph)
    tree = mat.node_tree
    assert compat.displacement_method(mat) == "DISPLACEMENT"
    out = next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL")
    disp = out.inputs["Displacement"].links[0].from_node
    assert disp.type == "DISPLACEMENT" and disp.space == "WORLD"
    assert disp.inputs["Midlevel"].default_value == 0.0 and disp.inputs["Scale"].default_value == 1.0
    assert disp.inputs["Height"].is_linked
    assert all(link.is_valid for link in tree.links)
    assert len([n for n in tree.nodes if n.name.startswith("SDF ")]) == len(graph["nodes"]) + 1


def test_headless_script_with_material_displacement(tmp_path):
    """compare.py --height-waves: a procedural material displacement SDF Displace bakes and
    Cycles reads back as the same map; both sides displace (surface space)."""
    glb = os.path.join(MODELS, "suzanne.glb")
    if not os.path.isfile(glb):
        pytest.skip("no %s" % glb)
    cmd = blender_command(os.path.join(CLONE, "examples", "blender", "compare.py"),
                          [glb, "--out", str(tmp_path), "--height-waves", "4", "--amplitude", "0.01",
                           "--bake-resolution", "256", "--subdivision", "3", "--size", "120x90", "--samples", "4"])
    env = dict(os.environ)
    env.pop("BLENDER_USER_SCRIPTS", None)
    env["SDF_DISPLACE_HEIGHT_CACHE"] = str(tmp_path / "cache")
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=280)
    sys.stdout.write(proc.stdout[-3000:])
    assert proc.returncode == 0, proc.stderr[-3000:]
    with open(tmp_path / "report.json") as f:
        report = json.load(f)
    assert report["displacement"]["space"] == "surface"
    assert report["height_setup"]["amplitude_fraction"] == pytest.approx(0.01)
    assert len(os.listdir(tmp_path / "cache")) == 1  # one baked map, read by both renderers
    assert report["metrics"]["silhouette_iou"] >= 0.95
