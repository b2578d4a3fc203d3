// The Embree device's callbacks for marched items (shell pieces, prims,
// prisms) and the per-ray context they read: shared by the accel's own
// scenes (embree_accel.cpp) and the lazily built regions
// (embree_lazy_regions.cpp). Internal to device/cpu.
#pragma once
#include <embree3/rtcore.h>

#include <cstdint>
#include <string>

#include "core/shell_piece.h"
#include "device/cpu/embree_accel.h"
#include "host/device.h"

namespace sdf {

// Intersection context extended with what the callbacks need per ray
// (Embree passes the context pointer through unchanged).
struct TraceContext {
  RTCIntersectContext embree;
  float cone_width, cone_spread;
  TraceCounters* counters;
  RayHSample known;     // the last value of h a piece measured on this ray
  uint32_t skip_flags;  // Ray::skip_flags: prims with these flags are not there for this ray
  // The packed prim of the closest hit a lazy region reported (its Embree
  // hit names the region, not the piece).
  uint32_t region_prim;
  HitHint hint;  // the closest accepted marched hit's (surface_hit.h)
};

// A committed user geometry of `count` primitives over `data` with these
// callbacks; the caller attaches it and releases its reference.
RTCGeometry new_user_geometry(RTCDevice device, unsigned count, void* data, RTCBoundsFunction bounds,
                              RTCIntersectFunctionN intersect, RTCOccludedFunctionN occluded);
// new_user_geometry over data's items (of kind data->item_kind: pieces,
// whole prims or prisms): the contract's intersect_item on each primID's
// item with Embree's hit rules, boxes from GeometryData::box (read during
// the commit).
RTCGeometry new_marched_geometry(RTCDevice device, unsigned count, EmbreeAccel::GeometryData* data);

// Commits the scene; RTC_ERROR_NONE, or the device's error after it (Embree
// keeps one per thread and clears it when read).
RTCError commit_scene(RTCDevice device, RTCScene scene);
// An Embree error as text, e.g. "out of memory (error 4)".
std::string embree_error_text(RTCError err);

// A box of 6 floats (lo xyz, hi xyz) as Embree's bounds.
inline void write_rtc_bounds(const float* b, RTCBounds* o) {
  o->lower_x = b[0];
  o->lower_y = b[1];
  o->lower_z = b[2];
  o->upper_x = b[3];
  o->upper_y = b[4];
  o->upper_z = b[5];
}

}  // namespace sdf
