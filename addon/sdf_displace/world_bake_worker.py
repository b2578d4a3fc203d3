"""Child-process entry of world_bake.py: renders one World with Cycles to an equirectangular EXR.

    blender -b --factory-startup --python world_bake_worker.py -- LIBRARY WORLD OUT W H SAMPLES
    python world_bake_worker.py --threads N -- LIBRARY WORLD OUT W H SAMPLES   (Blender as the bpy module)

The camera sits at the origin, turned (90, 0, -90) degrees: then its equirectangular image maps
directions as Blender's Environment Texture does, so the parent reads it back as one.
"""
import math
import os
import sys

import bpy


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    library, world_name, out, width, height, samples = args[0], args[1], args[2], int(args[3]), int(args[4]), \
        int(args[5])
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from sdf_displace import compat

    compat.open_from_child_arguments(sys.argv)
    with bpy.data.libraries.load(library, link=False) as (src, dst):
        dst.worlds = [world_name]
    scene = bpy.context.scene
    for ob in list(scene.objects):
        bpy.data.objects.remove(ob)
    scene.world = dst.worlds[0]
    cam = bpy.data.cameras.new("Bake")
    cam.type = "PANO"
    compat.set_panorama(cam, "EQUIRECTANGULAR")
    ob = bpy.data.objects.new("Bake", cam)
    scene.collection.objects.link(ob)
    ob.location = (0.0, 0.0, 0.0)
    ob.rotation_euler = (0.5 * math.pi, 0.0, -0.5 * math.pi)
    scene.camera = ob
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device, c.samples, c.use_denoising, c.use_adaptive_sampling = "CPU", samples, False, False
    c.pixel_filter_type, c.filter_width = "BOX", 1.0
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = width, height, 100
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "Standard"
    settings = scene.render.image_settings
    compat.set_file_format(settings, "OPEN_EXR")
    settings.color_depth, settings.exr_codec = "32", "ZIP"
    scene.render.filepath = out
    scene.render.use_file_extension = False
    bpy.ops.render.render(write_still=True)


main()  # with --python-exit-code 1 (or as a module's script), an exception fails the child
