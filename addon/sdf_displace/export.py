"""The render depsgraph as plain data (numpy arrays and dicts), without the native module.

export_scene(depsgraph) returns a SceneDescription dict that scene_build.py turns into an
sdfdisplace.Scene:

    meshes:      [{name, object, positions (N,3) f32 world, indices (M,3) i32,
                   normals (N,3) | None, uvs (N,2) glTF convention | None,
                   material_ids (M,) i32, materials [material key], displaced, matrix (4,4)}]
                   pass_index, visibility {camera, shadow, holdout},
                   instances [(4,4)] (only on a mesh drawn more than once: positions and normals
                   are then in object space, and each matrix draws one copy)}]
    materials:   {key: {base_color, roughness, metallic, emission, texture | None, pass_index,
                        mr_texture | None, emissive_texture | None, normal_texture | None,
                        normal_scale, alpha, alpha_cutoff | None (None: opaque; else a cutout, the alpha in
                 the texture's 4th channel), displacement (displacement_material.read) | None,
                 height | None}}
                 texture: {name, pixels (H,W,C) top row first: uint8 sRGB-encoded or float32 linear}
                 (base colour; mr: glTF layout, G roughness B metallic, linear; emissive; normal:
                 tangent space, linear; material_textures.py)
                 height: {pixels (H,W) f32 top row first, midlevel, scale (world units), space,
                          material (Blender's name), object, uv_map}: the material's true displacement
                 on one mesh (key "MATERIAL [MESH]" where the map or the scale depends on the mesh)
    surface_displacement: whether any displaced mesh has a height map (the render is then in
                 surface space: materials' displacement, the panel's operator off)
    lights:      [{type POINT|SPOT|SUN|AREA, ... in the renderer's units (helpers/units.py)}]
    environment: export_world.py (colour or equirectangular map; black without a World)
    camera:      export_camera.py (matrix (4,4) no scale, projection, fov_y_deg,
                 tan_half_fov_y, shift_x, shift_y, clip_near, clip_far, ortho_scale, lens)
    width, height, warnings [str]

Blender's frame is kept: Z up, metres, watts; UVs flipped to v = 0 at the top.
"""
import concurrent.futures
import math

import numpy as np

from . import compat, displacement_material, export_camera, export_world, height_bake, material_textures
from .nodes import active_output, color, linked_node
from .helpers import heightmap, meshdata, units

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
DEFAULT_MATERIAL = {"base_color": (0.8, 0.8, 0.8), "roughness": 0.5, "metallic": 0.0,
                    "emission": (0.0, 0.0, 0.0), "texture": None, "mr_texture": None, "emissive_texture": None,
                    "normal_texture": None, "normal_scale": 1.0, "alpha": 1.0, "alpha_cutoff": None,
                    "displacement": None, "height": None}


class Stopped(Exception):
    """should_stop() said stop (Esc) during the export."""


class ExportError(Exception):
    """A scene the engine cannot render (no camera, an orthographic camera, ...)."""


# --- node trees ------------------------------------------------------------------------

def material_values(mat, textures, warnings):
    """A material dict (see the module doc) from the Principled BSDF of `mat`."""
    out = dict(DEFAULT_MATERIAL)
    if mat is None:
        return out
    out["pass_index"] = int(mat.pass_index)
    out["base_color"] = tuple(float(c) for c in mat.diffuse_color[:3])
    out["roughness"] = float(mat.roughness)
    out["metallic"] = float(mat.metallic)
    out["displacement"] = displacement_material.read(mat, warnings)
    tree = compat.node_tree(mat)
    if tree is None:
        return out
    output = active_output(tree, "OUTPUT_MATERIAL")
    node = linked_node(output.inputs["Surface"]) if output else None
    if node is None:
        return out
    if node.type == "BSDF_PRINCIPLED":
        ins = node.inputs
        out["base_color"] = color(ins["Base Color"])
        out["roughness"] = float(ins["Roughness"].default_value)
        out["metallic"] = float(ins["Metallic"].default_value)
        strength = float(ins["Emission Strength"].default_value)
        out["emission"] = tuple(strength * c for c in color(compat.principled_input(node, "emission")))
        tex = material_textures.image_texture(ins["Base Color"])
        if tex is not None:
            image, factor = tex
            out["texture"] = material_textures.shared(textures, image.name, lambda: material_textures.texture_pixels(image))
            out["base_color"] = factor
        elif linked_node(ins["Base Color"]) is not None:
            src = linked_node(ins["Base Color"])
            warnings.append("material '%s': Base Color comes from node '%s' (%s), which SDF Displace does not "
                            "read (Image Texture only): its default value is used"
                            % (mat.name, src.name, src.bl_idname))
        material_textures.read_principled_maps(node, mat, out, textures, warnings)
        material_textures.read_alpha(node, mat, out, textures, warnings)
    elif node.type == "BSDF_DIFFUSE":
        out.update(base_color=color(node.inputs["Color"]), roughness=1.0, metallic=0.0)
    elif node.type == "EMISSION":
        s = float(node.inputs["Strength"].default_value)
        out.update(base_color=(0.0, 0.0, 0.0), emission=tuple(s * c for c in color(node.inputs["Color"])))
    else:
        warnings.append("material '%s': surface shader '%s' (%s) is not a Principled, Diffuse or Emission "
                        "shader: its viewport colour is used" % (mat.name, node.name, node.bl_idname))
    return out


# --- objects ---------------------------------------------------------------------------

def _polled(work, should_stop, poll_seconds=0.02):
    """work() on a helper thread (numpy releases the GIL while it sorts), while this thread asks
    should_stop() every poll_seconds: Esc is answered at once, and the abandoned work ends by
    itself (a second at most for a million triangles)."""
    if should_stop is None:
        return work()
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)
    try:
        future = pool.submit(work)
        while True:
            try:
                return future.result(timeout=poll_seconds)
            except concurrent.futures.TimeoutError:
                if should_stop():
                    raise Stopped() from None
    finally:
        pool.shutdown(wait=False)


def _mesh_arrays(ob, need_uvs, need_normals, should_stop=None):
    """Indexed arrays of an evaluated object's render mesh, in object space (None if empty).
    should_stop() is asked between the reads (each a fraction of a second for a million
    triangles) and while the corners are merged."""
    stop = should_stop or (lambda: False)
    me = ob.to_mesh()
    try:
        if me is None:
            return None
        me.calc_loop_triangles()
        nt = len(me.loop_triangles)
        if nt == 0:
            return None
        nv, nl = len(me.vertices), len(me.loops)
        co = np.empty(nv * 3, dtype=np.float32)
        me.vertices.foreach_get("co", co)
        loop_vertex = np.empty(nl, dtype=np.int32)
        me.loops.foreach_get("vertex_index", loop_vertex)
        if stop():
            raise Stopped()
        tri_loops = np.empty(nt * 3, dtype=np.int32)
        me.loop_triangles.foreach_get("loops", tri_loops)
        material_index = np.empty(nt, dtype=np.int32)
        me.loop_triangles.foreach_get("material_index", material_index)
        loop_uv = loop_normal = None
        if need_uvs and len(me.uv_layers):
            layer = next((l for l in me.uv_layers if l.active_render), me.uv_layers.active)
            loop_uv = np.empty(nl * 2, dtype=np.float32)
            layer.data.foreach_get("uv", loop_uv)
            loop_uv = loop_uv.reshape(-1, 2)
        if need_normals:
            if stop():
                raise Stopped()
            loop_normal = compat.corner_normals(me)
        if stop():
            raise Stopped()
    finally:
        ob.to_mesh_clear()
    arrays = _polled(lambda: meshdata.build_vertices(co, loop_vertex, tri_loops, loop_uv, loop_normal), should_stop)
    arrays["material_index"] = material_index
    return arrays


def light_emission(light, warnings):
    """(colour, strength factor) of a light's node tree, as Cycles multiplies them into the light's
    own colour and power: an Emission node at the Light Output; (1, 1, 1), 1 without nodes."""
    tree = compat.node_tree(light)
    output = active_output(tree, "OUTPUT_LIGHT") if tree is not None else None
    node = linked_node(output.inputs["Surface"]) if output is not None else None
    if node is None:
        return (1.0, 1.0, 1.0), 1.0 if output is None else 0.0
    if node.type != "EMISSION":
        warnings.append("light '%s': node '%s' (%s) at the Light Output is not an Emission shader: ignored"
                        % (light.name, node.name, node.bl_idname))
        return (1.0, 1.0, 1.0), 1.0
    for name in ("Color", "Strength"):
        src = linked_node(node.inputs[name])
        if src is not None:
            warnings.append("light '%s': the Emission %s comes from node '%s' (%s), which SDF Displace does not "
                            "read: its own value is used" % (light.name, name, src.name, src.bl_idname))
    return color(node.inputs["Color"]), float(node.inputs["Strength"].default_value)


def light_values(light, m, warnings):
    """A light dict in the renderer's units from Blender light data and its world matrix."""
    pos = tuple(float(v) for v in m[:3, 3])
    z = m[:3, 2]
    direction = tuple(float(v) for v in -z / max(np.linalg.norm(z), 1e-30))
    node_color, node_strength = light_emission(light, warnings)
    color = tuple(float(c) * n * node_strength for c, n in zip(light.color[:3], node_color))
    if light.type == "POINT":
        return {"type": "POINT", "position": pos, "color": color,
                "intensity": units.point_intensity(light.energy), "radius": float(light.shadow_soft_size)}
    if light.type == "SPOT":
        inner, outer = units.spot_cones(light.spot_size, light.spot_blend)
        return {"type": "SPOT", "position": pos, "direction": direction, "color": color,
                "intensity": units.point_intensity(light.energy), "inner_cone": inner, "outer_cone": outer,
                "radius": float(light.shadow_soft_size)}
    if light.type == "SUN":
        return {"type": "SUN", "direction": direction, "color": color,
                "intensity": units.sun_irradiance(light.energy), "angle": float(min(light.angle, 0.5 * math.pi))}
    if light.type == "AREA":
        hu, hv = units.area_half_extents(light.shape, light.size, light.size_y)
        u = m[:3, 0] * hu
        v = -m[:3, 1] * hv  # cross(u, v) is then local -Z, the side Blender's area lights emit to
        area = 4.0 * float(np.linalg.norm(np.cross(u, v)))
        return {"type": "AREA", "position": pos, "u_axis": tuple(map(float, u)), "v_axis": tuple(map(float, v)),
                "color": color, "intensity": units.area_radiance(light.energy, area, compat.AREA_LIGHT_PI_NORMALIZED),
                "area": area, "spread": float(min(max(light.spread, 1e-4), math.pi))}
    raise ExportError("light '%s': unsupported type %s" % (light.name, light.type))


def _visibility(ob):
    """Ray visibility (Object > Visibility): camera and shadow rays, holdout."""
    return {"camera": bool(ob.visible_camera), "shadow": bool(ob.visible_shadow), "holdout": bool(ob.is_holdout)}


def _base_heights(ob, keys, materials, arrays, resolution, warnings, should_stop):
    """{material key: (H, W) height map} of one mesh's displaced materials: image pixels,
    a constant, or Cycles' bake of the tree on this mesh (height_bake.py)."""
    out, to_bake = {}, []
    for k in dict.fromkeys(keys):
        info = materials[k]["displacement"]
        if info is None:
            continue
        if arrays["uvs"] is None:
            raise ExportError("mesh '%s' (object '%s') has no UV map, which material '%s' needs for its "
                              "displacement: add one (UV > Unwrap) or remove the displacement"
                              % (ob.data.name, ob.name, info["material"]))
        if info["kind"] == "image":
            if "pixels" not in info:
                try:
                    info["pixels"] = displacement_material.height_pixels(info["image"], info["output"], warnings)
                except displacement_material.DisplacementError as e:
                    raise ExportError("material '%s': %s" % (info["material"], e)) from None
            out[k] = info["pixels"]
        elif info["kind"] == "constant":
            out[k] = np.full((1, 1), info["value"], dtype=np.float32)
        else:
            to_bake.append(k)
    if to_bake:
        digest = heightmap.array_digest(arrays["positions"], arrays["indices"], arrays["uvs"], arrays["material_index"])
        mats = [next(sl.material for sl in ob.original.material_slots
                     if sl.material is not None and sl.material.name_full == k) for k in to_bake]
        try:
            baked = height_bake.bake(ob, mats, digest, resolution, should_stop)
        except height_bake.BakeError as e:
            raise ExportError(str(e)) from None
        for k, mat in zip(to_bake, mats):
            out[k] = baked[mat.name]
    return out


def _height_keys(desc, names, m, keys, heights, warnings):
    """The mesh's material keys with its height maps attached: a material whose map or world
    scale is this mesh's own gets a key of its own ("MATERIAL [MESH xS]"). names: the copy's
    object, mesh data and original object names (_copy_names)."""
    new_keys = []
    for k in keys:
        if k not in heights:
            new_keys.append(k)
            continue
        info = desc["materials"][k]["displacement"]
        s, uniform = heightmap.uniform_scale(m) if info["space"] == "OBJECT" else (1.0, True)
        if not uniform:
            warnings.append("object '%s': scaled unevenly, so its object-space displacement (material '%s') is "
                            "scaled by the mean factor %.4g" % (names["object"], info["material"], s))
        own = info["kind"] == "bake" or abs(s - 1.0) > 1e-6
        key = "%s [%s x%.6g]" % (k, names["data"], s) if own else k
        if key not in desc["materials"] or desc["materials"][key]["height"] is None:
            mat = dict(desc["materials"][k])
            mat["height"] = {"pixels": heights[k], "midlevel": info["midlevel"], "scale": info["scale"] * s,
                             "node_scale": info["scale"], "space": info["space"], "material": info["material"],
                             "object": names["original"], "kind": info["kind"]}
            desc["materials"][key] = mat
        new_keys.append(key)
    return new_keys


def export_scene(depsgraph, smooth_shading=True, should_stop=None, share_instances=True):
    """The SceneDescription of an evaluated depsgraph (see the module doc). should_stop() is
    asked between objects; True raises Stopped. share_instances: the same mesh data drawn
    more than once (collection and geometry-nodes instances, linked duplicates) is exported once,
    in object space, with its instances' matrices (False: every copy in world space)."""
    scene = depsgraph.scene
    width, height = units.render_size(scene.render.resolution_x, scene.render.resolution_y,
                                      scene.render.resolution_percentage)
    if scene.camera is None:
        raise ExportError("the scene has no camera")
    warnings = []
    try:
        camera = export_camera.camera_values(scene.camera.evaluated_get(depsgraph), width, height)
        environment = export_world.world_environment(scene.world, should_stop)
    except ValueError as e:
        raise ExportError(str(e)) from None
    desc = {"meshes": [], "materials": {}, "lights": [], "width": width, "height": height, "warnings": warnings,
            "camera": camera, "environment": environment}
    textures, cache, height_cache = {}, {}, {}
    resolution = int(scene.sdf_displace.height_bake_resolution)
    copies = []  # what each drawn copy needs, in depsgraph order
    for inst in depsgraph.object_instances:
        if should_stop is not None and should_stop():
            raise Stopped()
        ob = inst.object
        if ob.type == "LIGHT":
            desc["lights"].append(light_values(ob.data, np.array(inst.matrix_world, dtype=np.float64), warnings))
            continue
        if ob.type not in GEOMETRY_TYPES or not inst.show_self:
            continue
        mats = [slot.material for slot in ob.material_slots]
        keys = []
        for mat in mats or [None]:
            key = mat.name_full if mat is not None else ""
            if key not in desc["materials"]:
                desc["materials"][key] = material_values(mat, textures, warnings)
            keys.append(key)
        original = ob.original
        if not original.sdf_displace.displace:  # Object > SDF Displace > Displace off: plain triangles
            disp_keys = []
        else:
            disp_keys = [k for k in keys if desc["materials"][k]["displacement"] is not None]
        need_uvs = bool(disp_keys) or any(material_textures.has_textures(desc["materials"][k]) for k in keys)
        data_key = (ob.type, ob.data.as_pointer() if ob.data else ob.as_pointer(), tuple(keys), need_uvs)
        if data_key not in cache:
            cache[data_key] = _mesh_arrays(ob, need_uvs, smooth_shading, should_stop)
        arrays = cache[data_key]
        if arrays is None:
            continue
        m = np.array(inst.matrix_world, dtype=np.float64)
        if not abs(np.linalg.det(m[:3, :3])) > 1e-30:  # scaled to nothing: invisible
            continue
        if disp_keys and data_key not in height_cache:
            height_cache[data_key] = _base_heights(ob, disp_keys, desc["materials"], arrays, resolution,
                                                   warnings, should_stop)
        visibility = _visibility(original)
        # Copies that may share one build: the same data, materials and object settings, and
        # displacement (if any) in object space, which the instance's transform then carries.
        shareable = share_instances and all(desc["materials"][k]["displacement"]["space"] == "OBJECT"
                                            for k in disp_keys)
        group = (data_key, bool(original.sdf_displace.displace), int(original.pass_index),
                 tuple(sorted(visibility.items()))) if shareable else None
        # Values only: an instance's object is a temporary of the iteration, gone after it.
        copies.append({"names": _copy_names(ob), "displace": bool(original.sdf_displace.displace),
                       "pass_index": int(original.pass_index), "matrix": m, "keys": keys, "disp_keys": disp_keys,
                       "arrays": arrays, "data_key": data_key, "is_instance": bool(inst.is_instance),
                       "visibility": visibility, "group": group})
    counts = {}
    for c in copies:
        if c["group"] is not None:
            counts[c["group"]] = counts.get(c["group"], 0) + 1
    shared = {}  # group -> its mesh entry
    for c in copies:
        group = c["group"]
        if group is not None and counts[group] >= 2:
            if group in shared:
                shared[group]["instances"].append(c["matrix"])
                continue
            entry = _mesh_entry(desc, c, np.eye(4), height_cache, warnings)
            entry["instances"] = [c["matrix"]]
            entry["is_instance"] = True
            shared[group] = entry
        else:
            entry = _mesh_entry(desc, c, c["matrix"], height_cache, warnings)
        desc["meshes"].append(entry)
    desc["surface_displacement"] = any(mesh["has_height"] for mesh in desc["meshes"])
    if desc["surface_displacement"]:  # only the meshes with a map displace: the others stay plain triangles
        for mesh in desc["meshes"]:
            mesh["displaced"] = mesh["displaced"] and mesh["has_height"]
    return desc


def _copy_names(ob):
    return {"object": ob.name, "data": ob.data.name if ob.data is not None else ob.name,
            "original": ob.original.name}


def _mesh_entry(desc, c, m, height_cache, warnings):
    """One exported mesh: the copy's arrays moved by m (world space; the identity for a mesh
    shared by instances, whose height keys are then in object units)."""
    names, arrays = c["names"], c["arrays"]
    if c["disp_keys"]:
        keys_here = _height_keys(desc, names, m, c["keys"], height_cache[c["data_key"]], warnings)
    else:
        keys_here = c["keys"]
    normals = arrays["normals"]
    identity = np.array_equal(m, np.eye(4))
    return {
        "name": names["object"], "object": names["original"], "is_instance": c["is_instance"], "matrix": m,
        "positions": arrays["positions"] if identity else meshdata.transform_points(m, arrays["positions"]),
        "normals": normals if identity or normals is None else meshdata.transform_normals(m, normals),
        "uvs": arrays["uvs"], "indices": arrays["indices"],
        "material_ids": np.clip(arrays["material_index"], 0, len(c["keys"]) - 1).astype(np.int32),
        "materials": keys_here, "displaced": c["displace"], "has_height": bool(c["disp_keys"]),
        "pass_index": c["pass_index"], "visibility": c["visibility"],
    }


def triangle_count(desc):
    """Triangles drawn: a shared mesh's once per instance."""
    return sum(len(m["indices"]) * len(m.get("instances") or [None]) for m in desc["meshes"])
