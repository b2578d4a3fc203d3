"""The World as the renderer's environment: a Background colour, an equirectangular
Environment Texture (optionally through a Mapping node's rotation) times its strength, or any
other world baked to such a map by Cycles (world_bake.py).

    {color, strength, pixels (H, W, 3) float32 linear top row first | None,
     rotation (3, 3) world -> the renderer's map frame | None, baked?}

Blender looks an equirectangular map up at direction d (Z up) as u = 1/2 - atan2(d.y, d.x) / 2pi
(+X at the centre column) and v = 1/2 + atan2(d.z, |d.xy|) / pi (v = 1 at the zenith); the
renderer's map frame is Y up with u = 1/2 + atan2(e.x, -e.z) / 2pi and the zenith on the top
row (kernel/core/lights.h, Scene.set_environment). The two agree for e = (-d.y, d.z, -d.x):
BLENDER_TO_MAP (checked against Cycles renders of the same world in test_bpy_world.py).
"""
import numpy as np

from . import compat
from .nodes import active_output, color, linked_node
from .helpers import units

BLENDER_TO_MAP = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
BLACK = {"color": (0.0, 0.0, 0.0), "strength": 0.0, "pixels": None, "rotation": None}


def linear_pixels(image):
    """(H, W, 3) float32 scene-linear pixels, top row first, of a loaded Blender image."""
    w, h = image.size
    if w == 0 or h == 0:
        raise ValueError("image '%s' has no pixels (missing file '%s'?)" % (image.name, image.filepath))
    c = image.channels
    px = np.empty(w * h * c, dtype=np.float32)
    image.pixels.foreach_get(px)
    px = px.reshape(h, w, c)[::-1, :, :3] if c >= 3 else np.repeat(px.reshape(h, w, c)[::-1, :, :1], 3, axis=2)
    space = image.colorspace_settings.name
    if not image.is_float and space == "sRGB":  # byte images: pixels are the encoded values
        px = units.srgb_to_linear(px)
    return np.ascontiguousarray(px, dtype=np.float32)


def _mapping_rotation(node):
    """The rotation a Mapping node applies to the directions it passes on (identity for None).
    POINT, VECTOR and NORMAL mappings rotate them by R, TEXTURE by R^-1; location and scale do
    not change which texel a direction reads."""
    from mathutils import Euler

    if node is None:
        return np.eye(3)
    r = np.array(Euler(tuple(node.inputs["Rotation"].default_value), "XYZ").to_matrix(), dtype=np.float64)
    return r.T if node.vector_type == "TEXTURE" else r


def _is_direction(socket):
    """Whether a vector input gets the view direction: unlinked, or a Texture Coordinate
    node's Generated output (which is the direction in a World)."""
    if not socket.is_linked:
        return True
    link = socket.links[0]
    return link.from_node.type == "TEX_COORD" and link.from_socket.identifier == "Generated"


def _baked(world, should_stop):
    from . import world_bake

    return {"color": (1.0, 1.0, 1.0), "strength": 1.0, "pixels": world_bake.bake(world, should_stop),
            "rotation": BLENDER_TO_MAP.copy(), "baked": True}


def world_environment(world, should_stop=None):
    """The environment dict (module doc) of a World: a constant colour, an Environment Texture
    read directly, or, for any other node setup (a Sky Texture, procedural textures, a shader
    other than a Background), the World baked by Cycles (world_bake.py)."""
    if world is None:
        return dict(BLACK)
    tree = compat.node_tree(world)
    if tree is None:
        return {"color": tuple(float(c) for c in world.color[:3]), "strength": 1.0, "pixels": None, "rotation": None}
    output = active_output(tree, "OUTPUT_WORLD")
    node = linked_node(output.inputs["Surface"]) if output else None
    if node is None:
        return dict(BLACK)
    if node.type != "BACKGROUND" or node.inputs["Strength"].is_linked:
        return _baked(world, should_stop)
    env = {"color": color(node.inputs["Color"]), "strength": float(node.inputs["Strength"].default_value),
           "pixels": None, "rotation": None}
    source = linked_node(node.inputs["Color"])
    if source is None:
        return env
    if source.type == "TEX_ENVIRONMENT" and source.image is not None and source.projection == "EQUIRECTANGULAR":
        vector = source.inputs["Vector"]
        mapping = linked_node(vector)
        if _is_direction(vector) or (mapping.type == "MAPPING" and not mapping.inputs["Rotation"].is_linked
                                     and _is_direction(mapping.inputs["Vector"])):
            env.update(color=(1.0, 1.0, 1.0), pixels=linear_pixels(source.image),
                       rotation=BLENDER_TO_MAP @ _mapping_rotation(mapping))
            return env
    return _baked(world, should_stop)
