"""Blender units and conventions -> SDF Displace units, without bpy.

Lights follow Cycles, measured against Cycles renders of a diffuse plane in Blender 3.4 and
5.0 (tests/blender/test_bpy_lights.py):
- point and spot of power P watts: radiant intensity I = P / (4 pi) W/sr; a spot
  has the intensity of a point light of the same power (not renormalised by its
  cone). Cycles 3.4 also multiplies a spot by cos(angle to its axis), which a glTF
  spot cannot express: off-axis, Cycles' spot is darker by that cosine;
- sun strength S: irradiance S W/m^2 on a surface facing it;
- area light of power P and area A: radiance L = P / (4 A), emitted from one side.
  in Cycles 3.4, which evaluates area lights with 1 / (4 A), so a Lambertian emitter
  radiates pi/4 of its nominal power (measured to 0.3 % on square, rectangle and disk
  lights); L = P / (pi A) from Blender 4.0 on, which fixed that.
The camera follows Blender's sensor fit and lens shift rules
(BKE_camera_params_compute_viewplane).
"""
import math

import numpy as np


# --- lights ---------------------------------------------------------------------------

def point_intensity(power_w):
    """Radiant intensity (W/sr) of a Blender point or spot light of `power_w` watts."""
    return float(power_w) / (4.0 * math.pi)


def sun_irradiance(strength):
    """Irradiance (W/m^2) of a Blender sun of Strength `strength`."""
    return float(strength)


def area_radiance(power_w, area, pi_normalized=False):
    """Radiance of a Blender area light of `power_w` watts and area `area`.

    Cycles before 4.0 divided the power by 4 A; 4.0 made it the physical P / (pi A)
    (a Lambertian emitter of that power), 4 / pi brighter."""
    if not area > 0.0:
        return 0.0
    return float(power_w) / ((math.pi if pi_normalized else 4.0) * float(area))


def spot_cones(spot_size, spot_blend):
    """(inner, outer) half-angles in radians of a Blender spot light.

    spot_size is Blender's full cone angle; Cycles fades the light with a
    smoothstep over cos(angle) from cos(outer) to cos(outer) + (1 - cos(outer))
    * blend, which glTF's inner cone approximates.
    """
    outer = min(max(0.5 * float(spot_size), 1e-6), 0.5 * math.pi)
    cos_outer = math.cos(outer)
    cos_inner = min(cos_outer + (1.0 - cos_outer) * min(max(float(spot_blend), 0.0), 1.0), 1.0)
    inner = min(math.acos(cos_inner), outer)
    return inner, outer


def area_half_extents(shape, size, size_y):
    """Half side lengths (hu, hv) along the light's local X and Y of a rectangle
    with the area of a Blender area light of this shape.

    Disk and ellipse lights become the rectangle of the same area (and so the
    same power and radiance): side * sqrt(pi) / 2 for each diameter.
    """
    sx = float(size)
    sy = float(size_y) if shape in ("RECTANGLE", "ELLIPSE") else sx
    if shape in ("DISK", "ELLIPSE"):
        k = math.sqrt(math.pi) / 2.0
        sx, sy = sx * k, sy * k
    return 0.5 * sx, 0.5 * sy


# --- camera ---------------------------------------------------------------------------

def resolved_sensor_fit(sensor_fit, width, height):
    """'HORIZONTAL' or 'VERTICAL': which image side the sensor fits ('AUTO' = the larger)."""
    if sensor_fit == "AUTO":
        return "HORIZONTAL" if width >= height else "VERTICAL"
    return sensor_fit


def camera_tan_half_fov_y(lens, sensor_width, sensor_height, sensor_fit, width, height):
    """tan of half the vertical field of view of a Blender perspective camera."""
    fit = resolved_sensor_fit(sensor_fit, width, height)
    # AUTO uses sensor_width for whichever side is larger.
    if fit == "HORIZONTAL":
        tan_x = 0.5 * float(sensor_width) / float(lens)
        return tan_x * float(height) / float(width)
    size = float(sensor_height) if sensor_fit == "VERTICAL" else float(sensor_width)
    return 0.5 * size / float(lens)


def camera_fov_y_deg(lens, sensor_width, sensor_height, sensor_fit, width, height):
    t = camera_tan_half_fov_y(lens, sensor_width, sensor_height, sensor_fit, width, height)
    return math.degrees(2.0 * math.atan(t))


def camera_shift(shift_x, shift_y, sensor_fit, width, height):
    """Blender's lens shift (in units of the sensor-fit side) in image heights."""
    fit = resolved_sensor_fit(sensor_fit, width, height)
    k = float(width) / float(height) if fit == "HORIZONTAL" else 1.0
    return float(shift_x) * k, float(shift_y) * k


def render_size(resolution_x, resolution_y, percentage):
    """The image size Blender renders: resolution times percentage, at least 1 pixel."""
    s = float(percentage) / 100.0
    return max(1, int(resolution_x * s)), max(1, int(resolution_y * s))


def pixel_cosines(width, height, tan_half_fov_y, shift_x=0.0, shift_y=0.0):
    """(H, W) cosine between each pixel centre's ray and the viewing axis, row 0 at the top,
    for the renderer's camera (kernel/core/camera.h)."""
    aspect = float(width) / float(height)
    sx = (2.0 * (np.arange(width) + 0.5) / width - 1.0) * aspect
    sy = 1.0 - 2.0 * (np.arange(height) + 0.5) / height
    fx = (sx + 2.0 * shift_x) * tan_half_fov_y
    fy = (sy + 2.0 * shift_y) * tan_half_fov_y
    return 1.0 / np.sqrt(1.0 + fx[None, :] ** 2 + fy[:, None] ** 2)


BACKGROUND_DEPTH = 1.0e10  # what Cycles writes into the Depth pass where nothing is hit


def planar_depth(ray_depth, cosines):
    """Ray distances (inf where nothing was hit) -> Blender's Depth pass (distance along the
    viewing axis, BACKGROUND_DEPTH where nothing was hit)."""
    z = np.asarray(ray_depth, dtype=np.float32) * cosines.astype(np.float32)
    return np.where(np.isfinite(z), z, np.float32(BACKGROUND_DEPTH)).astype(np.float32)


# --- colour ---------------------------------------------------------------------------

def srgb_to_linear(c):
    c = np.asarray(c, dtype=np.float32)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def linear_to_srgb(c):
    """The sRGB transfer (Blender's 'Standard' view transform), clipped to [0, 1]."""
    c = np.clip(np.asarray(c, dtype=np.float32), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * np.power(c, 1.0 / 2.4) - 0.055).astype(np.float32)


# --- the command line's automatic camera and light, in Blender's Z-up frame -------------
#
# kernel/scene/scene.cpp (auto_camera, add_default_lighting) places them in glTF's Y-up frame;
# Blender's glTF importer maps glTF (x, y, z) to Blender (x, -z, y), so these are the same
# camera and light for a model imported from a .glb. tests/blender/test_bpy_compare.py checks
# these numbers against the module's own automatic camera and light.

AUTO_FOV_Y_DEG = 40.0
AUTO_AZIMUTH_DEG = 30.0
AUTO_ELEVATION_DEG = 20.0
DEFAULT_SUN_DIRECTION_GLTF = (0.45, -0.75, -0.5)  # the way the light travels
DEFAULT_SUN_COLOR = (1.0, 0.95, 0.86)
DEFAULT_SUN_IRRADIANCE = 2.0
DEFAULT_SUN_ANGULAR_RADIUS = 0.02
DEFAULT_SKY_COLOR = (0.30, 0.34, 0.40)


def gltf_to_blender(v):
    x, y, z = v
    return (x, -z, y)


def auto_camera(lo, hi, aspect):
    """The CLI's automatic camera for Blender-frame bounds lo, hi: dict with position, look_at,
    up, fov_y_deg and clip_near (a ray distance)."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    center = 0.5 * (lo + hi)
    radius = 0.5 * float(np.linalg.norm(hi - lo))
    if not (radius > 0.0 and math.isfinite(radius)):
        radius = 1.0
    if not (aspect > 0.0 and math.isfinite(aspect)):
        aspect = 1.0
    half_y = math.radians(0.5 * AUTO_FOV_Y_DEG)
    half_x = math.atan(aspect * math.tan(half_y))
    distance = radius / math.sin(min(half_y, half_x))
    az, el = math.radians(AUTO_AZIMUTH_DEG), math.radians(AUTO_ELEVATION_DEG)
    d = gltf_to_blender((math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)))
    position = center + np.asarray(d) * distance
    return {
        "position": tuple(position),
        "look_at": tuple(center),
        "up": (0.0, 0.0, 1.0),
        "fov_y_deg": AUTO_FOV_Y_DEG,
        "clip_near": 1e-3 * distance,
        "distance": distance,
    }


def default_sun_direction():
    """The CLI's default sun, the way its light travels, in Blender's frame (unit)."""
    d = np.asarray(gltf_to_blender(DEFAULT_SUN_DIRECTION_GLTF), dtype=np.float64)
    return tuple(d / np.linalg.norm(d))
