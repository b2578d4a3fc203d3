"""Child-process entry of height_bake.py: bakes materials' displacement heights with Cycles.

    blender -b --factory-startup --python height_bake_worker.py -- LIBRARY OBJECT OUTDIR RES MARGIN UV MAT...
    python height_bake_worker.py --threads 0 -- LIBRARY ...   (Blender as the bpy module)

Writes OUTDIR/<i>.npy: the (RES, RES) float32 height of the i-th MAT, bottom row first (as
Blender stores images). Every other material of the object gets a throwaway image, as Cycles'
bake needs an active Image Texture in each.
"""
import os
import sys

import bpy
import numpy as np


def _height_emission(mat, image, compat, nodes):
    """Surface <- Emission(Color = float(Height)); the displacement itself off (a bake on a
    displaced surface would read the heights at displaced points)."""
    tree = compat.node_tree(mat)
    out = nodes.active_output(tree, "OUTPUT_MATERIAL")
    disp = nodes.linked_node(out.inputs["Displacement"])
    height = disp.inputs["Height"]
    src = nodes.linked_socket(height)
    emit = tree.nodes.new("ShaderNodeEmission")
    emit.inputs["Strength"].default_value = 1.0
    # A Math node's float input converts a colour to a float exactly as the Height socket does.
    to_float = tree.nodes.new("ShaderNodeMath")
    to_float.operation = "ADD"
    to_float.use_clamp = False
    to_float.inputs[1].default_value = 0.0
    if src is not None:
        tree.links.new(src, to_float.inputs[0])
    else:
        to_float.inputs[0].default_value = float(height.default_value)
    tree.links.new(to_float.outputs[0], emit.inputs["Color"])
    for socket in (out.inputs["Surface"], out.inputs["Displacement"]):
        for link in list(socket.links):
            tree.links.remove(link)
    tree.links.new(emit.outputs["Emission"], out.inputs["Surface"])
    compat.set_displacement_method(mat, "BUMP")
    _active_image(tree, image)


def _active_image(tree, image):
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = image
    for n in tree.nodes:
        n.select = False
    tex.select = True
    tree.nodes.active = tex


def _bake_uvs(mesh, uv_name):
    """The UV map the bake writes through: the render map with each face moved by whole tiles
    into [0, 1]^2 (Cycles' bake clips UVs outside it, the renderer repeats the map), made the
    active map while the render map, which the nodes read, stays the render map."""
    source = mesh.uv_layers.get(uv_name) or next((l for l in mesh.uv_layers if l.active_render), None)
    if source is None:
        return
    name = source.name
    uv = np.empty(len(mesh.loops) * 2, dtype=np.float32)
    source.data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2)
    start = np.empty(len(mesh.polygons), dtype=np.int64)
    count = np.empty(len(mesh.polygons), dtype=np.int64)
    mesh.polygons.foreach_get("loop_start", start)
    mesh.polygons.foreach_get("loop_total", count)
    face = np.repeat(np.arange(len(mesh.polygons)), count)
    first = np.repeat(np.cumsum(count) - count, count)
    loops = np.repeat(start, count) + (np.arange(int(count.sum())) - first)  # each face's loops
    centre = np.zeros((len(mesh.polygons), 2), np.float64)
    np.add.at(centre, face, uv[loops])
    shift = np.floor(centre / np.maximum(count, 1)[:, None])
    moved = uv.astype(np.float64)
    moved[loops] -= shift[face]
    mesh.uv_layers.new(name="SDF bake UV")  # invalidates references to the other layers
    bake = mesh.uv_layers["SDF bake UV"]
    bake.data.foreach_set("uv", moved.astype(np.float32).ravel())
    mesh.uv_layers.active = bake
    mesh.uv_layers[name].active_render = True
    mesh.update()  # the bake reads the evaluated mesh


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    library, ob_name, out_dir, res, margin, uv_name = args[0], args[1], args[2], int(args[3]), int(args[4]), args[5]
    names = args[6:]
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from sdf_displace import compat, nodes

    compat.open_from_child_arguments(sys.argv)
    scene = bpy.context.scene
    for ob in list(scene.objects):
        bpy.data.objects.remove(ob)
    with bpy.data.libraries.load(library, link=False) as (src, dst):
        dst.objects = [ob_name]
    ob = dst.objects[0]
    scene.collection.objects.link(ob)
    ob.hide_render = ob.hide_viewport = False
    _bake_uvs(ob.data, uv_name)
    images, spare = {}, bpy.data.images.new("SDF spare", 4, 4)
    for slot in ob.material_slots:
        mat = slot.material
        if mat is None:
            slot.material = mat = bpy.data.materials.new("SDF empty slot")
        if mat.name in images:
            continue
        tree = compat.node_tree(mat, create=True)
        if mat.name in names:
            img = bpy.data.images.new("SDF height %s" % mat.name, res, res, alpha=False, float_buffer=True)
            img.colorspace_settings.name = "Non-Color"
            _height_emission(mat, img, compat, nodes)
            images[mat.name] = img
        else:
            _active_image(tree, spare)
            images[mat.name] = None
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device, c.samples, c.use_denoising, c.use_adaptive_sampling = "CPU", 1, False, False
    bpy.ops.object.bake(type="EMIT", margin=margin, use_clear=True, target="IMAGE_TEXTURES")
    for i, name in enumerate(names):
        img = images.get(name)
        if img is None:
            raise SystemExit("height_bake_worker: object '%s' has no material '%s'" % (ob_name, name))
        px = np.empty(res * res * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
        np.save(os.path.join(out_dir, "%d.npy" % i), px.reshape(res, res, 4)[..., 0].copy())


main()  # with --python-exit-code 1 (or as a module's script), an exception fails the child
