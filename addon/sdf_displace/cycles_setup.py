"""The Cycles side of the comparison, built on a temporary copy of the scene (never
the user's file): true displacement of the same operator and the same render
settings. Runs in the child Blender of cycles_worker.py.
"""
import bpy

from . import compat
from .helpers import nodespec

_NODE_TYPES = {"GEOMETRY": "ShaderNodeNewGeometry", "SEPXYZ": "ShaderNodeSeparateXYZ", "MATH": "ShaderNodeMath",
               "VECTOR_MATH": "ShaderNodeVectorMath", "NOISE": "ShaderNodeTexNoise",
               "VORONOI": "ShaderNodeTexVoronoi"}


def _active_output(tree):
    outs = [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL" and n.target in ("ALL", "CYCLES")]
    active = [n for n in outs if n.is_active_output]
    if active or outs:
        return (active or outs)[0]
    return tree.nodes.new("ShaderNodeOutputMaterial")


def build_graph(tree, graph, x0=-1600.0, y0=-600.0):
    """Instantiates a helpers/nodespec graph in `tree`; returns the socket of its output."""
    nodes = {}
    for i, spec in enumerate(graph["nodes"]):
        node = tree.nodes.new(_NODE_TYPES[spec["type"]])
        node.name = node.label = "SDF " + spec["name"]
        node.location = (x0 + 160.0 * (i % 10), y0 - 180.0 * (i // 10))
        if "op" in spec:
            node.operation = spec["op"]
        if spec["type"] == "MATH":
            node.use_clamp = False
        for prop, value in spec.get("props", {}).items():
            setattr(node, prop, value)
        nodes[spec["name"]] = node
    for spec in graph["nodes"]:
        node = nodes[spec["name"]]
        for socket, value in spec["inputs"].items():
            target = node.inputs[socket]
            if isinstance(value, tuple) and len(value) == 2 and isinstance(value[0], str):
                tree.links.new(nodes[value[0]].outputs[value[1]], target)
            elif target.type == "VECTOR":
                target.default_value = tuple(float(v) for v in value)
            else:
                target.default_value = float(value)
    name, socket = graph["output"]
    return nodes[name].outputs[socket]


def add_true_displacement(material, graph):
    """Material output Displacement <- Displacement(height = graph, midlevel 0, scale 1, World)."""
    tree = compat.node_tree(material, create=True)
    out = _active_output(tree)
    disp = tree.nodes.new("ShaderNodeDisplacement")
    disp.name = disp.label = "SDF Displacement"
    disp.space = "WORLD"
    disp.location = (out.location[0] - 200.0, out.location[1] - 300.0)
    disp.inputs["Midlevel"].default_value = 0.0
    disp.inputs["Scale"].default_value = 1.0
    tree.links.new(build_graph(tree, graph), disp.inputs["Height"])
    target = out.inputs["Displacement"]
    for link in list(target.links):
        tree.links.remove(link)
    tree.links.new(disp.outputs["Displacement"], target)
    compat.set_displacement_method(material, "DISPLACEMENT")


TRUE_NORMAL_AOV = "SDFTrueNormal"


def add_true_normal_aov(material):
    """An AOV output of the Geometry node's True Normal: Cycles' Normal pass is the shading
    normal, the SDF side's Normal pass the geometric one."""
    tree = compat.node_tree(material, create=True)
    if any(n.type == "OUTPUT_AOV" and n.name == TRUE_NORMAL_AOV for n in tree.nodes):
        return
    geo = tree.nodes.new("ShaderNodeNewGeometry")
    aov = tree.nodes.new("ShaderNodeOutputAOV")
    compat.set_aov_name(aov, TRUE_NORMAL_AOV)
    tree.links.new(geo.outputs["True Normal"], aov.inputs["Color"])


def default_material(name="SDF Default"):
    """The renderer's default material (base 0.8, roughness 0.5, metallic 0) as a Principled BSDF."""
    mat = bpy.data.materials.new(name)
    bsdf = next(n for n in compat.node_tree(mat, create=True).nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.5
    bsdf.inputs["Metallic"].default_value = 0.0
    return mat


def configure_render(scene, cfg):
    """Cycles on the CPU with the SDF side's samples, seed and path length; no denoiser (not
    built into Debian's Blender), no clamping or glossy filter (the path tracer has neither),
    samples at the pixel centres (a Gaussian 0.01 px wide: Cycles' Box filter ignores its
    width; the SDF side uses a Box 0.01 px wide), the SDF side's exposure, a
    transparent film (the alpha is the pixel coverage) and the Standard view transform."""
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = int(cfg["samples"])
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.seed = int(cfg["seed"])
    c.use_animated_seed = False
    bounces = int(cfg["bounces"])
    c.max_bounces = bounces
    c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = bounces
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0
    c.pixel_filter_type = "GAUSSIAN"
    c.filter_width = 0.01
    c.film_exposure = 2.0 ** float(cfg.get("exposure", 0.0))  # Cycles' exposure is a factor, ours stops
    scene.render.film_transparent = True
    scene.render.use_motion_blur = False
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    for layer in scene.view_layers:
        layer.use_pass_z = True
        layer.use_pass_normal = True
        if TRUE_NORMAL_AOV not in layer.aovs:
            aov = layer.aovs.add()
            aov.name = TRUE_NORMAL_AOV
            aov.type = "COLOR"
    if scene.camera is not None:
        scene.camera.data.dof.use_dof = False


BASE_NORMAL_ATTRIBUTE = "SDF base normal"


def add_base_normals(ob):
    """The base mesh's corner normals (object space, what SDF Displace interpolates) as a corner
    attribute, which Simple subdivision interpolates linearly onto the new vertices."""
    me = ob.data
    if BASE_NORMAL_ATTRIBUTE in me.attributes:
        return
    normals = compat.corner_normals(me)
    attr = me.attributes.new(BASE_NORMAL_ATTRIBUTE, "FLOAT_VECTOR", "CORNER")
    attr.data.foreach_set("vector", normals.ravel())


def math_node(tree, op, a, b):
    """A Math node (no clamp) of `op` on a and b, each a float or an output socket; its output."""
    n = tree.nodes.new("ShaderNodeMath")
    n.operation, n.use_clamp = op, False
    for i, v in enumerate((a, b)):
        if isinstance(v, (int, float)):
            n.inputs[i].default_value = float(v)
        else:
            tree.links.new(v, n.inputs[i])
    return n.outputs[0]


def _interpolated_normal_displacement(tree, height, midlevel, scale, space):
    """Vector Displacement = normalize(interpolated base normal) * (height - midlevel) * scale:
    the surface SDF Displace defines. Cycles' Displacement node moves a Simple-subdivided vertex
    along the subdivided mesh's own normal instead, the face normal inside each base triangle."""
    attr = tree.nodes.new("ShaderNodeAttribute")
    attr.attribute_name = BASE_NORMAL_ATTRIBUTE
    unit = tree.nodes.new("ShaderNodeVectorMath")
    unit.operation = "NORMALIZE"
    tree.links.new(attr.outputs["Vector"], unit.inputs[0])
    amount = math_node(tree, "MULTIPLY", math_node(tree, "SUBTRACT", height, midlevel), scale)
    vec = tree.nodes.new("ShaderNodeVectorMath")
    vec.operation = "SCALE"
    tree.links.new(unit.outputs["Vector"], vec.inputs[0])
    tree.links.new(amount, vec.inputs["Scale"])
    disp = tree.nodes.new("ShaderNodeVectorDisplacement")
    disp.name = disp.label = "SDF Displacement"
    disp.space = space
    disp.inputs["Midlevel"].default_value = 0.0
    disp.inputs["Scale"].default_value = 1.0
    tree.links.new(vec.outputs["Vector"], disp.inputs["Vector"])
    return disp


def add_height_displacement(material, exr, midlevel, scale, space, interpolated_normals=False):
    """Material output Displacement <- Displacement(Height = Image Texture of `exr` (the map SDF
    Displace rendered, Non-Color, bilinear, repeat, the render UV map), Midlevel, Scale, space);
    interpolated_normals: a Vector Displacement along the interpolated base normal instead."""
    tree = compat.node_tree(material, create=True)
    out = _active_output(tree)
    img = bpy.data.images.load(exr, check_existing=False)
    img.colorspace_settings.name = "Non-Color"
    img.pack()  # the child's copy of the file outlives nothing, but a packed map cannot go missing
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.name = tex.label = "SDF Height Map"
    tex.image, tex.interpolation, tex.extension = img, "Linear", "REPEAT"
    if interpolated_normals:
        disp = _interpolated_normal_displacement(tree, tex.outputs["Color"], midlevel, scale, space)
    else:
        disp = tree.nodes.new("ShaderNodeDisplacement")
        disp.name = disp.label = "SDF Displacement"
        disp.space = space
        disp.inputs["Midlevel"].default_value = float(midlevel)
        disp.inputs["Scale"].default_value = float(scale)
        tree.links.new(tex.outputs["Color"], disp.inputs["Height"])
    tex.location = (out.location[0] - 500.0, out.location[1] - 300.0)
    disp.location = (out.location[0] - 200.0, out.location[1] - 300.0)
    target = out.inputs["Displacement"]
    for link in list(target.links):
        tree.links.remove(link)
    tree.links.new(disp.outputs["Displacement"], target)
    compat.set_displacement_method(material, "DISPLACEMENT")


def _subdivide(scene, ob, cfg):
    """Triangulation as SDF Displace sees the mesh, then a Subdivision Surface modifier at cfg
    levels, last in the stack, or Cycles' adaptive subdivision."""
    if ob.type != "MESH":
        return
    if cfg.get("triangulate", True):
        # The triangles SDF Displace marches (loop triangles split quads on their first
        # and third vertices): a non-planar quad's bilinear subdivision would tilt the
        # base surface (about 2 degrees of normal on Suzanne).
        tri = ob.modifiers.new("SDF Triangulate", "TRIANGULATE")
        tri.quad_method = "FIXED"
        tri.ngon_method = "BEAUTY"
        tri.min_vertices = 4
        tri.keep_custom_normals = True
    mod = ob.modifiers.new("SDF Subdivision", "SUBSURF")
    mod.subdivision_type = cfg.get("subdivision_type", "SIMPLE")
    mod.levels = 0
    mod.render_levels = int(cfg.get("subdivision", 5))
    mod.quality = 3
    if cfg.get("adaptive"):
        compat.use_adaptive_subdivision(scene, ob, mod, cfg.get("dicing_rate", 1.0))


def _default_materials(scene):
    """Objects without materials get the renderer's default, displaced or not."""
    for ob in scene.objects:
        if ob.type in {"MESH", "CURVE", "SURFACE", "FONT", "META"} and not any(s.material for s in ob.material_slots):
            if not ob.material_slots:
                ob.data.materials.append(None)
            for slot in ob.material_slots:
                slot.link = "OBJECT"
                slot.material = default_material()


def _height_objects(scene, names, cfg):
    """Surface space: each material's height map (cfg["height_maps"]: the maps SDF Displace
    rendered, written to EXRs) through an Image Texture into a Displacement node; a baked map
    belongs to its object, an image's to every displaced object with that material. Objects
    without a map keep their materials, undisplaced and unsubdivided, as SDF Displace renders them."""
    copies, displaced = {}, set()
    for entry in cfg["height_maps"]:
        targets = [entry["object"]] if entry["kind"] == "bake" else names
        for name in targets:
            ob = bpy.data.objects.get(name)
            if ob is None or name not in names:
                continue
            for slot in ob.material_slots:
                if slot.material is None or slot.material.name != entry["material"]:
                    continue
                if entry["exr"] not in copies:
                    copy = slot.material.copy()
                    copy.name = entry["material"] + " (SDF height map)"
                    add_height_displacement(copy, entry["exr"], entry["midlevel"], entry["node_scale"],
                                            entry["space"], bool(cfg.get("interpolated_normals")))
                    copies[entry["exr"]] = copy
                slot.link = "OBJECT"
                slot.material = copies[entry["exr"]]
                displaced.add(name)
                if cfg.get("interpolated_normals") and ob.type == "MESH":
                    add_base_normals(ob)
    return sorted(displaced)


def displace_objects(scene, names, cfg):
    """True displacement on the named objects, then triangulation and subdivision (_subdivide):
    world space, unique material copies with the operator's graph; surface space
    (cfg["height_maps"]), the materials' height maps (_height_objects)."""
    _default_materials(scene)
    if cfg.get("height_maps"):
        subdivided = _height_objects(scene, names, cfg)
    else:
        graph = nodespec.displacement_graph(**cfg["displacement"])
        done, subdivided = {}, []
        for name in names:
            ob = bpy.data.objects.get(name)
            if ob is None:
                continue
            for slot in ob.material_slots:
                original = slot.material
                if original is None:
                    continue
                if original.name not in done:
                    copy = original.copy()
                    copy.name = original.name + " (SDF displaced)"
                    add_true_displacement(copy, graph)
                    done[original.name] = copy
                slot.link = "OBJECT"
                slot.material = done[original.name]
            subdivided.append(name)
    for name in subdivided:
        _subdivide(scene, bpy.data.objects[name], cfg)
    for ob in scene.objects:
        for slot in getattr(ob, "material_slots", ()):
            if slot.material is not None:
                add_true_normal_aov(slot.material)
