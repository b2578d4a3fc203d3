"""The SDF Displace render engine: the only file that imports the native module.

render(depsgraph): the final render of one view layer (final_render.py); view_update and
view_draw: the viewport's Rendered shading (viewport.py). Every failure goes to
self.report({'ERROR'}, ...), and the render result is always ended.
"""
import importlib
import sys
import traceback

import bpy
import numpy as np

from . import compat, export, final_render, passes, scene_build
from .helpers import locate
from .viewport import ViewportMixin

_native = None
# The last finished render: arrays top row first, for the Cycles comparison (comparison.py).
LAST_RENDER = None
# Tests only: a callable returning True to cancel, as Esc does.
test_break_hook = None


def native():
    """The sdfdisplace module, found as helpers/locate.py documents (ImportError if missing,
    or if this Blender's numpy is one the module cannot exchange arrays with)."""
    global _native
    if _native is not None:
        return _native
    problem = locate.numpy_problem(np.__version__)
    if problem:
        raise ImportError(problem)
    try:
        _native = importlib.import_module(locate.MODULE)
        return _native
    except ImportError:
        pass
    for d in locate.candidate_dirs():
        sys.path.insert(0, d)
        sys.modules.pop(locate.MODULE, None)
        try:
            _native = importlib.import_module(locate.MODULE)
            return _native
        except ImportError:
            sys.path.remove(d)
    raise ImportError(locate.describe_search())


# The scene, settings and messages are scene_build.py's, shared with the viewport.
build_scene = scene_build.build_scene
explain = scene_build.explain


class SDFDisplaceRenderEngine(ViewportMixin, bpy.types.RenderEngine):  # view_update/view_draw: viewport.py
    bl_idname = "SDF_DISPLACE"
    bl_label = "SDF Displace"
    bl_use_preview = False
    bl_use_shading_nodes_custom = False  # Blender's own shader nodes (Principled BSDF, Image Texture)
    bl_use_eevee_viewport = True  # Material Preview in the viewport stays EEVEE
    bl_use_postprocess = True

    def update_render_passes(self, scene=None, renderlayer=None):
        passes.register_passes(self, scene, renderlayer)

    def render(self, depsgraph):
        global LAST_RENDER
        LAST_RENDER = None
        job = final_render.FinalRender(self, depsgraph, self._should_stop)
        try:
            LAST_RENDER = job.run(native())
        except export.Stopped:
            self.update_stats("", "SDF Displace | Cancelled")
        except Exception as e:  # the message reaches the user (status bar) and scripts (RuntimeError)
            traceback.print_exc()
            self.report({"ERROR"}, "SDF Displace: %s" % scene_build.explain(e))

    def _should_stop(self):
        return (test_break_hook is not None and test_break_hook()) or self.test_break()


# Blender's panels that stay visible with this engine: those made for every engine
# ('BLENDER_RENDER' compatible: output, light, camera, world colour) plus EEVEE's
# material and world surface panels, which show the node inputs the engine reads.
_EXCLUDE_PANELS = {"VIEWLAYER_PT_filter", "VIEWLAYER_PT_layer_passes", "RENDER_PT_freestyle"}


def _compatible_panels():
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, "COMPAT_ENGINES", None)
        if engines is None or panel.__name__ in _EXCLUDE_PANELS:
            continue
        if "BLENDER_RENDER" in engines or panel.__name__ in compat.EXTRA_PANELS:
            yield panel


def register():
    bpy.utils.register_class(SDFDisplaceRenderEngine)
    for panel in _compatible_panels():
        panel.COMPAT_ENGINES.add(SDFDisplaceRenderEngine.bl_idname)


def unregister():
    from . import build_cache

    build_cache.CACHE.clear()  # the add-on's memory goes with it
    for panel in _compatible_panels():
        panel.COMPAT_ENGINES.discard(SDFDisplaceRenderEngine.bl_idname)
    bpy.utils.unregister_class(SDFDisplaceRenderEngine)
