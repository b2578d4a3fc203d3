"""The viewport's camera and its progressive pass schedule, without bpy.

view_camera(view_matrix, window_matrix, width, height) turns the 3D view's matrices
(RegionView3D.view_matrix / window_matrix, OpenGL conventions, column vectors) into the
renderer's camera (kernel/core/camera.h): a camera-to-world frame looking down -Z, the
vertical half-angle tangent, the lens shift in image heights, the clip range. Using the
window matrix itself means every kind of view comes out as Blender draws it: a free
perspective view, an orthographic one, and the camera view with its zoom and pan
(the region shows the camera frame and the margin around it).

schedule(max_samples, width, height) lists the passes: a coarse one (1/4 size, 1 sample)
for the first image, then full-size passes whose samples add up, doubling, to max_samples.
"""
import math

import numpy as np

COARSE_DIVISOR = 4


def _rows(m):
    a = np.array([list(r) for r in m], dtype=np.float64) if not isinstance(m, np.ndarray) else m.astype(np.float64)
    if a.shape != (4, 4):
        raise ValueError("expected a 4x4 matrix, got shape %s" % (a.shape,))
    return a


def view_camera(view_matrix, window_matrix, width, height):
    """The renderer's camera for a 3D view: a dict with matrix (4x4 camera-to-world, no
    scale), perspective (bool), fov_y_deg and tan_half_fov_y (perspective), ortho_scale
    (orthographic: the full view width in world units), shift_x / shift_y (image heights),
    clip_near / clip_far (>= 0; an orthographic view's origin is moved back so that near is 0)."""
    view = _rows(view_matrix)
    proj = _rows(window_matrix)
    cam = np.linalg.inv(view)
    # A view matrix is rigid in practice; drop any scale so the frame is orthonormal.
    for k in range(3):
        n = np.linalg.norm(cam[:3, k])
        if n > 0.0:
            cam[:3, k] /= n
    aspect = float(width) / float(height)
    perspective = abs(proj[3, 3]) < 0.5  # [0 0 -1 0] bottom row for perspective, [0 0 0 1] for ortho
    out = {"perspective": perspective, "width": int(width), "height": int(height)}
    if perspective:
        t = 1.0 / proj[1, 1]
        n = proj[2, 3] / (proj[2, 2] - 1.0)
        f = proj[2, 3] / (proj[2, 2] + 1.0)
        out.update(tan_half_fov_y=t, fov_y_deg=math.degrees(2.0 * math.atan(t)),
                   shift_x=0.5 * proj[0, 2] * aspect, shift_y=0.5 * proj[1, 2],
                   clip_near=max(float(n), 1e-6), clip_far=float(f), ortho_scale=0.0)
    else:
        # The view's centre offset becomes a sideways move of the origin (exact for a
        # parallel projection), and a negative near plane a move backwards.
        cx, cy = -proj[0, 3] / proj[0, 0], -proj[1, 3] / proj[1, 1]
        n = (proj[2, 3] + 1.0) / proj[2, 2]
        f = (proj[2, 3] - 1.0) / proj[2, 2]
        back = min(n, 0.0)
        cam[:3, 3] = cam[:3, 3] + cam[:3, 0] * cx + cam[:3, 1] * cy - cam[:3, 2] * back
        out.update(tan_half_fov_y=0.0, fov_y_deg=0.0, shift_x=0.0, shift_y=0.0, ortho_scale=2.0 / proj[0, 0],
                   clip_near=float(n - back), clip_far=float(f - back))
    out["matrix"] = cam
    return out


def camera_ray(cam, px, py):
    """(origin, unit direction) in world space of the ray through film point (px, py) of
    `cam` (pixels from the top-left corner; pixel centres at +0.5), as kernel/core/camera.h
    generates it for a perspective camera, and as an orthographic camera of the same
    ortho_scale would. For tests and picking."""
    w, h = cam["width"], cam["height"]
    aspect = float(w) / float(h)
    sx = (2.0 * px / w - 1.0) * aspect
    sy = 1.0 - 2.0 * py / h
    m = cam["matrix"]
    if cam["perspective"]:
        t = cam["tan_half_fov_y"]
        d = np.array([(sx + 2.0 * cam["shift_x"]) * t, (sy + 2.0 * cam["shift_y"]) * t, -1.0])
        d = m[:3, :3] @ d
        return m[:3, 3].copy(), d / np.linalg.norm(d)
    half_h = 0.5 * cam["ortho_scale"] / aspect
    o = m[:3, 3] + m[:3, 0] * (sx * half_h) + m[:3, 1] * (sy * half_h)
    return o, -m[:3, 2] / np.linalg.norm(m[:3, 2])


def schedule(max_samples, width, height, divisor=COARSE_DIVISOR):
    """The passes of one viewport render: [(width, height, samples, accumulate)]. The
    first is coarse (1 sample at 1/divisor size, shown stretched); the full-size passes
    take 1, 1, 2, 4, ... samples (doubling keeps the per-pass overhead small and the
    first full image early) and together make max_samples."""
    max_samples = max(int(max_samples), 1)
    width, height = max(int(width), 1), max(int(height), 1)
    passes = []
    if divisor > 1 and (width >= 2 * divisor or height >= 2 * divisor):
        passes.append((max(width // divisor, 1), max(height // divisor, 1), 1, False))
    done, batch = 0, 1
    while done < max_samples:
        n = min(batch, max_samples - done)
        passes.append((width, height, n, done > 0))
        done += n
        if done >= 2:
            batch = done  # 1, 1, 2, 4, 8, ...: each pass doubles the samples so far
    return passes


def accumulate(mean, count, image, samples):
    """The running mean of `count` samples updated with `image` holding the mean of
    `samples` more (float32 arrays of one shape)."""
    if mean is None or count <= 0:
        return np.array(image, dtype=np.float32, copy=True)
    w = np.float32(samples / float(count + samples))
    return mean + (np.asarray(image, dtype=np.float32) - mean) * w
