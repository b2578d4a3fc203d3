// The camera as the kernel sees it: an orthonormal frame, the film plane at
// distance 1 (perspective) or the view's size (orthographic), the clip
// range, the projection and an optional thin lens. Built on the host from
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
#include "sampling.h"

// Projections (KernelCamera::projection).
#define SDF_CAMERA_PERSPECTIVE 0
#define SDF_CAMERA_ORTHOGRAPHIC 1
#define SDF_CAMERA_EQUIRECTANGULAR 2  // 360 x 180 degrees panorama, image centre along `forward`

struct KernelCamera {
  float position[3];
  float right[3];             // unit, image +x
  float up[3];                // unit, image -y (towards row 0)
  float forward[3];           // unit, viewing direction
  float tan_half_fov_y;       // tan(vertical fov / 2): half the film height at distance 1
  float aspect;               // width / height
  float shift_x, shift_y;     // lens shift in image heights (Blender-style: 1 moves the view one height)
  float clip_near, clip_far;  // ray distance range, measured along each ray
  int32_t projection;         // SDF_CAMERA_*; 0 (a zeroed struct) is the pinhole perspective
  float ortho_half_height;    // orthographic: half the view height in world units
  // Thin lens (perspective and orthographic): 0 radius is a pinhole.
  float aperture_radius;      // world units
  float focus_distance;       // distance of the plane in focus along `forward`
  int32_t aperture_blades;    // 0: a round disk; >= 3: a regular polygon
  float aperture_rotation;    // radians, of the polygon
  float inv_aperture_ratio;   // 1 / anamorphic ratio: the aperture's x is scaled by it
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
  c.projection = SDF_CAMERA_PERSPECTIVE;
  c.ortho_half_height = 1.0f;
  c.aperture_radius = 0.0f;
  c.focus_distance = 10.0f;
  c.aperture_blades = 0;
  c.aperture_rotation = 0.0f;
  c.inv_aperture_ratio = 1.0f;
  return c;
}

// A point of the unit aperture: uniform over the disk of radius 1 (blades
// 0) or over the regular polygon with `blades` corners on the unit circle.
// The polygon is `blades` equal triangles fanned around the centre; u.x
// picks one and is reused inside it. With rotation 0 the first corner pair
// straddles +x (a flat side faces +x), rotation turns it counter-clockwise.
// The anamorphic ratio squeezes x afterwards.
SDF_DEVICE float2 sample_aperture(int32_t blades, float rotation, float inv_ratio, float2 u) {
  float2 p;
  if (blades < 3) {
    p = sample_concentric_disk(u);
  } else {
    float n = float(blades);
    float t = u.x * n;
    float k = fminf(floorf(t), n - 1.0f);
    float2 b = sample_uniform_triangle(make_f2(fminf(t - k, 0.99999994f), u.y));
    float half_angle = SDF_PI / n;
    float a0 = rotation + 2.0f * half_angle * k - half_angle, a1 = a0 + 2.0f * half_angle;
    // Barycentric b.x weights the centre, b.y and 1 - b.x - b.y the two corners.
    float w1 = b.y, w2 = 1.0f - b.x - b.y;
    p = make_f2(w1 * cosf(a0) + w2 * cosf(a1), w1 * sinf(a0) + w2 * sinf(a1));
  }
  p.x *= inv_ratio;
  return p;
}

// Moves a pinhole ray's origin to a point of the lens and aims it at the
// point where the pinhole ray crosses the plane in focus (at focus_distance
// along `forward`), so every lens sample of one film point meets there.
SDF_DEVICE void thin_lens(const SDF_GLOBAL KernelCamera& c, float2 lens, SDF_PRIVATE float3& origin,
                          SDF_PRIVATE float3& dir) {
  float3 f = cam_forward(c);
  float along = dot(dir, f);
  if (!(c.aperture_radius > 0.0f) || !(along > 0.0f)) return;
  float3 focus = origin + dir * (c.focus_distance / along);
  float2 a = sample_aperture(c.aperture_blades, c.aperture_rotation, c.inv_aperture_ratio, lens);
  origin = origin + cam_right(c) * (a.x * c.aperture_radius) + cam_up(c) * (a.y * c.aperture_radius);
  dir = normalize(focus - origin);
}

// The primary ray through pixel (px, py) at sub-pixel offset `jitter` (0.5,
// 0.5 is the pixel centre; a pixel filter may move it outside [0, 1)) and
// lens sample `lens` in [0, 1)^2 (unused by a pinhole).
//
// Perspective: film coordinates at distance 1: x in [-aspect, aspect] * tan,
// y in [-1, 1] * tan, plus the shift (2 tan per image height, since the film
// is 2 tan high). The cone: a pixel subtends 2 tan / height radians at the
// centre of the image, which is the spread; the footprint starts at the
// pinhole with width 0. tmin = near and tmax = far are ray distances, so the
// clip surfaces are spheres around the camera, not planes.
// Orthographic: the same film scaled to ortho_half_height at the camera's
// plane, every ray along `forward`; the cone is a pixel wide and does not spread.
// Equirectangular: longitude -pi..pi left to right (0 at the centre, along
// `forward`, +pi/2 along `right`), latitude pi/2..-pi/2 top to bottom (up is
// `up`); the shift and the lens are ignored; a pixel spans pi / height.
SDF_DEVICE Ray camera_generate_ray(const SDF_GLOBAL KernelCamera& c, int px, int py, int width, int height,
                                   float2 jitter, float2 lens) {
  float inv_h = height > 0 ? 1.0f / float(height) : 1.0f;
  float inv_w = width > 0 ? 1.0f / float(width) : 1.0f;
  if (c.projection == SDF_CAMERA_EQUIRECTANGULAR) {
    float lon = (2.0f * (float(px) + jitter.x) * inv_w - 1.0f) * SDF_PI;
    float lat = (0.5f - (float(py) + jitter.y) * inv_h) * SDF_PI;
    float cl = cosf(lat);
    float3 dir = normalize(cam_forward(c) * (cl * cosf(lon)) + cam_right(c) * (cl * sinf(lon)) + cam_up(c) * sinf(lat));
    Ray ray = make_ray(cam_position(c), dir, c.clip_near, c.clip_far);
    ray.cone_width = 0.0f;
    ray.cone_spread = SDF_PI * inv_h;
    return ray;
  }
  float sx = (2.0f * (float(px) + jitter.x) * inv_w - 1.0f) * c.aspect;  // [-aspect, aspect], left to right
  float sy = 1.0f - 2.0f * (float(py) + jitter.y) * inv_h;               // [1, -1], top to bottom
  if (c.projection == SDF_CAMERA_ORTHOGRAPHIC) {
    float s = c.ortho_half_height;
    float3 origin = cam_position(c) + cam_right(c) * ((sx + 2.0f * c.shift_x) * s) +
                    cam_up(c) * ((sy + 2.0f * c.shift_y) * s);
    float3 dir = cam_forward(c);
    thin_lens(c, lens, origin, dir);
    Ray ray = make_ray(origin, dir, c.clip_near, c.clip_far);
    ray.cone_width = 2.0f * s * inv_h;
    ray.cone_spread = 0.0f;
    return ray;
  }
  float t = c.tan_half_fov_y;
  float fx = (sx + 2.0f * c.shift_x) * t;
  float fy = (sy + 2.0f * c.shift_y) * t;
  float3 origin = cam_position(c);
  float3 dir = normalize(cam_forward(c) + cam_right(c) * fx + cam_up(c) * fy);
  thin_lens(c, lens, origin, dir);
  Ray ray = make_ray(origin, dir, c.clip_near, c.clip_far);
  ray.cone_width = 0.0f;
  ray.cone_spread = 2.0f * t * inv_h;
  return ray;
}

// A pinhole's ray (any lens sample gives the same ray without an aperture).
SDF_DEVICE Ray camera_generate_ray(const SDF_GLOBAL KernelCamera& c, int px, int py, int width, int height,
                                   float2 jitter) {
  return camera_generate_ray(c, px, py, width, height, jitter, make_f2(0.5f, 0.5f));
}
