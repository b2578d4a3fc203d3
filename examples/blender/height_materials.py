"""compare.py's surface-space set-up: every mesh of the loaded scene gets a true displacement in
its materials (Cycles' Displacement node, method Displacement), from an image or a procedural
tree, with the Scale chosen for a displacement amplitude given as a fraction of the scene's
bounding-box diagonal (amplitude = max |(height - midlevel) * scale| in world units).

    image:      Image Texture (Non-Color, bilinear, repeat, the render UV map) -> Height
    procedural: 0.5 + 0.5 sin(f x) sin(f y) sin(f z) of the Object coordinates, in Math nodes,
                with f = 2 pi waves / (object-space diagonal): SDF Displace bakes it (height_bake.py)

Meshes without a UV map get one from Smart UV Project (both renderers read the same one).
"""
import math

import bpy
import numpy as np
from sdf_displace import cycles_setup

GEOMETRY = {"MESH"}


def meshes(scene):
    return [ob for ob in scene.objects if ob.type in GEOMETRY and not ob.hide_render]


def ensure_uvs(objects):
    """A UV map for meshes that have none (Smart UV Project); returns the names it unwrapped."""
    done = []
    for ob in objects:
        if ob.data.uv_layers:
            continue
        for other in bpy.context.view_layer.objects:
            other.select_set(False)
        bpy.context.view_layer.objects.active = ob
        ob.select_set(True)
        bpy.ops.object.mode_set(mode="EDIT")
        bpy.ops.mesh.select_all(action="SELECT")
        bpy.ops.uv.smart_project(island_margin=0.02)
        bpy.ops.object.mode_set(mode="OBJECT")
        done.append(ob.name)
    return done


def _materials(ob):
    if not ob.material_slots or not any(s.material for s in ob.material_slots):
        mat = bpy.data.materials.new("%s Displaced" % ob.name)
        mat.use_nodes = True
        if not ob.material_slots:
            ob.data.materials.append(mat)
        for slot in ob.material_slots:
            slot.material = mat
    return {s.material.name: s.material for s in ob.material_slots if s.material is not None}


def _object_diagonal(objects):
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for ob in objects:
        co = np.empty(len(ob.data.vertices) * 3, np.float32)
        ob.data.vertices.foreach_get("co", co)
        co = co.reshape(-1, 3)
        lo, hi = np.minimum(lo, co.min(axis=0)), np.maximum(hi, co.max(axis=0))
    return float(np.linalg.norm(hi - lo))


def _output(tree):
    return next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL" and n.is_active_output)


def _procedural_height(tree, freq):
    coord = tree.nodes.new("ShaderNodeTexCoord")
    sep = tree.nodes.new("ShaderNodeSeparateXYZ")
    tree.links.new(coord.outputs["Object"], sep.inputs[0])

    def math_node(op, a, b):
        return cycles_setup.math_node(tree, op, a, b)

    sines = [math_node("SINE", math_node("MULTIPLY", sep.outputs[c], float(freq)), 0.0) for c in "XYZ"]
    prod = math_node("MULTIPLY", math_node("MULTIPLY", sines[0], sines[1]), sines[2])
    return math_node("ADD", math_node("MULTIPLY", prod, 0.5), 0.5)


def add_displacement(scene, world_diagonal, amplitude, midlevel=0.5, image_path=None, waves=None):
    """Displacement on every mesh material (see the module doc); returns what it set, for the report."""
    objects = meshes(scene)
    unwrapped = ensure_uvs(objects)
    image = None
    if image_path:
        image = bpy.data.images.load(image_path, check_existing=True)
        image.colorspace_settings.name = "Non-Color"
        w, h = image.size
        px = np.empty(w * h * image.channels, np.float32)
        image.pixels.foreach_get(px)
        spread = float(np.max(np.abs(px.reshape(h, w, -1)[..., 0] - midlevel)))
    else:
        spread = 0.5  # |0.5 sin sin sin| <= 0.5
    freq = None
    if waves is not None:
        freq = 2.0 * math.pi * waves / _object_diagonal(objects)
    out = {"amplitude_fraction": amplitude, "amplitude_world": amplitude * world_diagonal, "midlevel": midlevel,
           "unwrapped": unwrapped, "materials": {}, "source": image_path or "procedural sin(f x) sin(f y) sin(f z)",
           "freq_per_object_unit": freq}
    done = set()
    for ob in objects:
        s = float(abs(np.linalg.det(np.array(ob.matrix_world)[:3, :3])) ** (1.0 / 3.0))
        for name, mat in _materials(ob).items():
            if name in done:
                continue
            done.add(name)
            tree = mat.node_tree
            disp = tree.nodes.new("ShaderNodeDisplacement")
            disp.space = "OBJECT"
            disp.inputs["Midlevel"].default_value = midlevel
            scale = amplitude * world_diagonal / max(spread, 1e-9) / s  # object space: Cycles applies s
            disp.inputs["Scale"].default_value = scale
            if image is not None:
                tex = tree.nodes.new("ShaderNodeTexImage")
                tex.image, tex.interpolation, tex.extension = image, "Linear", "REPEAT"
                tree.links.new(tex.outputs["Color"], disp.inputs["Height"])
            else:
                tree.links.new(_procedural_height(tree, freq), disp.inputs["Height"])
            tree.links.new(disp.outputs["Displacement"], _output(tree).inputs["Displacement"])
            if bpy.app.version >= (4, 1, 0):
                mat.displacement_method = "DISPLACEMENT"
            else:
                mat.cycles.displacement_method = "DISPLACEMENT"
            out["materials"][name] = {"scale": scale, "object_scale": s}
    return out
