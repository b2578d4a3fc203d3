"""What a viewport edit needs: the depsgraph's updates -> NONE, RESTART, SHADING or REBUILD.

- REBUILD (export and build the scene again): geometry or transform of a mesh-like object,
  its mesh data, objects shown or hidden, their Displace toggle or material slots, any edit of
  a material with true displacement (its height map and the shell bounds change), and
  the displacement and primitive settings (scene.sdf_displace: displacement_kwargs(), mode,
  estimator, strategy, device, smooth shading; smooth shading changes the exported normals).
- SHADING (export again; the module's Renderer keeps its triangles and takes the new
  materials, lights and world through update_shading): materials and their node trees,
  images, lights (object or data), the world.
- RESTART (same scene, render again): sampling settings, film transparency, the camera
  object or data (the view itself comes from the region in view_draw).
- NONE: selection and everything else.

Scene-level settings are compared with a snapshot taken at the previous update, because a
Python property edited from the UI only reports "the Scene changed" (and one set from a
script reports nothing until something tags the Scene): settings_key() is cheap enough for
view_draw to check it on every redraw too.
"""
import bpy

from . import displacement_material, export, properties

NONE, RESTART, SHADING, REBUILD = range(4)
NAMES = ("NONE", "RESTART", "SHADING", "REBUILD")

_GEOMETRY_DATA = (bpy.types.Mesh, bpy.types.Curve, bpy.types.MetaBall)
_SHADING_DATA = (bpy.types.Material, bpy.types.NodeTree, bpy.types.Image, bpy.types.Texture, bpy.types.Light,
                 bpy.types.World)


def settings_key(scene):
    """(rebuild part, restart part, shading part) of the scene's settings: plain values."""
    s = scene.sdf_displace
    kwargs = properties.displacement_kwargs(s)
    build = (tuple(sorted(kwargs.items())), s.mode, s.de, s.strategy, s.device, bool(s.smooth_shading),
             bool(s.compact_shell), bool(s.lazy_build), int(s.height_bake_resolution))
    render = (int(getattr(s, "viewport_samples", s.samples)), int(s.bounces), int(s.seed),
              bool(scene.render.film_transparent), scene.render.threads_mode, int(scene.render.threads),
              getattr(scene.render, "preview_pixel_size", "AUTO"))
    shading = scene.world.name_full if scene.world is not None else None
    return build, render, shading


def objects_key(depsgraph):
    """The mesh-like objects the viewport shows, with what their export depends on besides
    their data: the Displace toggle and the materials in their slots."""
    out = []
    for ob in depsgraph.objects:
        if ob.type in export.GEOMETRY_TYPES:
            mats = tuple((slot.material.name_full, displacement_material.signature(slot.material.original))
                         if slot.material is not None else "" for slot in ob.material_slots)
            out.append((ob.original.name_full, bool(ob.original.sdf_displace.displace), mats))
    return frozenset(out)


def snapshot(depsgraph):
    return {"settings": settings_key(depsgraph.scene), "objects": objects_key(depsgraph)}


def compare_settings(before, after):
    """(action, reasons) from two settings_key() values."""
    if before[0] != after[0]:
        return REBUILD, ["displacement or primitive settings"]
    if before[2] != after[2]:
        return SHADING, ["world"]
    if before[1] != after[1]:
        return RESTART, ["sampling or film settings"]
    return NONE, []


def classify_update(update):
    """(action, reason) for one DepsgraphUpdate."""
    id_ = update.id
    name = "%s '%s'" % (type(id_).__name__, id_.name)
    if isinstance(id_, bpy.types.Object):
        # Only geometry or transform counts: selection, material slots (objects_key sees those)
        # and, in 5.x, a Scene tag report the objects with shading alone.
        if not (update.is_updated_geometry or update.is_updated_transform):
            return NONE, name
        name += " geometry" if update.is_updated_geometry else " transform"
        if id_.type in export.GEOMETRY_TYPES:
            return REBUILD, name
        if id_.type == "LIGHT":
            return SHADING, name
        if id_.type == "CAMERA":
            return RESTART, name
        return NONE, name  # empties and the like: the objects they move report their own updates
    if isinstance(id_, _GEOMETRY_DATA):  # 5.x also reports the mesh of an object whose material changed
        return (REBUILD, name + " geometry") if update.is_updated_geometry else (NONE, name)
    if isinstance(id_, _SHADING_DATA):
        return SHADING, name
    if isinstance(id_, bpy.types.Camera):
        return RESTART, name
    return NONE, name  # the Scene and collections: compared through the snapshot


def classify(depsgraph, before):
    """(action, reasons, snapshot after) for the updates of `depsgraph` since `before`."""
    action, reasons = NONE, []
    for update in depsgraph.updates:
        a, why = classify_update(update)
        if a > NONE:
            reasons.append(why)
        action = max(action, a)
    after = snapshot(depsgraph)
    a, why = compare_settings(before["settings"], after["settings"])
    action = max(action, a)
    reasons += why
    if after["objects"] != before["objects"]:
        action = REBUILD
        reasons.append("objects shown or hidden, their Displace toggle, material slots or material displacement")
    return action, reasons, after
