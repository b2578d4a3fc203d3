"""Render farms: the exact command lines of Flamenco's stock job types, on a saved .blend, with
the add-on enabled in the worker's user preferences (as a farm worker has it), not on the
command line. Plain pytest: it starts Blender binaries (Debian's 3.4; the bpy module has no
command line) and merges tiles with OpenImageIO's oiiotool.

- Simple Blender Render: `blender -b FILE -E SDF_DISPLACE --render-output ... --render-format
  OPEN_EXR -f 1..3` (a chunk of frames);
- Single Image Render: one render per border tile without crop (`--python-expr` sets the
  border), merged into the frame; the merge must equal the full render pixel for pixel, since
  sampling is deterministic per pixel.
"""
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
CLONE = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(CLONE, "addon"))
from sdf_displace.helpers import imageio  # noqa: E402

BLENDER = shutil.which("blender")
OIIOTOOL = shutil.which("oiiotool")
pytestmark = pytest.mark.skipif(not (BLENDER and OIIOTOOL and os.environ.get("SDF_DISPLACE_MODULE_DIR")),
                                reason="needs blender, oiiotool and SDF_DISPLACE_MODULE_DIR")

MAKE_SCENE = """
import bpy
bpy.ops.wm.read_homefile(use_empty=True)  # keeps the preferences (the add-on)
scene = bpy.context.scene
scene.render.engine = "SDF_DISPLACE"
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 120, 90, 100
scene.sdf_displace.samples = 2
bpy.ops.mesh.primitive_monkey_add(location=(-1.0, 0.0, 0.0))
head = bpy.context.object
head.keyframe_insert("location", frame=1)
head.location = (1.0, 0.0, 0.0)
head.keyframe_insert("location", frame=3)
cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
scene.collection.objects.link(cam)
cam.location, cam.rotation_euler = (0.0, -7.0, 0.0), (1.5707963, 0.0, 0.0)
scene.camera = cam
sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
scene.collection.objects.link(sun)
sun.rotation_euler = (0.6, 0.3, 0.0)
world = bpy.data.worlds.new("World")
world.color = (0.2, 0.25, 0.3)
scene.world = world
scene.frame_start, scene.frame_end = 1, 3
bpy.ops.wm.save_as_mainfile(filepath=%(blend)r)
"""

TILE = ("import bpy; r = bpy.context.scene.render; r.use_border = True; r.use_crop_to_border = False; "
        "r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = %r, %r, %r, %r")


def _run(args, env, timeout=240):
    proc = subprocess.run([BLENDER] + args, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


@pytest.fixture(scope="module")
def farm(tmp_path_factory):
    """A worker's environment (the add-on enabled in its saved preferences) and a .blend."""
    root = tmp_path_factory.mktemp("farm")
    env = dict(os.environ, BLENDER_USER_SCRIPTS=os.path.join(CLONE, "addon"),
               BLENDER_USER_CONFIG=str(root / "config"))
    _run(["-b", "--python-exit-code", "1", "--python-expr",
          "import bpy; bpy.ops.preferences.addon_enable(module='sdf_displace'); bpy.ops.wm.save_userpref()"], env)
    blend = str(root / "scene.blend")
    script = root / "make_scene.py"
    script.write_text(MAKE_SCENE % {"blend": blend})
    _run(["-b", "--python-exit-code", "1", "--python", str(script)], env)
    return env, blend, root


def _rgba(path):
    exr = imageio.read_exr(path)
    return np.stack([exr[c] for c in "RGBA"], axis=-1)


def test_frame_chunk(farm):
    env, blend, root = farm
    out = root / "frames"
    _run(["-b", blend, "-E", "SDF_DISPLACE", "--render-output", str(out / "frame_######"), "--render-format",
          "OPEN_EXR", "-f", "1..3"], env)
    frames = [_rgba(str(out / ("frame_%06d.exr" % f))) for f in (1, 2, 3)]
    # The head moves from x = -1 to x = 1: its image moves right; frame 2 is half way (the two
    # keys' ease is symmetric), so by equal steps.
    def centre_x(img):
        lum = img[..., :3].mean(axis=-1)
        mask = np.abs(lum - lum[0, 0]) > 1e-3  # differs from the background (the world colour)
        return np.nonzero(mask)[1].mean()

    xs = [centre_x(f) for f in frames]
    assert xs[0] < xs[1] < xs[2], xs
    assert abs((xs[1] - xs[0]) - (xs[2] - xs[1])) < 1.5, xs


def test_border_tiles_merge_to_the_full_frame(farm):
    env, blend, root = farm
    out = root / "tiles"
    _run(["-b", blend, "-E", "SDF_DISPLACE", "--render-output", str(out / "full_"), "--render-format",
          "OPEN_EXR", "-f", "1"], env)
    tiles = []
    for i, (x0, x1, y0, y1) in enumerate([(0.0, 0.5, 0.0, 0.5), (0.5, 1.0, 0.0, 0.5), (0.0, 0.5, 0.5, 1.0),
                                          (0.5, 1.0, 0.5, 1.0)]):
        _run(["-b", blend, "-E", "SDF_DISPLACE", "--python-expr", TILE % (x0, x1, y0, y1), "--render-output",
              str(out / ("tile%d_" % i)), "--render-format", "OPEN_EXR", "-f", "1"], env)
        tiles.append(str(out / ("tile%d_0001.exr" % i)))
    merged = str(out / "merged.exr")
    # Outside its border a tile is empty (zero, alpha 0): the tiles add up to the frame.
    cmd = [OIIOTOOL, tiles[0]] + sum(([t, "--add"] for t in tiles[1:]), []) + ["-d", "float", "-o", merged]
    subprocess.run(cmd, check=True, capture_output=True, timeout=60)
    full = _rgba(str(out / "full_0001.exr"))
    every = [_rgba(t) for t in tiles]
    assert all(t[..., 3].max() == 1.0 and t[..., 3].min() == 0.0 for t in every)  # each holds a part only
    assert np.array_equal(_rgba(merged), full)
