"""A material's true displacement, read from its node tree (the Material Output's Displacement
socket), as the renderer's surface-space displacement takes it: a height map, a midlevel and a
scale (Cycles' Displacement node: d = (height - midlevel) * scale along the normal).

read(material, warnings) -> None (no true displacement) or a dict:
    kind      "image": an Image Texture feeds the Height (its pixels are the map, height_pixels());
              "bake": any other tree feeds it, baked to a map per mesh (height_bake.py);
              "constant": the Height is unlinked (a uniform offset)
    method    'DISPLACEMENT' | 'BOTH' (Bump gives no true displacement: None and a warning)
    midlevel, scale, space ('OBJECT' | 'WORLD'), node (the Displacement node's name)
    image, output ('Color' | 'Alpha'): the image case; constant: the Height value
"""
import numpy as np

from . import compat
from .helpers import heightmap
from .nodes import active_output, linked_node, linked_socket

METHODS_DISPLACING = {"DISPLACEMENT", "BOTH"}


class DisplacementError(Exception):
    """A displacement the renderer cannot take (an image without pixels)."""


def _value(mat, node, name, warnings):
    """An input's own value; a linked one is used unlinked, with a warning (one number only)."""
    socket = node.inputs[name]
    if linked_node(socket) is not None:
        warnings.append("material '%s': the %s of Displacement node '%s' is linked: SDF Displace takes one "
                        "number, its own value %.4g" % (mat.name, name, node.name, socket.default_value))
    return float(socket.default_value)


def _image_source(socket):
    """(image node, output name) when `socket` is fed straight by an Image Texture that reads the
    render UV map the renderer uses (Vector unlinked, flat projection); else None."""
    src = linked_socket(socket)
    if src is None:
        return None
    node = src.node
    if node.type != "TEX_IMAGE" or node.image is None or src.name not in ("Color", "Alpha"):
        return None
    if node.projection != "FLAT" or linked_node(node.inputs["Vector"]) is not None:
        return None  # a Mapping, another UV map or coordinates: baked, which honours them
    if node.image.source not in ("FILE", "GENERATED"):
        return None  # sequences, movies, UDIM tiles: baked
    return node, src.name


def read(mat, warnings):
    """The true displacement of `mat` (see the module doc), or None."""
    tree = compat.node_tree(mat) if mat is not None else None
    if tree is None:
        return None
    output = active_output(tree, "OUTPUT_MATERIAL")
    if output is None:
        return None
    node = linked_node(output.inputs["Displacement"])
    if node is None:
        return None
    # The original: a script setting this Cycles property does not tag the evaluated copy.
    method = compat.displacement_method(mat.original)
    if method not in METHODS_DISPLACING:
        warnings.append("material '%s': Displacement method is '%s' (Material > Settings > Surface): no true "
                        "displacement, so SDF Displace renders it undisplaced (and without bump); choose "
                        "Displacement Only or Displacement and Bump" % (mat.name, method.title()))
        return None
    if node.type != "DISPLACEMENT":
        warnings.append("material '%s': the Displacement output comes from node '%s' (%s), not a Displacement "
                        "node: SDF Displace renders it undisplaced" % (mat.name, node.name, node.bl_idname))
        return None
    if linked_node(node.inputs["Normal"]) is not None:
        warnings.append("material '%s': the Normal of Displacement node '%s' is linked: SDF Displace displaces "
                        "along the mesh's interpolated normal" % (mat.name, node.name))
    info = {"method": method, "node": node.name, "space": node.space, "material": mat.name,
            "midlevel": _value(mat, node, "Midlevel", warnings), "scale": _value(mat, node, "Scale", warnings)}
    height = node.inputs["Height"]
    if linked_socket(height) is None:
        info.update(kind="constant", value=float(height.default_value))
        return info
    source = _image_source(height)
    if source is None:
        info["kind"] = "bake"
        return info
    tex, out = source
    if tex.interpolation != "Linear":
        warnings.append("material '%s': Image Texture '%s' uses %s interpolation: SDF Displace reads height "
                        "maps bilinearly" % (mat.name, tex.name, tex.interpolation))
    if tex.extension != "REPEAT":
        warnings.append("material '%s': Image Texture '%s' extends by '%s': SDF Displace repeats height maps"
                        % (mat.name, tex.name, tex.extension))
    if tex.image.colorspace_settings.name not in heightmap.RAW_SPACES:
        warnings.append("material '%s': height image '%s' is in colour space '%s': heights are usually Non-Color "
                        "data" % (mat.name, tex.image.name, tex.image.colorspace_settings.name))
    info.update(kind="image", image=tex.image, output=out)
    return info


def height_pixels(image, output, warnings):
    """(H, W) float32 heights, top row first: the image's values as Blender's shaders read them
    (its colour space applied), the Color output as luminance, or the Alpha."""
    w, h = image.size
    if w == 0 or h == 0:
        raise DisplacementError("height image '%s' has no pixels (missing file '%s'?)"
                                % (image.name, image.filepath))
    c = image.channels
    px = np.empty(w * h * c, dtype=np.float32)
    image.pixels.foreach_get(px)
    px = px.reshape(h, w, c)
    colorspace = image.colorspace_settings.name
    rgb, problem = heightmap.decode(px[..., :3] if c >= 3 else px[..., :1], image.is_float, colorspace)
    if problem:
        warnings.append("height image '%s': %s" % (image.name, problem))
    decoded = np.concatenate([rgb, px[..., 3:]], axis=-1) if c >= 3 else np.concatenate([rgb, px[..., 1:]], -1)
    return heightmap.height_from_pixels(decoded, output)


def signature(mat):
    """None without true displacement, else a digest of the method and the whole node tree: the
    viewport rebuilds (new height maps, new shell bounds) when it changes."""
    info = read(mat, [])
    if info is None:
        return None
    import hashlib

    from .nodes import tree_fingerprint_parts

    parts = [info["method"]] + tree_fingerprint_parts(compat.node_tree(mat))
    return hashlib.sha1("\n".join(parts).encode()).hexdigest()


def has_true_displacement(mat):
    """Whether `mat` displaces (for the panel's note): no warnings, no pixels read."""
    return read(mat, []) is not None
