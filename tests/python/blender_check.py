"""Run inside Blender (see test_blender.py): exports the factory-startup cube and camera to
numpy, renders them with sdfdisplace and checks the pixels. Blender is Z-up: the camera comes
from its camera-to-world matrix. Raises (so Blender exits 1) on any failure."""
import bpy
import numpy as np

import sdfdisplace as sd

depsgraph = bpy.context.evaluated_depsgraph_get()
cube = bpy.data.objects["Cube"].evaluated_get(depsgraph)
mesh = cube.to_mesh()
try:
    mesh.calc_loop_triangles()
    positions = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", positions)
    indices = np.empty(len(mesh.loop_triangles) * 3, np.int32)
    mesh.loop_triangles.foreach_get("vertices", indices)
finally:
    cube.to_mesh_clear()

scene = sd.Scene()
scene.add_mesh(positions.reshape(-1, 3), indices.reshape(-1, 3), transform=np.array(cube.matrix_world),
               material=sd.Material(base_color=(0.8, 0.2, 0.1)))
camera = bpy.data.objects["Camera"]
fov_y = np.degrees(camera.data.angle_y)
scene.set_camera(sd.Camera.from_matrix(np.array(camera.matrix_world), fov_y_deg=fov_y))
scene.add_light(sd.SunLight(direction=(-0.3, 0.4, -1.0), intensity=3.0))

image = sd.render(scene, sd.RenderSettings(width=48, height=27, spp=1), sd.Displacement(scale=0.05, freq=10))
hit = image.prim_id >= 0
assert 0.05 < hit.mean() < 0.9, f"the cube covers {hit.mean():.2f} of the image"
assert np.isfinite(image.color).all() and image.color[hit][:, 0].mean() > image.color[hit][:, 2].mean()
print(f"sdfdisplace {sd.__version__} in Blender {bpy.app.version_string}: cube covers {hit.mean():.2f}, "
      f"{image.stats['rays']} rays")
