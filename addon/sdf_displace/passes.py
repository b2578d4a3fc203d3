"""Render passes: which ones a view layer asks for, and their pixels from a native Image.

The names, channel letters and kinds are Cycles' (so the compositor, Denoise node and file
outputs treat them alike). Every pass is computed by the renderer's kernel; here the arrays are
only flipped to Blender's bottom-row-first order and, for Depth, turned from ray distance into
Blender's planar Z.
"""
import bpy
import numpy as np

from . import compat
from .helpers import units


class Pass:
    def __init__(self, name, channels, chan_id, kind, enabled, pixels):
        self.name, self.channels, self.chan_id, self.kind = name, channels, chan_id, kind
        self.enabled = enabled  # view_layer -> bool
        self.pixels = pixels    # (image, frame) -> (H, W, channels) float32, row 0 at the top


def _index(array):
    return np.asarray(array, dtype=np.float32)[..., None]


def _denoising(view_layer):
    return view_layer.sdf_displace.use_denoising_passes


PASSES = (
    Pass("Depth", 1, "Z", "VALUE", lambda vl: vl.use_pass_z,
         lambda img, frame: units.planar_depth(img.depth, frame.pixel_cosines())[..., None]),
    Pass("Mist", 1, "Z", "VALUE", lambda vl: vl.use_pass_mist, lambda img, frame: img.mist[..., None]),
    Pass("Position", 3, "XYZ", "VECTOR", lambda vl: vl.use_pass_position, lambda img, frame: img.position),
    Pass("Normal", 3, "XYZ", "VECTOR", lambda vl: vl.use_pass_normal, lambda img, frame: img.normal),
    Pass("IndexOB", 1, "X", "VALUE", lambda vl: vl.use_pass_object_index,
         lambda img, frame: _index(img.object_index)),
    Pass("IndexMA", 1, "X", "VALUE", lambda vl: vl.use_pass_material_index,
         lambda img, frame: _index(img.material_index)),
    Pass("Emit", 3, "RGB", "COLOR", lambda vl: vl.use_pass_emit, lambda img, frame: img.emission),
    Pass("Denoising Normal", 3, "XYZ", "VECTOR", _denoising, lambda img, frame: img.shading_normal),
    Pass("Denoising Albedo", 3, "RGB", "COLOR", _denoising, lambda img, frame: img.albedo),
)


def register_passes(engine, scene, view_layer):
    """RenderEngine.update_render_passes: Combined and the passes the view layer enables."""
    engine.register_pass(scene, view_layer, "Combined", 4, "RGBA", "COLOR")
    for p in PASSES:
        if p.enabled(view_layer):
            engine.register_pass(scene, view_layer, p.name, p.channels, p.chan_id, p.kind)


def write_passes(result_layer, combined, image, frame):
    """Writes Combined (H, W, 4) and every other pass the result layer has."""
    compat.set_pass_pixels(result_layer.passes["Combined"], combined[::-1])
    for p in PASSES:
        render_pass = result_layer.passes.get(p.name)
        if render_pass is not None:
            compat.set_pass_pixels(render_pass, np.asarray(p.pixels(image, frame), dtype=np.float32)[::-1])


class SDFDisplaceViewLayerSettings(bpy.types.PropertyGroup):
    use_denoising_passes: bpy.props.BoolProperty(
        name="Denoising Data", default=False,
        description="Denoising Albedo and Denoising Normal passes, for the compositor's Denoise node")


def register():
    bpy.utils.register_class(SDFDisplaceViewLayerSettings)
    bpy.types.ViewLayer.sdf_displace = bpy.props.PointerProperty(type=SDFDisplaceViewLayerSettings)


def unregister():
    del bpy.types.ViewLayer.sdf_displace
    bpy.utils.unregister_class(SDFDisplaceViewLayerSettings)
