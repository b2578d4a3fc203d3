#include "device/cpu/embree_accel.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "device/cpu/embree_callbacks.h"
#include "device/cpu/embree_lazy_regions.h"

namespace sdf {
namespace {

// The contract's index (of g's item kind) behind an Embree primID of geometry g.
uint32_t index_of(const EmbreeAccel::GeometryData* g, unsigned prim_id) {
  return g->prim_index.empty() ? uint32_t(prim_id) : g->prim_index[prim_id];
}

uint32_t item_of(const EmbreeAccel::GeometryData* g, unsigned prim_id) {
  return make_bvh_item(g->item_kind, index_of(g, prim_id));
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

// The callback's ray as the core takes it. Under an instance Embree hands
// over the object-space ray with the world's distances (its direction not
// unit): it is made unit-length, and len converts its distances back.
// Always inlined: a call would return the Ray through memory on every
// callback.
[[gnu::always_inline]] inline Ray ray_from_embree(const RTCRay& r, const TraceContext* tc, float& len) {
  Ray ray = make_ray(make_f3(r.org_x, r.org_y, r.org_z), make_f3(r.dir_x, r.dir_y, r.dir_z), r.tnear, r.tfar);
  ray.cone_width = tc->cone_width;
  ray.cone_spread = tc->cone_spread;
  ray.skip_flags = tc->skip_flags;
  len = 1.0f;
  if (tc->embree.instID[0] == RTC_INVALID_GEOMETRY_ID) return ray;
  return unit_length_ray(ray, len);
}

// Embree's hit-reporting rules: only t in (tnear, tfar), then tfar = t and the
// hit record. The normal is computed once for the closest hit, in intersect().
// One instantiation per item kind: intersect_item, inlined, keeps only that
// kind's path, and the callback's frame only what that path needs.
template <uint32_t Kind>
void marched_intersect(const RTCIntersectFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;  // only rtcIntersect1 is used
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  auto* tc = reinterpret_cast<TraceContext*>(args->context);
  RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  TraceCounts counts = make_trace_counts();
  float t, len;
  HitHint hint;
  Ray ray = ray_from_embree(rh->ray, tc, len);
  bool hit = intersect_item(*g->kd, make_bvh_item(Kind, index_of(g, args->primID)), ray, false, tc->known, t,
                            hint, counts);
  tc->counters->intersect_calls += counts.calls;
  tc->counters->march_steps += counts.steps;
  if (!hit) return;
  // Each accepted hit is closer than the last (t < tfar): the last hint is the closest's.
  tc->hint = hint;
  rh->ray.tfar = t / len;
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
template <uint32_t Kind>
void marched_occluded(const RTCOccludedFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  auto* tc = reinterpret_cast<TraceContext*>(args->context);
  RTCRay* rr = reinterpret_cast<RTCRay*>(args->ray);
  TraceCounts counts = make_trace_counts();
  float t, len;
  HitHint unused;
  bool hit = intersect_item(*g->kd, make_bvh_item(Kind, index_of(g, args->primID)),
                            ray_from_embree(*rr, tc, len), true, tc->known, t, unused, counts);
  tc->counters->intersect_calls += counts.calls;
  tc->counters->march_steps += counts.steps;
  if (hit) rr->tfar = -std::numeric_limits<float>::infinity();
}

// User geometry's boxes: the host's item boxes (geometry_items), the same
// the portable BVH is built over.
void marched_bounds(const RTCBoundsFunctionArguments* args) {
  auto* g = static_cast<const EmbreeAccel::GeometryData*>(args->geometryUserPtr);
  write_rtc_bounds(g->box(args->primID), args->bounds_o);
}

}  // namespace

RTCGeometry new_user_geometry(RTCDevice device, unsigned count, void* data, RTCBoundsFunction bounds,
                              RTCIntersectFunctionN intersect, RTCOccludedFunctionN occluded) {
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geom, count);
  rtcSetGeometryUserData(geom, data);
  rtcSetGeometryBoundsFunction(geom, bounds, nullptr);
  rtcSetGeometryIntersectFunction(geom, intersect);
  rtcSetGeometryOccludedFunction(geom, occluded);
  rtcCommitGeometry(geom);
  return geom;
}

RTCGeometry new_marched_geometry(RTCDevice device, unsigned count, EmbreeAccel::GeometryData* data) {
  switch (data->item_kind) {
    case SDF_BVH_ITEM_PIECE:
      return new_user_geometry(device, count, data, marched_bounds, marched_intersect<SDF_BVH_ITEM_PIECE>,
                               marched_occluded<SDF_BVH_ITEM_PIECE>);
    case SDF_BVH_ITEM_PRIM:
      return new_user_geometry(device, count, data, marched_bounds, marched_intersect<SDF_BVH_ITEM_PRIM>,
                               marched_occluded<SDF_BVH_ITEM_PRIM>);
    case SDF_BVH_ITEM_SURFACE:
      return new_user_geometry(device, count, data, marched_bounds, marched_intersect<SDF_BVH_ITEM_SURFACE>,
                               marched_occluded<SDF_BVH_ITEM_SURFACE>);
    default:
      throw std::logic_error("Embree: no marched geometry for BVH item kind " +
                             std::to_string(data->item_kind));
  }
}

RTCError commit_scene(RTCDevice device, RTCScene scene) {
  rtcCommitScene(scene);
  return rtcGetDeviceError(device);
}

std::string embree_error_text(RTCError err) {
  static const char* const kNames[] = {"no error",          "unknown error", "invalid argument",
                                       "invalid operation", "out of memory", "unsupported CPU",
                                       "cancelled"};
  const int i = int(err);
  const char* what = i >= 0 && i < int(sizeof kNames / sizeof kNames[0]) ? kNames[i] : "unknown error";
  return std::string(what) + " (error " + std::to_string(i) + ")";
}

namespace {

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
  tc.region_prim = 0;
  tc.hint = make_hit_hint();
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
  if (!device_)
    throw std::runtime_error("Embree: cannot create a device: " +
                             embree_error_text(rtcGetDeviceError(nullptr)));
  rtcSetDeviceMemoryMonitorFunction(device_, memory_monitor, &device_bytes_);
  // A throwing constructor runs no destructor: a cancelled or failed build
  // releases the Embree objects here.
  try {
    throw_if_cancelled(monitor);
    enter_phase(monitor, RenderPhase::Bvh);
    bytes_before_build_ = device_bytes_.load();
    // Every item into its group: the world's, or its instanced mesh's.
    std::vector<uint32_t> items;
    std::vector<float> boxes;
    // Without instances the pieces' or prisms' boxes are read where they
    // are: a copy was 24 bytes a piece of peak memory (38 MB at 991k
    // triangles), and 28 a prism with its item.
    const bool lazy = geometry.lazy_regions != nullptr;
    const bool surface = !geometry.surface.empty();
    const bool borrow_boxes = packed_.instances.empty() && (surface || geometry.use_pieces);
    if (!borrow_boxes) geometry_items(geometry, packed_, items, boxes, /*with_plain=*/false);
    ItemGroup world;
    std::vector<ItemGroup> meshes(packed_.mesh_instanced.size());
    auto group_of = [&](uint32_t prim) -> ItemGroup& {
      const int64_t mesh = packed_.instanced_mesh(prim);
      return mesh < 0 ? world : meshes[size_t(mesh)];
    };
    uint32_t marched_kind = !geometry.surface.empty() ? SDF_BVH_ITEM_SURFACE
                            : geometry.use_pieces     ? SDF_BVH_ITEM_PIECE
                                                      : SDF_BVH_ITEM_PRIM;
    if (packed_.instances.empty()) {
      // No instances: the marched items in order (primID i is item i), their
      // boxes as they are.
      world.marched_boxes = std::move(boxes);
      if (borrow_boxes && surface) {
        world.borrowed_boxes = geometry.surface.boxes.data();
        world.borrowed_count = geometry.surface.prisms.size();
      } else if (borrow_boxes && !lazy) {
        world.borrowed_boxes = geometry.pieces.bounds.data();
        world.borrowed_count = geometry.pieces.pieces.size();
      }
      world.plain = geometry.plain;
      items.clear();
    } else {
      for (uint32_t prim : geometry.plain) group_of(prim).plain.push_back(prim);
    }
    for (size_t i = 0; i < items.size(); ++i) {
      ItemGroup& g = group_of(bvh_item_prim(kd_, items[i]));
      g.marched.push_back(bvh_item_index(items[i]));
      g.marched_boxes.insert(g.marched_boxes.end(), &boxes[i * 6], &boxes[i * 6 + 6]);
    }
    items.clear();
    items.shrink_to_fit();
    boxes.clear();
    boxes.shrink_to_fit();
    mesh_scenes_.assign(meshes.size(), nullptr);
    for (size_t m = 0; m < meshes.size(); ++m) {
      if (meshes[m].marched.empty() && meshes[m].plain.empty()) continue;
      mesh_scenes_[m] = rtcNewScene(device_);
      fill_scene(mesh_scenes_[m], meshes[m], marched_kind);
      commit(mesh_scenes_[m], monitor);
    }
    scene_ = rtcNewScene(device_);
    const size_t first_world_geometry = geometries_.size();
    fill_scene(scene_, world, marched_kind);
    if (lazy) {
      for (size_t id = first_world_geometry; id < geometries_.size(); ++id) world_ids_.push_back(unsigned(id));
      // Its own geomID, then one per region for the merged ones; the regions
      // keep their own GeometryData.
      lazy_geom_id_ = unsigned(geometries_.size());
      geometries_.emplace_back();
      lazy_ = std::make_unique<EmbreeLazyRegions>(device_, kd_, *geometry.lazy_regions, lazy_geom_id_,
                                                  lazy_geom_id_ + 1, geometry.lazy_rule);
      lazy_->attach(scene_);
    }
    add_instances(geometry);
    commit(scene_, monitor);
    if (lazy_) lazy_->attached_scene_committed();
    bvh_bytes_ = size_t(std::max<int64_t>(0, device_bytes_.load() - bytes_before_build_));
    for (GeometryData& g : geometries_) {  // read by the bounds callback during the commits only
      g.boxes.clear();
      g.boxes.shrink_to_fit();
      g.borrowed_boxes = nullptr;
    }
  } catch (...) {
    lazy_.reset();
    if (scene_) rtcReleaseScene(scene_);
    for (RTCScene s : mesh_scenes_)
      if (s) rtcReleaseScene(s);
    rtcReleaseDevice(device_);
    scene_ = nullptr;
    mesh_scenes_.clear();
    device_ = nullptr;
    throw;
  }
}

// A group's marched items as one user geometry, its plain triangles as one
// native triangle geometry.
void EmbreeAccel::fill_scene(RTCScene scene, ItemGroup& group, uint32_t marched_kind) {
  // Medium, as Cycles without "Use Spatial Splits": high's spatial splits
  // doubled the triangles' build at 991k (1.1-1.2 s against 0.43-0.57 s)
  // for no render time the bench could see; boxes (prisms, pieces) get
  // the same BVH either way (calls per ray equal).
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
  if (!group.marched_boxes.empty() || group.borrowed_count > 0) {
    GeometryData data;
    data.kd = &kd_;
    data.item_kind = marched_kind;
    // Item i is primID i (marched empty, or 0, 1, 2 ...): no table needed.
    bool identity = true;
    for (size_t i = 0; i < group.marched.size() && identity; ++i) identity = group.marched[i] == uint32_t(i);
    if (!identity) data.prim_index = std::move(group.marched);
    data.boxes = std::move(group.marched_boxes);
    data.borrowed_boxes = group.borrowed_boxes;
    data.borrowed_count = group.borrowed_count;
    add_user_geometry(scene, std::move(data));
  }
  if (!group.plain.empty()) add_triangle_geometry(scene, group.plain);
}

void EmbreeAccel::commit(RTCScene scene, BuildMonitor* monitor) {
  throw_if_cancelled(monitor);
  if (monitor) rtcSetSceneProgressMonitorFunction(scene, build_progress, monitor);
  const RTCError err = commit_scene(device_, scene);
  if (err == RTC_ERROR_CANCELLED || build_cancelled(monitor)) throw Cancelled();
  if (err != RTC_ERROR_NONE)
    throw std::runtime_error("Embree: scene build failed: " + embree_error_text(err));
}

EmbreeAccel::~EmbreeAccel() {
  if (scene_) rtcReleaseScene(scene_);
  lazy_.reset();  // the regions' scenes, before their device
  for (RTCScene s : mesh_scenes_)
    if (s) rtcReleaseScene(s);
  if (device_) rtcReleaseDevice(device_);
}

void EmbreeAccel::add_user_geometry(RTCScene scene, GeometryData data) {
  unsigned count = unsigned(data.borrowed_boxes ? data.borrowed_count : data.boxes.size() / 6);
  geometries_.push_back(std::move(data));
  RTCGeometry geom = new_marched_geometry(device_, count, &geometries_.back());
  rtcAttachGeometryByID(scene, geom, unsigned(geometries_.size() - 1));
  rtcReleaseGeometry(geom);
}

void EmbreeAccel::add_triangle_geometry(RTCScene scene, const std::vector<uint32_t>& prim_ids) {
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  geometries_.emplace_back();
  GeometryData& data = geometries_.back();
  data.kd = &kd_;
  data.item_kind = SDF_BVH_ITEM_TRIANGLE;
  data.prim_index = prim_ids;
  // One extra float so Embree's 16-byte loads of the last vertex stay in bounds.
  data.vertices.assign(prim_ids.size() * 9 + 1, 0.0f);
  data.indices.resize(prim_ids.size() * 3);
  for (size_t i = 0; i < prim_ids.size(); ++i) {
    const PackedPrimitive& p = packed_.prims[prim_ids[i]];
    for (int k = 0; k < 3; ++k) {
      data.vertices[i * 9 + 0 + k] = p.v0[k];
      data.vertices[i * 9 + 3 + k] = p.v1[k];
      data.vertices[i * 9 + 6 + k] = p.v2[k];
    }
    for (int k = 0; k < 3; ++k) data.indices[i * 3 + k] = uint32_t(i * 3 + k);
  }
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, data.vertices.data(), 0,
                             3 * sizeof(float), prim_ids.size() * 3);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, data.indices.data(), 0,
                             3 * sizeof(uint32_t), prim_ids.size());
  // Filters only where some prim can be skipped: they cost a call per candidate hit.
  bool any_hidden = false;
  for (uint32_t id : prim_ids)
    any_hidden = any_hidden || (packed_.prims[id].flags & (SDF_PRIM_HIDDEN_CAMERA | SDF_PRIM_NO_SHADOW)) != 0u;
  if (any_hidden) {
    rtcSetGeometryUserData(geom, &data);
    rtcSetGeometryIntersectFilterFunction(geom, visibility_filter);
    rtcSetGeometryOccludedFilterFunction(geom, visibility_filter);
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene, geom, unsigned(geometries_.size() - 1));
  rtcReleaseGeometry(geom);
}

// One Embree instance per entry of the instance table, on its mesh's scene;
// their geomIDs follow every other geometry's.
void EmbreeAccel::add_instances(const KernelGeometry& geometry) {
  instance_base_ = uint32_t(geometries_.size());
  for (size_t i = 0; i < geometry.instances.size(); ++i) {
    const KernelInstance& inst = geometry.instances[i];
    if (inst.mesh >= mesh_scenes_.size() || !mesh_scenes_[inst.mesh]) continue;  // nothing to draw
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(geom, mesh_scenes_[inst.mesh]);
    rtcSetGeometryTransform(geom, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, inst.to_world);
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(scene_, geom, instance_base_ + unsigned(i));
    rtcReleaseGeometry(geom);
  }
}

size_t EmbreeAccel::bvh_bytes() const {
  if (!lazy_) return bvh_bytes_;
  return size_t(std::max<int64_t>(0, device_bytes_.load() - bytes_before_build_));
}

// A new world scene: its plain triangles and the lazy regions, the built
// ones merged into its BVH. Between passes no ray is in flight, so the old
// scene and the merged regions' own go at once.
void EmbreeAccel::between_passes() const {
  if (!lazy_ || !lazy_->worth_merging()) return;
  RTCScene merged = rtcNewScene(device_);
  rtcSetSceneBuildQuality(merged, RTC_BUILD_QUALITY_MEDIUM);  // as fill_scene's
  for (unsigned id : world_ids_) rtcAttachGeometryByID(merged, rtcGetGeometry(scene_, id), id);
  lazy_->attach(merged);
  if (commit_scene(device_, merged) != RTC_ERROR_NONE) {
    rtcReleaseScene(merged);  // the nested regions still trace: only slower
    return;
  }
  rtcReleaseScene(scene_);
  scene_ = merged;
  lazy_->attached_scene_committed();
}

size_t EmbreeAccel::lazy_built_regions() const { return lazy_ ? lazy_->built_regions() : 0; }

void EmbreeAccel::throw_if_build_failed() const {
  if (lazy_) lazy_->throw_if_failed();
}

size_t EmbreeAccel::geometry_bytes() const {
  size_t bytes = lazy_ ? lazy_->bytes() : 0;
  for (const GeometryData& g : geometries_) bytes += g.vertices.size() * sizeof(float) + g.indices.size() * sizeof(uint32_t);
  return bytes;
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
  hit.t = rh.ray.tfar;
  if (!lazy_ || !lazy_->hit_prim(rh.hit.geomID, rh.hit.primID, tc, hit.prim))
    hit.prim = bvh_item_prim(kd_, item_of(&geometries_[rh.hit.geomID], rh.hit.primID));
  hit.instance = rh.hit.instID[0] == RTC_INVALID_GEOMETRY_ID ? SDF_NO_INSTANCE : rh.hit.instID[0] - instance_base_;
  hit.hint = tc.hint;  // finish_hit checks it is this prim's
  // Native triangles keep Embree's own normal (user geometry reports 0);
  // under an instance the core's face normal, in the object space it works in.
  float3 ng = hit.instance == SDF_NO_INSTANCE ? make_f3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z) : make_f3(0.0f);
  finish_any_hit(kd_, ray, ng, hit);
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
