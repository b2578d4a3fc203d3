"""The Rendered viewport in a real Blender window (Blender under xvfb-run, llvmpipe GL): plain
pytest that runs scripts/blender_gui_probe.py and checks what it saw. view_draw must have
drawn an image that shows Suzanne (the displayed pixel at her centre is not the world's,
the corner's is the world colour through the Standard view transform, applied once), and
every edit (a move, a displacement scale change) must have restarted the render: a new
generation whose first image is the coarse pass.

Needs `blender`, `xvfb-run` and the module (SDF_DISPLACE_MODULE_DIR); skipped without them."""
import json
import os
import shutil
import subprocess

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
CLONE = os.path.normpath(os.path.join(HERE, "..", ".."))
PROBE = os.path.join(CLONE, "scripts", "blender_gui_probe.py")
SAMPLES = 4


def srgb(linear):
    return 12.92 * linear if linear <= 0.0031308 else 1.055 * linear ** (1.0 / 2.4) - 0.055


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    blender, xvfb = shutil.which("blender"), shutil.which("xvfb-run")
    if blender is None or xvfb is None:
        pytest.skip("needs blender and xvfb-run (scripts/install-deps.sh --with-blender)")
    out = str(tmp_path_factory.mktemp("gui"))
    env = dict(os.environ)
    env.setdefault("BLENDER_USER_SCRIPTS", os.path.join(CLONE, "addon"))
    cmd = [xvfb, "-a", "-s", "-screen 0 1280x800x24", blender, "--factory-startup", "--addons", "sdf_displace",
           "--python", PROBE, "--", "--out", out, "--repeats", "1", "--samples", str(SAMPLES), "--timeout", "90"]
    proc = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=110)
    log = proc.stdout.decode(errors="replace")
    path = os.path.join(out, "viewport.json")
    assert os.path.exists(path), log[-3000:]
    with open(path) as f:
        result = json.load(f)
    assert proc.returncode == 0 and result["ok"], (result.get("error"), log[-3000:])
    assert "SDF Displace viewport:" not in log, log[-3000:]  # an exception caught in view_update/view_draw
    result["out"] = out
    return result


def test_view_draw_shows_the_object(probe):
    world = 0.05  # the probe's world colour, linear
    assert probe["final_samples"] == SAMPLES
    centre, corner = probe["rendered_centre"], probe["rendered_corner"]
    assert max(abs(c - world) for c in centre[:3]) > 0.05, centre
    assert probe["rendered_centre_differs"] > 0.8
    assert all(abs(c - world) < 1e-3 for c in corner[:3]), corner
    assert 0.02 < probe["rendered_differs_fraction"] < 0.9
    # On screen: the corner is the world through the Standard view transform, once.
    shown = probe["screen_corner"]
    assert all(abs(c - srgb(world)) < 0.01 for c in shown), shown
    assert max(abs(a - b) for a, b in zip(probe["screen_centre"], shown)) > 0.1, probe["screen_centre"]
    assert os.path.getsize(os.path.join(probe["out"], "viewport_rendered.png")) > 10000


def test_edits_restart_the_render(probe):
    edits = probe["edits"]
    assert [e["kind"] for e in edits] == ["move", "scale"]
    gens = [e["generation"] for e in edits]
    assert gens == sorted(set(gens)) and gens[0] >= 2  # each edit: a new job
    width = probe["region"][0]
    for e in edits:
        assert e["first_pixels"] == width // 4  # the coarse pass comes first
        assert 0.0 < e["first_image_s"] < 10.0 and e["first_image_s"] <= e["full_image_s"]
    assert not probe["overlay_restarted"]  # a redraw without an edit does not restart


def test_camera_and_ortho_views_and_leaving_rendered_mode(probe):
    for mode in ("persp", "camera", "ortho"):  # Suzanne around where Blender projects her centre in that view
        assert probe["view_" + mode]["centre_covered"] > 0.95, (mode, probe["view_" + mode])
    # Rendered as plain triangles, her silhouette (the coverage) is Blender's projection of her
    # vertices: the pixels it touches, to a pixel (a 3 % error in the field of view moves the
    # edges 5 pixels).
    views = ["persp", "camera"] + (["ortho"] if probe["native_ortho"] else [])
    for mode in views:
        b = probe["view_" + mode]
        (r0, r1, r2, r3), (p0, p1, p2, p3) = b["rendered_box"], b["projected_box"]
        assert all(abs(d) < 1.5 for d in (r0 - p0, r1 - p1, r2 - p2, r3 - p3)), (mode, b)
    assert probe["thread_ended_s"] < 3.0  # Solid shading frees the engine, and its thread ends
