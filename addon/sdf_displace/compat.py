"""Differences between the Blender versions the add-on supports (3.4 to 5.x), in one place.

Everything else in the add-on calls these helpers instead of testing bpy.app.version itself:
- 4.0 renamed Principled BSDF inputs ("Emission" -> "Emission Color", ...) and made an area
  light of power P radiate P / (pi A) instead of P / (4 A);
- 4.1 removed Mesh.calc_normals_split() (corner normals are always there: Mesh.corner_normals)
  and moved Cycles' displacement method from material.cycles to the material itself;
- 5.0 deprecates Material.use_nodes / World.use_nodes (node trees are always used);
"""
import math

import bpy
import numpy as np

VERSION = tuple(bpy.app.version)
AREA_LIGHT_PI_NORMALIZED = VERSION >= (4, 0, 0)  # helpers/units.py area_radiance

# Principled BSDF inputs: the name of each input in every version, newest first.
_PRINCIPLED_INPUTS = {
    "emission": ("Emission Color", "Emission"),
    "specular": ("Specular IOR Level", "Specular"),
    "transmission": ("Transmission Weight", "Transmission"),
    "subsurface": ("Subsurface Weight", "Subsurface"),
    "coat": ("Coat Weight", "Clearcoat"),
    "sheen": ("Sheen Weight", "Sheen"),
}


def principled_input(node, key):
    """The Principled BSDF input socket for `key` (see _PRINCIPLED_INPUTS) in this version."""
    for name in _PRINCIPLED_INPUTS.get(key, (key,)):
        socket = node.inputs.get(name)
        if socket is not None:
            return socket
    raise KeyError("Principled BSDF has no input for %r in Blender %s" % (key, bpy.app.version_string))


def node_tree(id_block, create=False):
    """The node tree a material or world renders with, or None where it uses none.

    Before 5.0 a tree is only used while use_nodes is on; 5.0 always uses it (use_nodes is
    deprecated). create=True turns nodes on where that is still a setting."""
    if create and (id_block.node_tree is None or (VERSION < (5, 0, 0) and not id_block.use_nodes)):
        id_block.use_nodes = True  # in 5.x only where an old file has no tree yet
    if VERSION < (5, 0, 0) and not id_block.use_nodes:
        return None
    return id_block.node_tree


def set_displacement_method(material, method):
    """Cycles' Settings > Surface > Displacement of a material ('BUMP', 'DISPLACEMENT', 'BOTH')."""
    if VERSION >= (4, 1, 0):
        material.displacement_method = method
    else:
        material.cycles.displacement_method = method


def displacement_method(material):
    return material.displacement_method if VERSION >= (4, 1, 0) else material.cycles.displacement_method


def corner_normals(mesh):
    """(L, 3) float32 normals of each face corner (split normals: sharp edges, custom normals)."""
    out = np.empty(len(mesh.loops) * 3, dtype=np.float32)
    if VERSION >= (4, 1, 0):
        mesh.corner_normals.foreach_get("vector", out)
    else:
        mesh.calc_normals_split()
        mesh.loops.foreach_get("normal", out)
    return out.reshape(-1, 3)


# Panels of Blender's own UI shown with this engine besides those made for every engine
# ('BLENDER_RENDER'): the material and world surface panels that show the node inputs the
# engine reads, and the light panel (the same names in 3.4 and 5.0, checked in both).
EXTRA_PANELS = {"EEVEE_MATERIAL_PT_context_material", "EEVEE_MATERIAL_PT_surface", "EEVEE_WORLD_PT_surface",
                "DATA_PT_EEVEE_light"}



def use_adaptive_subdivision(scene, ob, modifier, dicing_rate):
    """Cycles' adaptive subdivision of `modifier` (a Subdivision Surface modifier, last in the
    stack) at `dicing_rate` pixels: an experimental feature in object.cycles before 5.0, a
    setting of the modifier itself (dicing rate in pixels) from 5.0 on."""
    if VERSION >= (5, 0, 0):
        modifier.use_adaptive_subdivision = True
        modifier.adaptive_space = "PIXEL"
        modifier.adaptive_pixel_size = float(dicing_rate)
    else:
        scene.cycles.feature_set = "EXPERIMENTAL"
        ob.cycles.use_adaptive_subdivision = True
    scene.cycles.dicing_rate = float(dicing_rate)


def child_blender_command(blend, script, script_args, threads=0):
    """The command line of a background Blender that opens `blend` (None: none) and runs `script`.

    Blender itself: `blender -b --factory-startup FILE --python SCRIPT -- ARGS`. Blender as a
    Python module (the `bpy` package, where bpy.app.binary_path is empty): this Python runs
    SCRIPT, which opens FILE itself (the script reads it from `--open FILE` before the `--`)."""
    if bpy.app.binary_path:
        cmd = [bpy.app.binary_path, "-b", "--factory-startup"] + ([blend] if blend else [])
        cmd += ["--python-exit-code", "1", "--python", script]
        if threads:
            cmd[1:1] = ["-t", str(int(threads))]
        return cmd + ["--"] + list(script_args)
    import sys

    opened = ["--open", blend] if blend else []
    return [sys.executable, script] + opened + ["--threads", str(int(threads)), "--"] + list(script_args)


def run_child(cmd, log_path, should_stop, timeout_seconds, poll_seconds=0.05):
    """Runs a child (child_blender_command), its output in log_path; polls should_stop (None: never)
    and kills the child when it says so or after timeout_seconds, raising export.Stopped. Returns
    the child's exit code."""
    import subprocess
    import time

    with open(log_path, "w") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
        start = time.perf_counter()
        while proc.poll() is None:
            if (should_stop is not None and should_stop()) or time.perf_counter() - start > timeout_seconds:
                proc.kill()
                proc.wait()
                from .export import Stopped

                raise Stopped()
            time.sleep(poll_seconds)
    return proc.returncode


def open_from_child_arguments(argv):
    """In a child started by child_blender_command as a Python module: open its file and set its
    thread count (a Blender binary did both from its own command line)."""
    own = argv[:argv.index("--")] if "--" in argv else argv
    if "--threads" not in own:
        return  # started by a Blender binary, which did both
    if "--open" in own:
        bpy.ops.wm.open_mainfile(filepath=own[own.index("--open") + 1])
    threads = int(own[own.index("--threads") + 1])
    for scene in bpy.data.scenes:
        scene.render.threads_mode = "FIXED" if threads else "AUTO"
        if threads:
            scene.render.threads = threads


_FLAT_RECT = [None]  # whether RenderPass.rect takes a flat float array (found on first use)


def set_pass_pixels(render_pass, pixels):
    """Writes (H, W, C) float32 pixels, bottom row first, into a RenderPass.

    Blender 3.4 takes rect as H*W rows of C floats; 5.0 as one flat array of H*W*C. Which one
    this version takes is found on the first write (the size error names the other form)."""
    flat = np.ascontiguousarray(pixels, dtype=np.float32).reshape(-1)
    if _FLAT_RECT[0] is None:
        try:
            render_pass.rect.foreach_set(flat)
            _FLAT_RECT[0] = True
            return
        except TypeError:
            _FLAT_RECT[0] = False
    render_pass.rect.foreach_set(flat if _FLAT_RECT[0] else flat.reshape(-1, pixels.shape[-1]))


def set_file_format(image_settings, file_format):
    """Output > File Format. 5.0 chooses the media type first (single image, multilayer, video):
    'OPEN_EXR_MULTILAYER' is then the one format of the multilayer type."""
    if VERSION >= (5, 0, 0):
        image_settings.media_type = "MULTI_LAYER_IMAGE" if file_format == "OPEN_EXR_MULTILAYER" else "IMAGE"
    image_settings.file_format = file_format


def set_multilayer_exr(image_settings, depth="32", codec="ZIP"):
    """Output format: multilayer OpenEXR with every pass, float, ZIP compressed."""
    set_file_format(image_settings, "OPEN_EXR_MULTILAYER")
    image_settings.color_depth = depth
    image_settings.exr_codec = codec


def set_aov_name(aov_node, name):
    """The AOV an AOV Output node writes to: its `name` in 3.x, `aov_name` from 4.0 on (where
    `name` is only the node's own name)."""
    aov_node.name = name
    if VERSION >= (4, 0, 0):
        aov_node.aov_name = name


def panorama(camera):
    """(panorama type, whether it covers the whole sphere) of a panoramic camera: Cycles'
    settings in camera.cycles before 4.0, the camera's own from 4.0 on."""
    p = camera if VERSION >= (4, 0, 0) else camera.cycles
    full = (abs(p.latitude_min + 0.5 * math.pi) < 1e-4 and abs(p.latitude_max - 0.5 * math.pi) < 1e-4
            and abs(p.longitude_min + math.pi) < 1e-4 and abs(p.longitude_max - math.pi) < 1e-4)
    return p.panorama_type, full


def set_panorama(camera, panorama_type):
    """A panoramic camera's type (in camera.cycles before 4.0)."""
    (camera if VERSION >= (4, 0, 0) else camera.cycles).panorama_type = panorama_type
