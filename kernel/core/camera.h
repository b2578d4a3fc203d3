// The pinhole camera as the kernel sees it: an orthonormal frame, the film
// plane at distance 1, and the clip range. Built on the host from
// sdf::Camera (kernel_data_builder.cpp); read by every backend.
//
// Layout: plain float arrays, not float3, so the struct is 4-byte aligned
// with no padding on every backend (Metal's float3 is 16 bytes) and the host
// can copy it into a GPU buffer as is.
//
// Image convention: pixel (0, 0) is the top-left corner and row 0 the top
// row, as Image and every file format we write expect. The camera looks down
// `forward`; `right` points to increasing x, `up` to decreasing y.
#pragma once
#include "math.h"

struct KernelCamera {
  float position[3];
  float right[3];             // unit, image +x
  float up[3];                // unit, image -y (towards row 0)
  float forward[3];           // unit, viewing direction
  float tan_half_fov_y;       // tan(vertical fov / 2): half the film height at distance 1
  float aspect;               // width / height
  float shift_x, shift_y;     // lens shift in image heights (Blender-style: 1 moves the view one height)
  float clip_near, clip_far;  // ray distance range, measured along each ray
};

SDF_DEVICE float3 cam_position(const SDF_GLOBAL KernelCamera& c) { return f3_load(c.position); }
SDF_DEVICE float3 cam_right(const SDF_GLOBAL KernelCamera& c) { return f3_load(c.right); }
SDF_DEVICE float3 cam_up(const SDF_GLOBAL KernelCamera& c) { return f3_load(c.up); }
SDF_DEVICE float3 cam_forward(const SDF_GLOBAL KernelCamera& c) { return f3_load(c.forward); }

// Fills a KernelCamera from a position, a target and an up hint. When the
// view direction is degenerate (target at the position) it looks down -z;
// when up is parallel to it, another up is picked, so the frame is always
// orthonormal and right-handed (right x up = -forward, i.e. camera space is
// the usual x right, y up, looking down -z).
SDF_DEVICE KernelCamera make_kernel_camera(float3 position, float3 look_at, float3 up_hint,
                                           float fov_y_radians, int width, int height, float shift_x,
                                           float shift_y, float clip_near, float clip_far) {
  float3 f = look_at - position;
  f = dot(f, f) > 0.0f ? normalize(f) : make_f3(0.0f, 0.0f, -1.0f);
  float3 r = cross(f, up_hint);
  if (!(dot(r, r) > 1e-12f))
    r = cross(f, fabsf(f.y) < 0.9f ? make_f3(0.0f, 1.0f, 0.0f) : make_f3(1.0f, 0.0f, 0.0f));
  r = normalize(r);
  float3 u = cross(r, f);
  KernelCamera c;
  c.position[0] = position.x;
  c.position[1] = position.y;
  c.position[2] = position.z;
  c.right[0] = r.x;
  c.right[1] = r.y;
  c.right[2] = r.z;
  c.up[0] = u.x;
  c.up[1] = u.y;
  c.up[2] = u.z;
  c.forward[0] = f.x;
  c.forward[1] = f.y;
  c.forward[2] = f.z;
  float fov = clamp(fov_y_radians, 1e-4f, SDF_PI - 1e-3f);
  c.tan_half_fov_y = tanf(0.5f * fov);
  c.aspect = height > 0 ? float(width) / float(height) : 1.0f;
  c.shift_x = shift_x;
  c.shift_y = shift_y;
  c.clip_near = fmaxf(clip_near, 0.0f);
  c.clip_far = clip_far > c.clip_near ? clip_far : SDF_FLT_MAX;
  return c;
}

// The primary ray through pixel (px, py) at sub-pixel offset `jitter` in
// [0, 1)^2 (0.5, 0.5 is the pixel centre).
//
// Film coordinates at distance 1: x in [-aspect, aspect] * tan, y in
// [-1, 1] * tan, plus the shift (2 tan per image height, since the film is
// 2 tan high). The cone: a pixel subtends 2 tan / height radians at the
// centre of the image, which is the spread; the footprint starts at the
// pinhole with width 0. tmin = near and tmax = far are ray distances, so the
// clip surfaces are spheres around the camera, not planes.
SDF_DEVICE Ray camera_generate_ray(const SDF_GLOBAL KernelCamera& c, int px, int py, int width, int height,
                                   float2 jitter) {
  float inv_h = height > 0 ? 1.0f / float(height) : 1.0f;
  float inv_w = width > 0 ? 1.0f / float(width) : 1.0f;
  float sx = (2.0f * (float(px) + jitter.x) * inv_w - 1.0f) * c.aspect;  // [-aspect, aspect], left to right
  float sy = 1.0f - 2.0f * (float(py) + jitter.y) * inv_h;               // [1, -1], top to bottom
  float t = c.tan_half_fov_y;
  float fx = (sx + 2.0f * c.shift_x) * t;
  float fy = (sy + 2.0f * c.shift_y) * t;
  float3 dir = normalize(cam_forward(c) + cam_right(c) * fx + cam_up(c) * fy);
  Ray ray = make_ray(cam_position(c), dir, c.clip_near, c.clip_far);
  ray.cone_width = 0.0f;
  ray.cone_spread = 2.0f * t * inv_h;
  return ray;
}
