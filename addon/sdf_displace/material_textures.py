"""The Principled BSDF's image textures as the renderer reads them (at every hit): Base Color,
Roughness and Metallic (packed into glTF's metallic-roughness layout: G roughness, B metallic),
Emission, a tangent-space Normal Map and Alpha (a cutout: glTF's alphaMode MASK). Node trees as Blender's glTF importer builds them, and as
artists wire them by hand: an Image Texture straight into the socket, through a Multiply mix with a
constant colour (base colour, emission) or through Separate Color (RGB) for one channel. Anything
else feeding those sockets is reported and its default value used.
"""
import numpy as np

from .nodes import linked_node

# The socket names of one channel of Separate Color (Red ...) and of legacy Separate RGB (R ...).
_CHANNELS = {"Red": 0, "Green": 1, "Blue": 2, "R": 0, "G": 1, "B": 2}


def image_texture(socket):
    """(image, factor rgb) of an Image Texture feeding `socket`, directly or through a
    Multiply mix with a constant colour (as Blender's glTF importer builds it); else None."""
    node = linked_node(socket)
    if node is None:
        return None
    if node.type == "TEX_IMAGE" and node.image is not None:
        return node.image, (1.0, 1.0, 1.0)
    if node.type in ("MIX_RGB", "MIX") and getattr(node, "blend_type", "") == "MULTIPLY":
        colors = [s for s in node.inputs if s.type == "RGBA" and s.enabled]
        fac = node.inputs[0]
        if len(colors) == 2 and not fac.is_linked and abs(fac.default_value - 1.0) < 1e-6:
            for a, b in ((colors[0], colors[1]), (colors[1], colors[0])):
                inner = linked_node(a)
                if inner is not None and inner.type == "TEX_IMAGE" and inner.image is not None and not b.is_linked:
                    return inner.image, tuple(float(c) for c in b.default_value[:3])
    return None


def texture_pixels(image):
    """(H, W, C) pixels, top row first: uint8 sRGB-encoded for 8-bit sRGB images (the module
    decodes them), float32 linear otherwise."""
    w, h = image.size
    c = image.channels
    if w == 0 or h == 0:
        from .export import ExportError

        raise ExportError("image '%s' has no pixels (missing file '%s'?)" % (image.name, image.filepath))
    px = np.empty(w * h * c, dtype=np.float32)
    image.pixels.foreach_get(px)
    px = px.reshape(h, w, c)[::-1]
    if not image.is_float and image.colorspace_settings.name == "sRGB":
        return np.ascontiguousarray(np.round(px * 255.0).astype(np.uint8))
    return np.ascontiguousarray(px)


def linear_pixels(image):
    """(H, W, C) float32 linear, top row first: what a shader reads from the image (an 8-bit
    sRGB image decoded, as Cycles does before a Separate Color)."""
    px = texture_pixels(image)
    if px.dtype == np.uint8:
        v = px.astype(np.float32) / 255.0
        px = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4).astype(np.float32)
    return px


def shared(textures, key, make):
    """textures[key] as {name, pixels}, made once per export (materials share their images)."""
    if key not in textures:
        textures[key] = {"name": key if isinstance(key, str) else key[0], "pixels": make()}
    return textures[key]


def _linked_output(socket):
    """(node, output socket) feeding `socket` through reroutes, or (None, None)."""
    while socket is not None and socket.is_linked:
        link = socket.links[0]
        if not link.is_valid or link.is_muted:
            return None, None
        if link.from_node.type != "REROUTE":
            return link.from_node, link.from_socket
        socket = link.from_node.inputs[0]
    return None, None


def channel_source(socket):
    """(image, channel) of one image channel feeding a scalar socket: an Image Texture's Color
    (channel 0) or one output of Separate Color (RGB) / Separate RGB fed by one; else None."""
    node, out = _linked_output(socket)
    if node is None:
        return None
    if node.type == "TEX_IMAGE" and node.image is not None and out.name == "Color":
        return node.image, 0
    if node.type in ("SEPARATE_COLOR", "SEPRGB") and getattr(node, "mode", "RGB") == "RGB" and out.name in _CHANNELS:
        inner = linked_node(node.inputs[0])
        if inner is not None and inner.type == "TEX_IMAGE" and inner.image is not None:
            return inner.image, _CHANNELS[out.name]
    return None


def _unread(mat, socket, warnings):
    src = linked_node(socket)
    if src is not None:
        warnings.append("material '%s': %s comes from node '%s' (%s), which SDF Displace does not read (an "
                        "Image Texture, or one channel of it through Separate Color): its default value is used"
                        % (mat.name, socket.name, src.name, src.bl_idname))


def _metallic_roughness(node, mat, out, textures, warnings):
    ins = node.inputs
    rough, metal = channel_source(ins["Roughness"]), channel_source(ins["Metallic"])
    for socket, src in ((ins["Roughness"], rough), (ins["Metallic"], metal)):
        if src is None:
            _unread(mat, socket, warnings)
    if rough and metal and tuple(rough[0].size) != tuple(metal[0].size):
        warnings.append("material '%s': the Roughness and Metallic images differ in size; Metallic's is not read"
                        % mat.name)
        metal = None
    if rough is None and metal is None:
        return
    first = (rough or metal)[0]

    def packed():
        h, w = first.size[1], first.size[0]
        mr = np.ones((h, w, 3), dtype=np.float32)
        if rough:
            mr[..., 1] = linear_pixels(rough[0])[..., min(rough[1], rough[0].channels - 1)]
        if metal:
            mr[..., 2] = linear_pixels(metal[0])[..., min(metal[1], metal[0].channels - 1)]
        return mr

    key = ("mr", rough and (rough[0].name, rough[1]), metal and (metal[0].name, metal[1]))
    out["mr_texture"] = shared(textures, key, packed)
    # A texture multiplies its factor: 1 where the socket is textured, the default elsewhere.
    if rough:
        out["roughness"] = 1.0
    if metal:
        out["metallic"] = 1.0


def read_principled_maps(node, mat, out, textures, warnings):
    """Adds the Principled BSDF `node`'s roughness / metallic, emission and normal maps to the
    material dict `out` (export.material_values has read the factors and base colour)."""
    from . import compat

    ins = node.inputs
    _metallic_roughness(node, mat, out, textures, warnings)
    emission = compat.principled_input(node, "emission")
    tex = image_texture(emission)
    if tex is not None:
        image, factor = tex
        strength = float(ins["Emission Strength"].default_value)
        out["emissive_texture"] = shared(textures, image.name, lambda: texture_pixels(image))
        out["emission"] = tuple(strength * c for c in factor)
    else:
        _unread(mat, emission, warnings)
    normal = linked_node(ins["Normal"])
    if normal is not None:
        color = linked_node(normal.inputs["Color"]) if normal.type == "NORMAL_MAP" else None
        if normal.type == "NORMAL_MAP" and normal.space == "TANGENT" and color is not None \
                and color.type == "TEX_IMAGE" and color.image is not None:
            image = color.image
            out["normal_texture"] = shared(textures, ("normal", image.name), lambda: linear_pixels(image))
            out["normal_scale"] = float(normal.inputs["Strength"].default_value)
        else:
            warnings.append("material '%s': Normal comes from node '%s' (%s); SDF Displace reads a tangent-space "
                            "Normal Map fed by an Image Texture only: the mesh's normals are used"
                            % (mat.name, normal.name, normal.bl_idname))


def _constant_factor(node):
    """(linked input, constant) of a Math Multiply with one linked and one constant input; else None."""
    if node is None or node.type != "MATH" or node.operation != "MULTIPLY":
        return None
    a, b = node.inputs[0], node.inputs[1]
    if a.is_linked != b.is_linked:
        return (a, float(b.default_value)) if a.is_linked else (b, float(a.default_value))
    return None


def alpha_source(socket):
    """What feeds a Principled BSDF's Alpha: (image, factor, cutoff), the image's Alpha output
    read, times factor (a constant Math Multiply, as Blender's glTF importer adds for a
    baseColorFactor alpha), cut at `cutoff` when it comes through the clip Blender 4.2+'s importer
    builds for alphaMode MASK (1 - (alpha < cutoff)), else cutoff None; None for anything else."""
    node, out = _linked_output(socket)
    cutoff = None
    if node is not None and node.type == "MATH" and node.operation == "SUBTRACT" \
            and not node.inputs[0].is_linked and abs(node.inputs[0].default_value - 1.0) < 1e-6:
        inner, _ = _linked_output(node.inputs[1])
        if inner is None or inner.type != "MATH" or inner.operation != "LESS_THAN" or inner.inputs[1].is_linked:
            return None
        cutoff = float(inner.inputs[1].default_value)
        node, out = _linked_output(inner.inputs[0])
    factor = 1.0
    scaled = _constant_factor(node)
    if scaled is not None:
        factor = scaled[1]
        node, out = _linked_output(scaled[0])
    if node is not None and node.type == "TEX_IMAGE" and node.image is not None and out.name == "Alpha":
        return node.image, factor, cutoff
    return None


def _image_alpha(image):
    """The image's alpha as Blender's Alpha output reads it: (H, W) in [0, 1], 1 without one."""
    px = texture_pixels(image)
    if px.shape[2] < 4:
        return np.ones(px.shape[:2], dtype=np.float32)
    a = px[..., 3].astype(np.float32)
    return a / 255.0 if px.dtype == np.uint8 else a


def read_alpha(node, mat, out, textures, warnings):
    """The Principled BSDF's Alpha as a cutout (the renderer has no partial transparency): the
    alpha rides in the base colour texture's fourth channel, alpha_mode "mask" at the cutoff of the
    material (Blender 3.4's Alpha Clip blend mode and its threshold) or of the importer's clip
    nodes; any other partial alpha is cut at 0.5, with a warning."""
    socket = node.inputs["Alpha"]
    src = alpha_source(socket)
    if src is None:
        if linked_node(socket) is not None:
            _unread(mat, socket, warnings)
            return
        value = float(socket.default_value)
        if value >= 1.0:
            return
        out["alpha"] = value
    else:
        image, factor, cutoff = src
        base = out["texture"]
        # Unless the base colour image carries this alpha already, an RGBA image is composed.
        if base is None or base["name"] != image.name or base["pixels"].shape[2] != 4:
            base_image = image_texture(node.inputs["Base Color"])
            if base_image is not None and tuple(base_image[0].size) != tuple(image.size):
                warnings.append("material '%s': the Alpha image differs in size from the Base Color image; "
                                "Alpha is not read" % mat.name)
                return

            def rgba():
                a = _image_alpha(image)
                rgb = linear_pixels(base_image[0])[..., :3] if base_image is not None else np.ones(a.shape + (3,))
                if rgb.shape[2] < 3:
                    rgb = np.repeat(rgb[..., :1], 3, axis=2)
                return np.ascontiguousarray(np.dstack([rgb, a]).astype(np.float32))

            key = ("rgba", base_image and base_image[0].name, image.name)
            out["texture"] = shared(textures, key, rgba)
        out["alpha"] = factor
        if cutoff is not None:
            out["alpha_cutoff"] = cutoff
            return
    if getattr(mat, "blend_method", "") == "CLIP":
        out["alpha_cutoff"] = float(mat.alpha_threshold)
    else:
        out["alpha_cutoff"] = 0.5
        warnings.append("material '%s': its alpha is rendered as a cutout at 0.5 (SDF Displace has no partial "
                        "transparency)" % mat.name)


def has_textures(material):
    """Whether a material dict reads any image (its mesh then needs UVs)."""
    return any(material.get(k) is not None for k in ("texture", "mr_texture", "emissive_texture", "normal_texture"))
