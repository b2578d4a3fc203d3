#include "device/cpu/embree_accel.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sdf {
namespace {

// Intersection context extended with what the callbacks need per ray
// (Embree passes the context pointer through unchanged).
struct TraceContext {
  RTCIntersectContext embree;
  float cone_width, cone_spread;
  TraceCounters* counters;
  RayHSample known;     // the last value of h a piece measured on this ray
  uint32_t skip_flags;  // Ray::skip_flags: prims with these flags are not there for this ray
};

// The contract item behind an Embree primID of geometry g.
uint32_t item_of(const EmbreeAccel::GeometryData* g, unsigned prim_id) {
  return make_bvh_item(g->item_kind, g->prim_index.empty() ? uint32_t(prim_id) : g->prim_index[prim_id]);
}

// Native triangles: the intersection filter drops hits on skipped prims.
void visibility_filter(const RTCFilterFunctionNArguments* args) {
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  auto* tc = reinterpret_cast<const TraceContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    uint32_t prim = g->prim_index[RTCHitN_primID(args->hit, args->N, i)];
    if ((g->kd->prims[prim].flags & tc->skip_flags) != 0u) args->valid[i] = 0;
  }
}

Ray ray_from_embree(const RTCRay& r, const TraceContext* tc) {
  Ray ray = make_ray(make_f3(r.org_x, r.org_y, r.org_z), make_f3(r.dir_x, r.dir_y, r.dir_z), r.tnear, r.tfar);
  ray.cone_width = tc->cone_width;
  ray.cone_spread = tc->cone_spread;
  ray.skip_flags = tc->skip_flags;
  return ray;
}

// Embree's hit-reporting rules: only t in (tnear, tfar), then tfar = t and the
// hit record. The normal is computed once for the closest hit, in intersect().
void intersect_callback(const RTCIntersectFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;  // only rtcIntersect1 is used
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  auto* tc = reinterpret_cast<TraceContext*>(args->context);
  RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  TraceCounts counts = make_trace_counts();
  float t;
  bool hit = intersect_item(*g->kd, item_of(g, args->primID), ray_from_embree(rh->ray, tc), false, tc->known, t,
                            counts);
  tc->counters->intersect_calls += counts.calls;
  tc->counters->march_steps += counts.steps;
  if (!hit) return;
  rh->ray.tfar = t;
  rh->hit.Ng_x = 0.0f;
  rh->hit.Ng_y = 0.0f;
  rh->hit.Ng_z = 0.0f;
  rh->hit.u = 0.0f;
  rh->hit.v = 0.0f;
  rh->hit.primID = args->primID;
  rh->hit.geomID = args->geomID;
  rh->hit.instID[0] = args->context->instID[0];
}

// Any hit ends an occlusion query: tfar = -inf.
void occluded_callback(const RTCOccludedFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  auto* tc = reinterpret_cast<TraceContext*>(args->context);
  RTCRay* rr = reinterpret_cast<RTCRay*>(args->ray);
  TraceCounts counts = make_trace_counts();
  float t;
  bool hit = intersect_item(*g->kd, item_of(g, args->primID), ray_from_embree(*rr, tc), true, tc->known, t, counts);
  tc->counters->intersect_calls += counts.calls;
  tc->counters->march_steps += counts.steps;
  if (hit) rr->tfar = -std::numeric_limits<float>::infinity();
}

// User geometry's boxes: the host's item boxes (geometry_items), the same
// the portable BVH is built over.
void item_bounds(const RTCBoundsFunctionArguments* args) {
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  const float* b = &(*g->boxes)[size_t(args->primID) * 6];
  RTCBounds* o = args->bounds_o;
  o->lower_x = b[0];
  o->lower_y = b[1];
  o->lower_z = b[2];
  o->upper_x = b[3];
  o->upper_y = b[4];
  o->upper_z = b[5];
}

// Embree polls this during rtcCommitScene; false aborts the build.
bool build_progress(void* user, double /*fraction*/) { return !static_cast<const BuildMonitor*>(user)->cancelled(); }

bool memory_monitor(void* user, ssize_t bytes, bool /*post*/) {
  static_cast<std::atomic<int64_t>*>(user)->fetch_add(int64_t(bytes));
  return true;
}

void init_context(TraceContext& tc, const Ray& ray, TraceCounters* counters) {
  rtcInitIntersectContext(&tc.embree);
  tc.cone_width = ray.cone_width;
  tc.cone_spread = ray.cone_spread;
  tc.counters = counters;
  tc.known = make_ray_h_sample();
  tc.skip_flags = ray.skip_flags;
}

void init_embree_ray(RTCRay& r, const Ray& ray) {
  r.org_x = ray.origin.x;
  r.org_y = ray.origin.y;
  r.org_z = ray.origin.z;
  r.dir_x = ray.dir.x;
  r.dir_y = ray.dir.y;
  r.dir_z = ray.dir.z;
  r.tnear = ray.tmin;
  r.tfar = ray.tmax;
  r.time = 0.0f;
  r.mask = 0xffffffffu;
  r.id = 0;
  r.flags = 0;
}

}  // namespace

EmbreeAccel::EmbreeAccel(const PackedScene& packed, const KernelGeometry& geometry, BuildMonitor* monitor)
    : packed_(packed) {
  geometry.bind(kd_, packed);
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw std::runtime_error("Embree: cannot create a device (error " +
                                         std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceMemoryMonitorFunction(device_, memory_monitor, &device_bytes_);
  // A throwing constructor runs no destructor: a cancelled or failed build
  // releases the Embree objects here.
  try {
    scene_ = rtcNewScene(device_);
    // Medium, as Cycles without "Use Spatial Splits": high's spatial splits
    // doubled the triangles' build at 991k (1.1-1.2 s against 0.43-0.57 s)
    // for no render time the bench could see; boxes (prisms, pieces) get
    // the same BVH either way (calls per ray equal).
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
    geometries_.reserve(2);
    if (!geometry.marched.empty()) {
      GeometryData data;
      data.kd = &kd_;
      if (!geometry.surface.empty()) {
        data.item_kind = SDF_BVH_ITEM_SURFACE;  // prism i is item i
      } else if (geometry.use_pieces) {
        data.item_kind = SDF_BVH_ITEM_PIECE;
      } else {
        data.item_kind = SDF_BVH_ITEM_PRIM;
        data.prim_index = geometry.marched;
      }
      add_user_geometry(std::move(data), geometry);
    }
    if (!geometry.plain.empty()) add_triangle_geometry(geometry.plain);
    build(monitor);
  } catch (...) {
    if (scene_) rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    scene_ = nullptr;
    device_ = nullptr;
    throw;
  }
}

void EmbreeAccel::build(BuildMonitor* monitor) {
  throw_if_cancelled(monitor);
  enter_phase(monitor, RenderPhase::Bvh);
  if (monitor) rtcSetSceneProgressMonitorFunction(scene_, build_progress, monitor);
  int64_t before_commit = device_bytes_.load();
  rtcCommitScene(scene_);
  RTCError err = rtcGetDeviceError(device_);
  if (err == RTC_ERROR_CANCELLED || build_cancelled(monitor)) throw Cancelled();
  if (err != RTC_ERROR_NONE) throw std::runtime_error("Embree: scene build failed (error " +
                                                      std::to_string(int(err)) + ")");
  bvh_bytes_ = size_t(std::max<int64_t>(0, device_bytes_.load() - before_commit));
  marched_boxes_.clear();  // read by the bounds callback during the commit only
  marched_boxes_.shrink_to_fit();
}

EmbreeAccel::~EmbreeAccel() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

// The marched items as one user geometry: the shell pieces, or whole prims.
void EmbreeAccel::add_user_geometry(GeometryData data, const KernelGeometry& geometry) {
  std::vector<uint32_t> items;
  geometry_items(geometry, packed_, items, marched_boxes_);
  unsigned count = unsigned(!geometry.surface.empty() ? geometry.surface.prisms.size()
                            : geometry.use_pieces   ? geometry.pieces.pieces.size()
                                                    : geometry.marched.size());
  marched_boxes_.resize(size_t(count) * 6);  // the marched items come first; drop the plain triangles' boxes
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
  data.boxes = &marched_boxes_;
  geometries_.push_back(std::move(data));
  rtcSetGeometryUserPrimitiveCount(geom, count);
  rtcSetGeometryUserData(geom, &geometries_.back());
  rtcSetGeometryBoundsFunction(geom, item_bounds, nullptr);
  rtcSetGeometryIntersectFunction(geom, intersect_callback);
  rtcSetGeometryOccludedFunction(geom, occluded_callback);
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene_, geom, unsigned(geometries_.size() - 1));
  rtcReleaseGeometry(geom);
}

void EmbreeAccel::add_triangle_geometry(const std::vector<uint32_t>& prim_ids) {
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  GeometryData data;
  data.kd = &kd_;
  data.item_kind = SDF_BVH_ITEM_TRIANGLE;
  data.prim_index = prim_ids;
  geometries_.push_back(std::move(data));
  // One extra float so Embree's 16-byte loads of the last vertex stay in bounds.
  triangle_vertices_.assign(prim_ids.size() * 9 + 1, 0.0f);
  triangle_indices_.resize(prim_ids.size() * 3);
  for (size_t i = 0; i < prim_ids.size(); ++i) {
    const PackedPrimitive& p = packed_.prims[prim_ids[i]];
    for (int k = 0; k < 3; ++k) {
      triangle_vertices_[i * 9 + 0 + k] = p.v0[k];
      triangle_vertices_[i * 9 + 3 + k] = p.v1[k];
      triangle_vertices_[i * 9 + 6 + k] = p.v2[k];
    }
    for (int k = 0; k < 3; ++k) triangle_indices_[i * 3 + k] = uint32_t(i * 3 + k);
  }
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, triangle_vertices_.data(), 0,
                             3 * sizeof(float), prim_ids.size() * 3);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, triangle_indices_.data(), 0,
                             3 * sizeof(uint32_t), prim_ids.size());
  // Filters only where some prim can be skipped: they cost a call per candidate hit.
  bool any_hidden = false;
  for (uint32_t id : prim_ids)
    any_hidden = any_hidden || (packed_.prims[id].flags & (SDF_PRIM_HIDDEN_CAMERA | SDF_PRIM_NO_SHADOW)) != 0u;
  if (any_hidden) {
    rtcSetGeometryUserData(geom, &geometries_.back());
    rtcSetGeometryIntersectFilterFunction(geom, visibility_filter);
    rtcSetGeometryOccludedFilterFunction(geom, visibility_filter);
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene_, geom, unsigned(geometries_.size() - 1));
  rtcReleaseGeometry(geom);
}

size_t EmbreeAccel::geometry_bytes() const {
  return triangle_vertices_.size() * sizeof(float) + triangle_indices_.size() * sizeof(uint32_t);
}

bool EmbreeAccel::intersect(Ray ray, SurfaceHit& hit, TraceCounters* counters) const {
  TraceContext tc;
  init_context(tc, ray, counters);
  RTCRayHit rh;
  init_embree_ray(rh.ray, ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &tc.embree, &rh);
  counters->rays++;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  const GeometryData& g = geometries_[rh.hit.geomID];
  hit.t = rh.ray.tfar;
  hit.prim = bvh_item_prim(kd_, item_of(&g, rh.hit.primID));
  // Native triangles keep Embree's own normal (user geometry reports 0).
  finish_hit(kd_, ray, make_f3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z), hit);
  return true;
}

bool EmbreeAccel::occluded(Ray ray, TraceCounters* counters) const {
  TraceContext tc;
  init_context(tc, ray, counters);
  RTCRay r;
  init_embree_ray(r, ray);
  rtcOccluded1(scene_, &tc.embree, &r);
  counters->rays++;
  return r.tfar < 0.0f;
}

}  // namespace sdf
