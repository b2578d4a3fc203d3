"""SDF Displace for Blender: a render engine that ray traces meshes with procedural
displacement added at trace time, and a side-by-side comparison with Cycles' true
displacement. See README.md ("Blender add-on").

The package imports nothing from Blender at module level, so its helpers/ can be
tested with plain pytest; register() brings in the bpy parts.
"""
bl_info = {
    "name": "SDF Displace",
    "author": "SDF Displace developers",
    "version": (0, 2, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Render > Render Engine > SDF Displace",
    "description": "Ray traced triangle meshes with procedural displacement added at trace time",
    "category": "Render",
}

_modules = ()


def register():
    global _modules
    from . import engine, operators, passes, properties, ui

    _modules = (properties, passes, engine, operators, ui)
    for m in _modules:
        m.register()


def unregister():
    for m in reversed(_modules):
        m.unregister()
