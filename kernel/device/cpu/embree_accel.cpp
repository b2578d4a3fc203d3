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
  RayHSample known;  // the last value of h a piece measured on this ray
  uint32_t skip_flags;  // Ray::skip_flags: prims with these flags are not there for this ray
};

// The packed prim behind an Embree primID of geometry g.
uint32_t owner_prim(const EmbreeAccel::GeometryData* g, unsigned prim_id) {
  return g->pieces ? g->pieces->pieces[prim_id].owner : g->prim_index[prim_id];
}

bool skipped(const EmbreeAccel::GeometryData* g, unsigned prim_id, uint32_t skip_flags) {
  return skip_flags != 0u && (g->prims[owner_prim(g, prim_id)].flags & skip_flags) != 0u;
}

// Native triangles: the intersection filter drops hits on skipped prims.
void visibility_filter(const RTCFilterFunctionNArguments* args) {
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  auto* tc = reinterpret_cast<const TraceContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i)
    if (args->valid[i] == -1 && skipped(g, RTCHitN_primID(args->hit, args->N, i), tc->skip_flags))
      args->valid[i] = 0;
}

Ray ray_from_embree(const RTCRay& r, const TraceContext* tc) {
  Ray ray = make_ray(make_f3(r.org_x, r.org_y, r.org_z), make_f3(r.dir_x, r.dir_y, r.dir_z), r.tnear, r.tfar);
  ray.cone_width = tc->cone_width;
  ray.cone_spread = tc->cone_spread;
  return ray;
}

void write_bounds(RTCBounds* b, float3 lo, float3 hi) {
  b->lower_x = lo.x;
  b->lower_y = lo.y;
  b->lower_z = lo.z;
  b->upper_x = hi.x;
  b->upper_y = hi.y;
  b->upper_z = hi.z;
}

// Per-triangle user geometry (the reference strategy and the sphere and box
// estimators): the box from the core, the whole-primitive march.
void triangle_bounds(const RTCBoundsFunctionArguments* args) {
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  float3 lo, hi;
  primitive_bounds(g->params->de_kind, g->prims[g->prim_index[args->primID]], g->params->disp, lo, hi);
  write_bounds(args->bounds_o, lo, hi);
}

MarchResult march_triangle(const EmbreeAccel::GeometryData* g, unsigned prim_id, Ray ray, bool any_hit,
                           RayHSample& /*known*/) {
  IntersectParams ip = *g->params;
  ip.march.any_hit = any_hit;
  return intersect_displaced_primitive(ip, g->prims[g->prim_index[prim_id]], ray);
}

// Shell pieces (the fast path): precomputed boxes, the piece's own march.
void piece_bounds(const RTCBoundsFunctionArguments* args) {
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  const float* b = &g->pieces->bounds[size_t(args->primID) * 6];
  write_bounds(args->bounds_o, make_f3(b[0], b[1], b[2]), make_f3(b[3], b[4], b[5]));
}

MarchResult march_piece(const EmbreeAccel::GeometryData* g, unsigned prim_id, Ray ray, bool any_hit,
                        RayHSample& known) {
  const IntersectParams& ip = *g->params;
  MarchSettings ms = ip.march;
  ms.any_hit = any_hit;
  return intersect_shell_piece(ip.de_kind, ip.disp, g->octaves, ms, g->prims, g->pieces->pieces[prim_id],
                               g->pieces->planes.data(), ray, known);
}

// any_hit: occlusion queries take the first bracketed zero unrefined;
// known: carried from piece to piece along the ray (shell_piece.h).
using MarchFn = MarchResult (*)(const EmbreeAccel::GeometryData*, unsigned, Ray, bool any_hit, RayHSample& known);

// Embree's hit-reporting rules: only t in (tnear, tfar), then tfar = t and the
// hit record. The normal is computed once for the closest hit, in intersect().
template <MarchFn March>
void intersect_callback(const RTCIntersectFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;  // only rtcIntersect1 is used
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  auto* tc = reinterpret_cast<TraceContext*>(args->context);
  if (skipped(g, args->primID, tc->skip_flags)) return;
  RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  MarchResult r = March(g, args->primID, ray_from_embree(rh->ray, tc), false, tc->known);
  tc->counters->intersect_calls++;
  tc->counters->march_steps += uint64_t(r.steps);
  if (!r.hit) return;
  rh->ray.tfar = r.t;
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
template <MarchFn March>
void occluded_callback(const RTCOccludedFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  auto* tc = reinterpret_cast<TraceContext*>(args->context);
  if (skipped(g, args->primID, tc->skip_flags)) return;
  RTCRay* rr = reinterpret_cast<RTCRay*>(args->ray);
  MarchResult r = March(g, args->primID, ray_from_embree(*rr, tc), true, tc->known);
  tc->counters->intersect_calls++;
  tc->counters->march_steps += uint64_t(r.steps);
  if (r.hit) rr->tfar = -std::numeric_limits<float>::infinity();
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
  tc.known.t = 0.0f;
  tc.known.h = 0.0f;
  tc.known.valid = 0;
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

MarchSettings default_march_settings(const Bounds& bounds, const DisplacementParams& d, int strategy) {
  MarchSettings ms;
  ms.step_rate = make_shell_params(d).step_rate;
  float magnitude = std::max(max_component(abs(bounds.lo)), max_component(abs(bounds.hi)));
  // Below this the float positions themselves are uncertain.
  ms.abs_eps = 1e-6f * bounds.diagonal() + 4e-7f * magnitude;
  ms.cone_fraction = 0.1f;  // of the pixel footprint
  ms.relax = strategy == SDF_STRATEGY_FAST ? 1.6f : 1.0f;
  ms.max_steps = 1024;
  ms.any_hit = 0;
  return ms;
}

EmbreeAccel::EmbreeAccel(const PackedScene& packed, RenderMode mode, const IntersectParams& params,
                         BuildMonitor* monitor)
    : packed_(packed), mode_(mode), params_(params), monitor_(monitor), octaves_(make_octave_table(params.disp)) {
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw std::runtime_error("Embree: cannot create a device (error " +
                                         std::to_string(int(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceMemoryMonitorFunction(device_, memory_monitor, &device_bytes_);
  // A throwing constructor runs no destructor: a cancelled or failed build
  // releases the Embree objects here.
  try {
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
  const PackedScene& packed = packed_;
  const IntersectParams& params = params_;
  RenderMode mode = mode_;
  scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);

  std::vector<uint32_t> displaced, plain;
  for (uint32_t i = 0; i < packed.prims.size(); ++i) {
    bool march = mode == RenderMode::Sdf && prim_displaced(packed.prims[i]);
    (march ? displaced : plain).push_back(i);
  }
  geometries_.reserve(2);
  // The fast path marches the shell pieces; the bare triangle (r = 0, h = 0)
  // keeps its closed form per triangle.
  bool use_pieces = params.strategy == SDF_STRATEGY_FAST && params.de_kind == SDF_DE_TRIANGLE &&
                    !field_is_bare_triangle(params);
  if (!displaced.empty()) {
    if (use_pieces) add_piece_geometry(displaced);
    else add_user_geometry(displaced);
  }
  if (!plain.empty()) add_triangle_geometry(plain);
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
}

EmbreeAccel::~EmbreeAccel() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

// One displaced user geometry of `count` primitives with its callbacks.
void EmbreeAccel::attach_user_geometry(GeometryData data, unsigned count, RTCBoundsFunction bounds,
                                       RTCIntersectFunctionN intersect, RTCOccludedFunctionN occluded) {
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
  geometries_.push_back(std::move(data));
  geometry_displaced_.push_back(true);
  rtcSetGeometryUserPrimitiveCount(geom, count);
  rtcSetGeometryUserData(geom, &geometries_.back());
  rtcSetGeometryBoundsFunction(geom, bounds, nullptr);
  rtcSetGeometryIntersectFunction(geom, intersect);
  rtcSetGeometryOccludedFunction(geom, occluded);
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene_, geom, unsigned(geometries_.size() - 1));
  rtcReleaseGeometry(geom);
}

void EmbreeAccel::add_user_geometry(const std::vector<uint32_t>& prim_ids) {
  attach_user_geometry(GeometryData{packed_.prims.data(), prim_ids, &params_}, unsigned(prim_ids.size()),
                       triangle_bounds, intersect_callback<march_triangle>, occluded_callback<march_triangle>);
}

void EmbreeAccel::add_piece_geometry(const std::vector<uint32_t>& prim_ids) {
  enter_phase(monitor_, RenderPhase::ShellPieces);
  pieces_ = build_shell_pieces(packed_.prims, prim_ids, params_.disp, shell_piece_margin(params_.march), monitor_);
  GeometryData data;
  data.prims = packed_.prims.data();
  data.params = &params_;
  data.pieces = &pieces_;
  data.octaves = &octaves_;
  attach_user_geometry(std::move(data), unsigned(pieces_.pieces.size()), piece_bounds, intersect_callback<march_piece>,
                       occluded_callback<march_piece>);
}

void EmbreeAccel::add_triangle_geometry(const std::vector<uint32_t>& prim_ids) {
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  geometries_.push_back(GeometryData{packed_.prims.data(), prim_ids, &params_});
  geometry_displaced_.push_back(false);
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

size_t EmbreeAccel::primitive_bytes() const {
  return packed_.prims.size() * sizeof(PackedPrimitive) + triangle_vertices_.size() * sizeof(float) +
         triangle_indices_.size() * sizeof(uint32_t) + pieces_.bytes();
}

float EmbreeAccel::hit_epsilon(float3 p, float t, Ray ray, bool displaced) const {
  float eps = 16.0f * params_.march.abs_eps + 4e-7f * max_component(abs(p));
  if (displaced) eps += 2.0f * march_tolerance(ray, params_.march, t);
  return eps;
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
  hit.prim = g.pieces ? g.pieces->pieces[rh.hit.primID].owner : g.prim_index[rh.hit.primID];
  bool displaced = geometry_displaced_[rh.hit.geomID];
  hit.grad_h = make_f3(0.0f);
  hit.ng = displaced ? displaced_hit_normal(params_, packed_.prims[hit.prim], ray_at(ray, hit.t), hit.grad_h)
                     : normalize(make_f3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
  hit.eps = hit_epsilon(ray_at(ray, hit.t), hit.t, ray, displaced);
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

float3 EmbreeAccel::shading_normal(const SurfaceHit& hit, float3 p) const {
  const PackedPrimitive& prim = packed_.prims[hit.prim];
  bool displaced = mode_ == RenderMode::Sdf && prim_displaced(prim);
  if (displaced) return field_shading_normal(params_.de_kind, prim, p, hit.ng, hit.grad_h);
  if (!prim_has_normals(prim)) return hit.ng;
  // Plain triangle: interpolate the vertex normals at the hit's barycentrics.
  TriangleClosest c = triangle_closest_point(p, prim_v0(prim), prim_v1(prim), prim_v2(prim));
  float3 n = decode_octahedral(prim.n0) * c.wa + decode_octahedral(prim.n1) * c.wb +
             decode_octahedral(prim.n2) * c.wc;
  if (!(dot(n, n) > 1e-12f)) return hit.ng;
  n = normalize(n);
  return dot(n, hit.ng) >= 0.0f ? n : -n;
}

}  // namespace sdf
