"""Image and geometry agreement between two renders of the same view, without bpy.

Every array is (H, W, ...) in the same row order. Hit masks say where a camera ray
hit geometry; depth is the Depth pass (distance along the viewing axis), normal
the world-space Normal pass.
"""
import math

import numpy as np


def hit_mask_from_normal(normal, threshold=0.5):
    """Pixels whose (sample-averaged) normal is longer than `threshold`: hit by at
    least that fraction of the pixel's samples, as Cycles writes 0 for the background."""
    n = np.asarray(normal, dtype=np.float64)
    return np.linalg.norm(n[..., :3], axis=-1) > threshold


def hit_mask_from_depth(depth, far=1.0e9):
    d = np.asarray(depth, dtype=np.float64)
    return np.isfinite(d) & (d < far) & (d > 0.0)


def iou(a, b):
    """Intersection over union of two boolean masks (1.0 when both are empty)."""
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


def median_relative_depth_difference(depth_a, depth_b, mask):
    """Median of |a - b| / b over `mask` (NaN where the mask is empty)."""
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return float("nan")
    a = np.asarray(depth_a, dtype=np.float64)[mask]
    b = np.asarray(depth_b, dtype=np.float64)[mask]
    return float(np.median(np.abs(a - b) / np.maximum(np.abs(b), 1e-30)))


def normal_angles_deg(normal_a, normal_b):
    """Per-pixel angle in degrees between two normal fields (normalised here)."""
    a = np.asarray(normal_a, dtype=np.float64)[..., :3]
    b = np.asarray(normal_b, dtype=np.float64)[..., :3]
    a = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-30)
    b = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-30)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def mean_normal_angle_deg(normal_a, normal_b, mask):
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return float("nan")
    return float(np.mean(normal_angles_deg(normal_a, normal_b)[mask]))


def median_normal_angle_deg(normal_a, normal_b, mask):
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return float("nan")
    return float(np.median(normal_angles_deg(normal_a, normal_b)[mask]))


def rmse(rgb_a, rgb_b):
    a = np.asarray(rgb_a, dtype=np.float64)[..., :3]
    b = np.asarray(rgb_b, dtype=np.float64)[..., :3]
    return float(np.sqrt(np.mean((a - b) ** 2)))


def psnr(rgb_a, rgb_b, peak=1.0):
    """PSNR in dB on linear RGB with `peak` as the white level (inf for identical images)."""
    e = rmse(rgb_a, rgb_b)
    return float("inf") if e == 0.0 else 20.0 * math.log10(peak / e)


def compare_passes(a, b):
    """Every figure of the comparison report from two dicts of passes with keys
    color (H,W,4), depth (H,W), normal (H,W,3) and hit (H,W) bool."""
    both = a["hit"] & b["hit"]
    return {
        "silhouette_iou": iou(a["hit"], b["hit"]),
        "hit_pixels": [int(np.count_nonzero(a["hit"])), int(np.count_nonzero(b["hit"]))],
        "median_relative_depth_difference": median_relative_depth_difference(a["depth"], b["depth"], both),
        "mean_normal_angle_deg": mean_normal_angle_deg(a["normal"], b["normal"], both),
        "median_normal_angle_deg": median_normal_angle_deg(a["normal"], b["normal"], both),
        "rmse_linear_rgb": rmse(a["color"], b["color"]),
        "psnr_linear_rgb_db": psnr(a["color"], b["color"]),
        "mean_rgb": [[float(v) for v in np.mean(x["color"][..., :3], axis=(0, 1))] for x in (a, b)],
    }
