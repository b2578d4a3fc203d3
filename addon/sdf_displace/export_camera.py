"""A Blender camera as the renderer's camera: projection, field of view, lens shift, clipping
and thin-lens depth of field, in Blender's conventions (sensor fit, shift in units of the
fitted side, f-stop and focus object as Cycles reads them)."""
import math

import numpy as np

from . import compat
from .helpers import units


class CameraError(ValueError):
    """A camera the renderer cannot reproduce (a fisheye lens, a partial panorama)."""


def ortho_view_width(ortho_scale, sensor_fit, width, height):
    """The world width an orthographic camera sees: ortho_scale spans the fitted side
    (the larger one for AUTO)."""
    fit = units.resolved_sensor_fit(sensor_fit, width, height)
    return float(ortho_scale) if fit == "HORIZONTAL" else float(ortho_scale) * float(width) / float(height)


def aperture_radius(lens_mm, fstop):
    """The thin-lens aperture radius in metres: half the focal length over the f-stop. An
    orthographic camera has no focal length (lens_mm None): 1 / (2 f-stop)."""
    return 0.5 / float(fstop) if lens_mm is None else 0.5 * float(lens_mm) * 1e-3 / float(fstop)


def _focus_distance(cam_ob, dof):
    """Distance along the view axis to the focus object (Cycles' rule), else the set distance."""
    target = dof.focus_object
    if target is None:
        return float(dof.focus_distance)
    m = np.array(cam_ob.matrix_world, dtype=np.float64)
    view = -m[:3, 2] / max(np.linalg.norm(m[:3, 2]), 1e-30)
    to_target = np.array(target.matrix_world.translation, dtype=np.float64) - m[:3, 3]
    return float(abs(np.dot(view, to_target)))


def _lens(cam_ob):
    """Depth-of-field arguments of the native Camera ({} for a pinhole)."""
    cam = cam_ob.data
    dof = cam.dof
    if not dof.use_dof or cam.type == "PANO":
        return {}
    focus = _focus_distance(cam_ob, dof)
    if not focus > 0.0:
        raise CameraError("camera '%s': Depth of Field focus distance is 0 (the focus object is at the "
                          "camera?)" % cam_ob.name)
    lens_mm = cam.lens if cam.type == "PERSP" else None
    blades = int(dof.aperture_blades)
    return {"aperture_radius": aperture_radius(lens_mm, dof.aperture_fstop), "focus_distance": focus,
            "aperture_blades": blades if blades >= 3 else 0, "aperture_rotation": float(dof.aperture_rotation),
            "aperture_ratio": float(dof.aperture_ratio)}


def camera_values(cam_ob, width, height):
    """The exported camera dict (scene_build.camera turns it into the native Camera)."""
    cam = cam_ob.data
    loc, rot, _scale = cam_ob.matrix_world.decompose()
    m = np.array(rot.to_matrix().to_4x4(), dtype=np.float64)
    m[:3, 3] = tuple(loc)
    tan_y = units.camera_tan_half_fov_y(cam.lens, cam.sensor_width, cam.sensor_height, cam.sensor_fit, width, height)
    sx, sy = units.camera_shift(cam.shift_x, cam.shift_y, cam.sensor_fit, width, height)
    out = {"name": cam_ob.name, "matrix": m, "tan_half_fov_y": tan_y, "projection": "perspective",
           "fov_y_deg": math.degrees(2.0 * math.atan(tan_y)), "shift_x": sx, "shift_y": sy,
           "clip_near": float(cam.clip_start), "clip_far": float(cam.clip_end), "lens": _lens(cam_ob)}
    if cam.type == "ORTHO":
        out.update(projection="orthographic", ortho_scale=ortho_view_width(cam.ortho_scale, cam.sensor_fit, width,
                                                                         height))
    elif cam.type == "PANO":
        kind, full = compat.panorama(cam)
        if kind != "EQUIRECTANGULAR":
            raise CameraError("camera '%s' is a %s panorama: SDF Displace renders equirectangular panoramas "
                              "(and perspective and orthographic cameras)" % (cam_ob.name, kind.lower()))
        if not full:
            raise CameraError("camera '%s': only the full equirectangular panorama (latitude -90 to 90, "
                              "longitude -180 to 180 degrees) is supported" % cam_ob.name)
        out["projection"] = "equirectangular"
    return out
