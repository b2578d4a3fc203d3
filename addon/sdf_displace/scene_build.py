"""A SceneDescription (export.py) -> the native module's Scene, Camera and RenderSettings.

Shared by the final render (final_render.py) and the viewport (viewport.py). Values are
clamped to the ranges the renderer accepts where Blender allows more (a colour above 1, a
negative emission); settings the renderer rejects raise with the setting's name (explain()).
"""
import math

import numpy as np


def _clamp01(c):
    return tuple(min(max(float(v), 0.0), 1.0) for v in c)


def _material(sd, key, m):
    tex = m["texture"]["pixels"] if m["texture"] is not None else None
    height = m.get("height")
    kw = {}
    for name, arg in (("mr_texture", "metallic_roughness_texture"), ("emissive_texture", "emissive_texture"),
                      ("normal_texture", "normal_texture")):
        if m.get(name) is not None:
            kw[arg] = m[name]["pixels"]
    if m.get("normal_texture") is not None:
        kw["normal_scale"] = float(m.get("normal_scale", 1.0))
    if m.get("alpha_cutoff") is not None:  # a cutout (glTF MASK): no surface where alpha < cutoff
        kw.update(alpha=min(max(float(m.get("alpha", 1.0)), 0.0), 1.0), alpha_mode="mask",
                  alpha_cutoff=min(max(float(m["alpha_cutoff"]), 0.0), 1.0))
    if height is not None:  # Cycles' Displacement node: d = (height - midlevel) * scale along the normal
        kw.update(height_map=height["pixels"], height_midlevel=float(height["midlevel"]),
                  height_scale=float(height["scale"]))
    return sd.Material(base_color=_clamp01(m["base_color"]), roughness=min(max(m["roughness"], 0.0), 1.0),
                       metallic=min(max(m["metallic"], 0.0), 1.0),
                       emission=tuple(max(float(e), 0.0) for e in m["emission"]), base_color_texture=tex,
                       name=key, pass_index=int(m.get("pass_index", 0)), **kw)


def displacement_kwargs(settings, desc):
    """The sdfdisplace.Displacement arguments of a render: the panel's world-space operator, or,
    when a displaced mesh has a material with true displacement (desc["surface_displacement"]),
    surface space with no procedural operator, so that only the materials' maps displace, as in
    Cycles (a material without displacement stays flat)."""
    if desc.get("surface_displacement"):
        return {"op": "none", "space": "surface"}
    from . import properties  # bpy's: this module stays importable without it

    return properties.displacement_kwargs(settings)


def height_maps(desc):
    """The height maps of a render, for the Cycles comparison: {material key: height dict}."""
    return {key: m["height"] for key, m in desc["materials"].items() if m.get("height") is not None}


def _add_light(sd, scene, light):
    kind, intensity = light["type"], max(light["intensity"], 0.0)
    if kind == "POINT":
        scene.add_light(sd.PointLight(light["position"], light["color"], intensity, light["radius"]))
    elif kind == "SPOT":
        scene.add_light(sd.SpotLight(light["position"], light["direction"], light["color"], intensity,
                                     light["inner_cone"], light["outer_cone"], light["radius"]))
    elif kind == "SUN":
        scene.add_light(sd.SunLight(light["direction"], light["color"], intensity, light["angle"]))
    elif kind == "AREA" and light["area"] > 0.0:
        scene.add_light(sd.AreaLight(light["position"], light["u_axis"], light["v_axis"], light["color"], intensity,
                                     light.get("spread", math.pi)))


def camera(sd, cam):
    """The native Camera of an exported camera dict (export.camera_values)."""
    clip_far = cam["clip_far"] if cam["clip_far"] > cam["clip_near"] else float("inf")
    lens = cam.get("lens", {})
    return sd.Camera.from_matrix(cam["matrix"], fov_y_deg=cam["fov_y_deg"], shift_x=cam["shift_x"],
                                 shift_y=cam["shift_y"], clip_near=cam["clip_near"], clip_far=clip_far,
                                 projection=cam.get("projection", "perspective"),
                                 ortho_scale=cam.get("ortho_scale", 1.0), **lens)


def build_scene(sd, desc):
    """An sdfdisplace.Scene from a SceneDescription."""
    scene = sd.Scene()
    materials = {key: _material(sd, key, m) for key, m in desc["materials"].items()}
    for mesh in desc["meshes"]:
        vis = mesh.get("visibility", {})
        index = scene.add_mesh(mesh["positions"], mesh["indices"], uvs=mesh["uvs"], normals=mesh["normals"],
                               materials=[materials[k] for k in mesh["materials"]],
                               material_ids=mesh["material_ids"], name=mesh["name"], displaced=mesh["displaced"],
                               pass_index=int(mesh.get("pass_index", 0)), visible_camera=vis.get("camera", True),
                               visible_shadow=vis.get("shadow", True), holdout=vis.get("holdout", False))
        for matrix in mesh.get("instances") or []:
            scene.add_instance(index, matrix)
    for light in desc["lights"]:
        _add_light(sd, scene, light)
    env = desc["environment"]
    color = tuple(max(float(c), 0.0) for c in env["color"])
    if env.get("pixels") is not None:
        scene.set_environment(color=color, pixels=env["pixels"], rotation=env.get("rotation"),
                              strength=max(env["strength"], 0.0))
    else:
        scene.set_environment(color=color, strength=max(env["strength"], 0.0))
    scene.set_camera(camera(sd, desc["camera"]))
    return scene


def render_settings(sd, scene, frame, view_layer, samples=None):
    """The RenderSettings of a scene's SDF Displace settings for `frame` (helpers/frame.py).
    The alpha is always the coverage; Film > Transparent leaves the background out in the
    kernel (film_transparent), film_pixels makes an opaque film's alpha 1."""
    s = scene.sdf_displace
    rd = scene.render
    mist = scene.world.mist_settings if scene.world is not None else None
    kw = dict(width=frame.width, height=frame.height, spp=s.samples if samples is None else samples,
              bounces=s.bounces, mode=s.mode, de=s.de, seed=s.seed,
              threads=rd.threads if rd.threads_mode == "FIXED" else 0, strategy=s.strategy, device=s.device,
              smooth_shading=s.smooth_shading, compact_shell=bool(s.compact_shell),
              lazy_build=bool(s.lazy_build), time_limit=s.time_limit, transparent_background=True,
              film_transparent=bool(rd.film_transparent),
              filter=s.filter_type.lower(), filter_width=s.filter_width, exposure=s.exposure)
    if mist is not None:
        kw.update(mist_start=mist.start, mist_depth=mist.depth, mist_falloff=mist.falloff.lower())
    if not frame.is_full:
        kw["pixel_region"] = frame.region
    return sd.RenderSettings(**kw)


def film_pixels(image, settings):
    """The Combined pass from the renderer's RGBA (alpha = coverage): as it is for Film >
    Transparent (premultiplied, the background left out by the kernel), else with alpha 1."""
    out = np.array(image.color, dtype=np.float32)
    if not settings.film_transparent:
        out[..., 3] = 1.0
    return out


# The native module names its render settings; say which add-on setting that is.
_SETTING_LABELS = {"spp": "Samples", "bounces": "Bounces", "time_limit": "Time Limit", "seed": "Seed",
                   "threads": "Threads", "width": "Resolution X", "height": "Resolution Y",
                   "filter_width": "Pixel Filter Width", "exposure": "Exposure", "mist_start": "Mist Start",
                   "mist_depth": "Mist Depth"}


def explain(error):
    """The message for the user: a render setting's range error gets its add-on label first."""
    msg = str(error) or type(error).__name__
    label = _SETTING_LABELS.get(msg.split(" ", 1)[0])
    return "%s: %s" % (label, msg) if label and " is out of range" in msg else msg
