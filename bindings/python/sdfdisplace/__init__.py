"""sdfdisplace: ray traced triangle meshes with procedural displacement added at trace time.

Everything lives in the native extension ``sdfdisplace._native``; this package re-exports it.
See ``help(sdfdisplace.render)``, ``help(sdfdisplace.Scene)`` and the other classes.
``sdfdisplace.Renderer`` builds a scene once and renders it many times (another camera, region,
sample count or updated shading) without rebuilding; ``render()`` is one Renderer used once.
"""
from . import _native
from ._native import (
    AreaLight,
    Camera,
    Cancelled,
    Displacement,
    Image,
    Light,
    Material,
    PointLight,
    Renderer,
    RenderSettings,
    Scene,
    SpotLight,
    SunLight,
    Tracer,
    compiled_devices,
    intersect,
    render,
)

__version__ = _native.__version__
__doc__ = _native.__doc__

__all__ = [
    "AreaLight",
    "Camera",
    "Cancelled",
    "Displacement",
    "Image",
    "Light",
    "Material",
    "PointLight",
    "Renderer",
    "RenderSettings",
    "Scene",
    "SpotLight",
    "SunLight",
    "Tracer",
    "compiled_devices",
    "intersect",
    "render",
]

# Present the public names as members of this package (reprs, help, pickling paths).
for _name in __all__:
    try:
        globals()[_name].__module__ = __name__
    except (AttributeError, TypeError):
        pass
del _name
