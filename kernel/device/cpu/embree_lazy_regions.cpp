#include "device/cpu/embree_lazy_regions.h"

#include <tbb/task_arena.h>

#include <stdexcept>

#include "core/region.h"
#include "device/cpu/embree_callbacks.h"
#include "scene/scene.h"

namespace sdf {

struct EmbreeLazyRegions::Region {
  enum State : int { kUnbuilt, kBuilt, kFailed };
  std::atomic<int> state{kUnbuilt};
  std::mutex mutex;  // held by the one thread that builds
  ShellPieces pieces;
  KernelData kd{};  // the accel's, with this region's pieces
  EmbreeAccel::GeometryData data;
  RTCGeometry geometry = nullptr;  // the pieces as user geometry, in the region's scene and once merged the world's
  RTCScene scene = nullptr;        // traced nested until merged
  Bounds box;  // of the pieces built, tighter than the region's box in the world BVH
};

namespace {

// Whether the ray's [tnear, tfar] meets box (the core's slab test).
bool ray_meets_box(const RTCRay& r, const Bounds& box) {
  const Ray ray = make_ray(make_f3(r.org_x, r.org_y, r.org_z), make_f3(r.dir_x, r.dir_y, r.dir_z), r.tnear, r.tfar);
  float t0 = r.tnear, t1 = r.tfar;
  return !box.empty() && clip_ray_box(ray, box.lo, box.hi, t0, t1);
}

}  // namespace

void lazy_region_bounds(const RTCBoundsFunctionArguments* args) {
  auto* g = static_cast<const EmbreeLazyRegions::LazyGeometry*>(args->geometryUserPtr);
  write_rtc_bounds(&g->self->boxes_[size_t(g->regions[args->primID]) * 6], args->bounds_o);
}

// The region's scene traced with the ray as it is (its tfar the closest hit
// so far); a hit there becomes the region's, with its prim in the context.
void lazy_region_intersect(const RTCIntersectFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;  // only rtcIntersect1 is used
  auto* g = static_cast<const EmbreeLazyRegions::LazyGeometry*>(args->geometryUserPtr);
  const uint32_t r = g->regions[args->primID];
  RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  RTCScene scene = g->self->scene_of(r, rh->ray);
  if (!scene) return;
  const unsigned before = rh->hit.geomID;
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, args->context, rh);
  if (rh->hit.geomID == RTC_INVALID_GEOMETRY_ID) {
    rh->hit.geomID = before;
    return;
  }
  reinterpret_cast<TraceContext*>(args->context)->region_prim = g->self->owner(r, rh->hit.primID);
  rh->hit.geomID = args->geomID;
  rh->hit.primID = args->primID;
}

void lazy_region_occluded(const RTCOccludedFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;
  auto* g = static_cast<const EmbreeLazyRegions::LazyGeometry*>(args->geometryUserPtr);
  RTCRay* ray = reinterpret_cast<RTCRay*>(args->ray);
  RTCScene scene = g->self->scene_of(g->regions[args->primID], *ray);
  if (scene) rtcOccluded1(scene, args->context, ray);
}

EmbreeLazyRegions::EmbreeLazyRegions(RTCDevice device, const KernelData& kd, const ShellPieceRegions& regions,
                                     unsigned lazy_id, unsigned first_region_id)
    : device_(device),
      kd_(kd),
      regions_(regions),
      lazy_id_(lazy_id),
      first_region_id_(first_region_id),
      region_(new Region[regions.region_count()]) {
  boxes_.resize(regions.region_count() * 6);
  for (size_t r = 0; r < regions.region_count(); ++r) regions.region_box(r, &boxes_[r * 6]);
}

EmbreeLazyRegions::~EmbreeLazyRegions() {
  for (size_t r = 0; r < regions_.region_count(); ++r) {
    if (region_[r].scene) rtcReleaseScene(region_[r].scene);
    if (region_[r].geometry) rtcReleaseGeometry(region_[r].geometry);
  }
}

void EmbreeLazyRegions::attach(RTCScene scene) {
  LazyGeometry& lazy = lazy_geometries_.emplace_back();
  lazy.self = this;
  attached_.clear();
  for (size_t r = 0; r < regions_.region_count(); ++r) {
    const int state = region_[r].state.load(std::memory_order_acquire);
    if (state == Region::kUnbuilt) {
      lazy.regions.push_back(uint32_t(r));
    } else if (state == Region::kBuilt) {
      rtcAttachGeometryByID(scene, region_[r].geometry, first_region_id_ + unsigned(r));
      attached_.push_back(uint32_t(r));
    }
  }
  if (lazy.regions.empty()) return;
  RTCGeometry geom = new_user_geometry(device_, unsigned(lazy.regions.size()), &lazy, lazy_region_bounds,
                                       lazy_region_intersect, lazy_region_occluded);
  rtcAttachGeometryByID(scene, geom, lazy_id_);
  rtcReleaseGeometry(geom);
}

void EmbreeLazyRegions::attached_scene_committed() {
  merged_pieces_ = 0;
  for (uint32_t r : attached_) {
    Region& region = region_[r];
    merged_pieces_ += region.pieces.pieces.size();
    // Its rays now go through the world's BVH: its own scene is not traced
    // again (none is in flight, by attach's contract).
    if (region.scene) rtcReleaseScene(region.scene);
    region.scene = nullptr;
  }
  attached_.clear();
}

bool EmbreeLazyRegions::worth_merging() const {
  const size_t built = built_pieces_.load();
  return built > merged_pieces_ + merged_pieces_ / 4;
}

bool EmbreeLazyRegions::hit_prim(unsigned geom_id, unsigned prim_id, const TraceContext& tc, uint32_t& prim) const {
  if (geom_id == lazy_id_) {
    prim = tc.region_prim;
    return true;
  }
  if (geom_id < first_region_id_ || geom_id - first_region_id_ >= regions_.region_count()) return false;
  prim = owner(geom_id - first_region_id_, prim_id);
  return true;
}

RTCScene EmbreeLazyRegions::scene_of(size_t r, const RTCRay& ray) {
  Region& region = region_[r];
  int state = region.state.load(std::memory_order_acquire);
  if (state == Region::kUnbuilt) {
    std::lock_guard<std::mutex> lock(region.mutex);
    if (region.state.load(std::memory_order_relaxed) == Region::kUnbuilt) build(region, r);
    state = region.state.load(std::memory_order_relaxed);
  }
  return state == Region::kBuilt && ray_meets_box(ray, region.box) ? region.scene : nullptr;
}

void EmbreeLazyRegions::build(Region& region, size_t r) {
  try {
    // Isolated: while this thread waits inside the build's parallel loops it
    // takes no other tile, whose rays could come back to this region's lock.
    tbb::this_task_arena::isolate([&] {
      region.pieces = regions_.build_region(r);
      region.kd = kd_;
      region.kd.pieces = region.pieces.pieces.data();
      region.kd.piece_count = uint32_t(region.pieces.pieces.size());
      region.kd.piece_planes = region.pieces.planes.data();
      region.data.kd = &region.kd;
      region.data.item_kind = SDF_BVH_ITEM_PIECE;
      region.data.borrowed_boxes = region.pieces.bounds.data();
      region.data.borrowed_count = region.pieces.pieces.size();
      region.scene = rtcNewScene(device_);
      rtcSetSceneBuildQuality(region.scene, RTC_BUILD_QUALITY_MEDIUM);  // as the accel's own scenes
      region.geometry = new_user_geometry(device_, unsigned(region.data.borrowed_count), &region.data, marched_bounds,
                                          marched_intersect, marched_occluded);
      rtcAttachGeometryByID(region.scene, region.geometry, 0);
      rtcCommitScene(region.scene);
      RTCError err = rtcGetDeviceError(device_);
      if (err != RTC_ERROR_NONE) throw std::runtime_error("Embree error " + std::to_string(int(err)));
    });
    // The union of the boxes: a ray that misses it skips the nested trace.
    // The boxes themselves stay for the world scene's commits (merging).
    const std::vector<float>& b = region.pieces.bounds;
    for (size_t i = 0; i < b.size(); i += 6) {
      region.box.grow(make_f3(b[i], b[i + 1], b[i + 2]));
      region.box.grow(make_f3(b[i + 3], b[i + 4], b[i + 5]));
    }
    piece_bytes_.fetch_add(region.pieces.bytes());
    built_pieces_.fetch_add(region.pieces.pieces.size());
    region.state.store(Region::kBuilt, std::memory_order_release);
  } catch (const std::exception& e) {
    fail(region, r, e.what());
  } catch (...) {
    fail(region, r, "unknown error");
  }
}

void EmbreeLazyRegions::fail(Region& region, size_t r, const char* why) {
  std::lock_guard<std::mutex> lock(failure_mutex_);
  if (failure_.empty()) failure_ = "building shell region " + std::to_string(r) + " on first hit: " + why;
  region.state.store(Region::kFailed, std::memory_order_release);
}

uint32_t EmbreeLazyRegions::owner(size_t r, unsigned piece) const { return region_[r].pieces.pieces[piece].owner; }

void EmbreeLazyRegions::throw_if_failed() const {
  std::lock_guard<std::mutex> lock(failure_mutex_);
  if (!failure_.empty()) throw std::runtime_error("Embree: " + failure_);
}

}  // namespace sdf
