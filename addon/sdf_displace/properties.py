"""Settings of the SDF Displace engine: scene.sdf_displace and object.sdf_displace."""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

OPERATORS = [
    ("none", "None", "No displacement: the plain triangles, marched"),
    ("sinxyz", "Sine XYZ", "scale * sin(f x) sin(f y) sin(f z), f in radians per unit"),
    ("fbm", "fBm Noise", "Fractal sum of gradient noise octaves"),
    ("cells", "Cells", "Cellular (Worley F1) noise: dimples with creases between cells"),
    ("ridged", "Ridged Noise", "Fractal sum of 2|n| - 1: sharp raised ridges"),
]
ESTIMATORS = [
    ("triangle", "Triangle", "Exact distance to each triangle (iq's udTriangle)"),
    ("sphere", "Sphere", "Each triangle drawn as a sphere around it"),
    ("box", "Box", "Each triangle drawn as a box around it"),
]


class SDFDisplaceSceneSettings(bpy.types.PropertyGroup):
    # Displacement. The defaults give a visible, even relief on a Suzanne-sized (2.7 unit) model.
    op: EnumProperty(name="Operator", items=OPERATORS, default="sinxyz",
                     description="Displacement operator h(p), evaluated at the world-space point")
    scale: FloatProperty(name="Scale", default=0.03, min=0.0, soft_max=0.5, precision=4, step=0.1,
                         unit="LENGTH", description="Amplitude H = sup |h| in world units")
    freq: FloatProperty(name="Frequency", default=15.0, min=1e-4, soft_max=200.0,
                        description="Radians per unit for Sine XYZ (period 2 pi / f), noise cells per unit "
                                    "for the noise operators")
    use_auto_offset: BoolProperty(name="Automatic Offset", default=True,
                                  description="Shell offset r = H, the smallest that leaves no holes")
    offset: FloatProperty(name="Offset", default=0.03, min=0.0, soft_max=0.5, precision=4, step=0.1,
                          unit="LENGTH", description="Shell offset r: the surface lies r - h(p) from the mesh")
    octaves: IntProperty(name="Octaves", default=4, min=1, max=16, description="fBm and ridged octaves")
    lacunarity: FloatProperty(name="Lacunarity", default=2.0, min=1.0, max=4.0,
                              description="Frequency ratio between octaves")
    gain: FloatProperty(name="Gain", default=0.5, min=0.001, max=0.999,
                      description="Amplitude ratio between octaves")
    noise_seed: IntProperty(name="Noise Seed", default=0, min=0, description="Noise lattice seed")
    de: EnumProperty(name="Estimator", items=ESTIMATORS, default="triangle",
                     description="Distance estimator of each primitive")
    mode: EnumProperty(name="Geometry", default="sdf", description="How triangles are traced",
                       items=[("sdf", "Displaced", "March each triangle's displaced field"),
                              ("triangles", "Plain Triangles", "Native triangles, no displacement (reference)")])
    smooth_shading: BoolProperty(name="Smooth Shading", default=True,
                                 description="Interpolate the mesh's vertex normals, tilted by the displacement")
    # Sampling.
    samples: IntProperty(name="Samples", default=16, min=1, soft_max=1024, max=1 << 20,
                         description="Samples per pixel")
    viewport_samples: IntProperty(name="Viewport Samples", default=32, min=1, soft_max=1024, max=1 << 20,
                                  description="Samples per pixel of the Rendered viewport (the image refines "
                                              "up to this many)")
    bounces: IntProperty(name="Bounces", default=4, min=0, max=64, description="Maximum path length")
    seed: IntProperty(name="Seed", default=0, min=0, description="Random seed of the sampler")
    time_limit: FloatProperty(name="Time Limit", default=0.0, min=0.0, unit="TIME_ABSOLUTE", subtype="TIME_ABSOLUTE",
                              description="Stop after this many seconds with the samples finished (0: none)")
    # Film (Film > Transparent is Blender's own scene.render.film_transparent).
    filter_type: EnumProperty(name="Pixel Filter", default="GAUSSIAN", description="Pixel filter: how samples "
                              "spread around each pixel's centre",
                              items=[("BOX", "Box", "Samples uniform over a square of the filter width"),
                                     ("GAUSSIAN", "Gaussian", "Samples from a Gaussian of the filter width")])
    filter_width: FloatProperty(name="Width", default=1.5, min=0.01, max=10.0, subtype="PIXEL",
                                description="Pixel filter width in pixels")
    exposure: FloatProperty(name="Exposure", default=0.0, soft_min=-10.0, soft_max=10.0, min=-32.0, max=32.0,
                            description="Image brightness in stops: radiance times 2^exposure")
    # Where rays are traced (Cycles' Device menu): the CPU devices are always there, the GPU
    # ones only in builds that have them (sdfdisplace.compiled_devices()).
    device: EnumProperty(name="Device", default="embree", description="Device to render with",
                         items=[("embree", "CPU", "Embree on the CPU (the fastest CPU path)"),
                                ("portable", "CPU (Portable BVH)",
                                 "The BVH traversal the GPU backends share, run on the CPU (for testing)"),
                                ("cuda", "GPU (CUDA)", "NVIDIA GPU through CUDA (builds with nvcc only)"),
                                ("metal", "GPU (Metal)", "Apple GPU through Metal (macOS builds only)")])
    # Performance (threads come from Blender's own Render > Performance > Threads setting).
    strategy: EnumProperty(name="Strategy", default="fast", description="Marching strategy",
                           items=[("fast", "Fast", "Clipped, ordered marching"),
                                  ("reference", "Reference", "March the whole box (the seed technique, slow)")])
    # As Cycles' Use Compact BVH: a memory-for-speed trade of the build.
    compact_shell: BoolProperty(name="Compact Shell", default=False,
                                description="One shell piece per face instead of one per side where that "
                                            "renders faster: less memory and a faster build (about half the "
                                            "pieces and BVH of a dense mesh), slower renders where the "
                                            "displacement is tall against the triangles")
    # A build field too: off, the whole shell is built before the first sample.
    lazy_build: BoolProperty(name="Lazy Build", default=True,
                             description="Trace each region of a mesh through its triangles' own fields "
                                         "until building its shell pays (Embree device, meshes from about "
                                         "262k displaced triangles): the first sample at about the wait of "
                                         "plain triangles, less memory. Off: build everything first")
    # Final renders reuse the build of an earlier one with the same geometry and displacement
    # (build_cache.py), holding at most this much.
    build_cache_mb: IntProperty(name="Build Cache", default=1024, min=0, soft_max=16384, subtype="NONE",
                                description="Memory (MB) the final render may keep between renders for "
                                            "built scenes (triangles, shell pieces, BVH), so that another "
                                            "camera, frame, light or material skips the build; 0 keeps none")
    # Materials' true displacement (Material Output > Displacement) that is not a plain Image
    # Texture is baked by Cycles to a square height map of this size per mesh (height_bake.py).
    height_bake_resolution: IntProperty(name="Bake Resolution", default=1024, min=16, max=8192, soft_max=4096,
                                        subtype="PIXEL",
                                        description="Size of the height map Cycles bakes from a procedural "
                                                    "material displacement (cached: an unchanged tree and mesh "
                                                    "are not baked again)")
    # Comparison with Cycles.
    cycles_subdivision: IntProperty(name="Subdivision Levels", default=5, min=0, max=8, soft_max=7,
                                    description="Render levels of the Subdivision Surface modifier that Cycles "
                                                "displaces (memory grows 4x per level)")
    cycles_subdivision_type: EnumProperty(
        name="Subdivision Type", default="SIMPLE",
        items=[("SIMPLE", "Simple", "Keep the base shape (what SDF Displace displaces)"),
               ("CATMULL_CLARK", "Catmull-Clark", "Smooth the base shape first")])
    cycles_adaptive: BoolProperty(name="Adaptive Subdivision", default=False,
                                  description="Cycles' experimental adaptive subdivision instead of fixed levels")
    cycles_dicing_rate: FloatProperty(name="Dicing Rate", default=1.0, min=0.1, max=1000.0,
                                      description="Adaptive subdivision: micropolygon size in pixels")
    cycles_interpolated_normals: BoolProperty(
        name="Interpolated Normals", default=False,
        description="Material displacement: Cycles moves each subdivided vertex along the interpolated base normal "
                    "(a Vector Displacement, SDF Displace's definition) instead of its Displacement node's own "
                    "normal (the face normal inside each Simple-subdivided triangle)")
    cycles_samples: IntProperty(name="Cycles Samples", default=0, min=0,
                                description="Samples for Cycles (0: the same as SDF Displace)")
    compare_dir: StringProperty(name="Output", default="//sdf_compare/", subtype="DIR_PATH",
                                description="Folder for the side-by-side PNG, the images and report.json")


class SDFDisplaceObjectSettings(bpy.types.PropertyGroup):
    displace: BoolProperty(name="Displace", default=True,
                           description="Displace this object; off renders it as plain triangles (a floor, say)")


classes = (SDFDisplaceSceneSettings, SDFDisplaceObjectSettings)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.Scene.sdf_displace = PointerProperty(type=SDFDisplaceSceneSettings)
    bpy.types.Object.sdf_displace = PointerProperty(type=SDFDisplaceObjectSettings)


def unregister():
    del bpy.types.Object.sdf_displace
    del bpy.types.Scene.sdf_displace
    _unregister_classes()


def displacement_kwargs(settings):
    """The sdfdisplace.Displacement arguments of scene.sdf_displace (plain values)."""
    return {
        "op": settings.op,
        "scale": float(settings.scale),
        "freq": float(settings.freq),
        "offset": None if settings.use_auto_offset else float(settings.offset),
        "octaves": int(settings.octaves),
        "lacunarity": float(settings.lacunarity),
        "gain": float(settings.gain),
        "seed": int(settings.noise_seed),
    }
