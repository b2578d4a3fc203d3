#include "device/cpu/embree_lazy_regions.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "device/cpu/embree_callbacks.h"

namespace sdf {

struct EmbreeLazyRegions::Region {
  enum State : int { kUnbuilt, kBuilt, kFailed };
  std::atomic<int> state{kUnbuilt};
  std::mutex mutex;  // held by the one thread that builds
  ShellPieces pieces;
  KernelData kd{};  // the accel's, with this region's pieces
  EmbreeAccel::GeometryData data;
  RTCScene scene = nullptr;
  float box[6] = {};  // of the pieces built, tighter than the region's box in the world BVH
};

namespace {

// Whether the ray's [tnear, tfar] meets box (slab test; a zero direction
// component gives infinities that compare correctly).
bool ray_meets_box(const RTCRay& r, const float* box) {
  const float org[3] = {r.org_x, r.org_y, r.org_z}, dir[3] = {r.dir_x, r.dir_y, r.dir_z};
  float t0 = r.tnear, t1 = r.tfar;
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.0f / dir[a];
    float near = (box[a] - org[a]) * inv, far = (box[a + 3] - org[a]) * inv;
    if (near > far) std::swap(near, far);
    if (!(near <= far)) near = -INFINITY, far = INFINITY;  // 0 * inf: the ray lies in the slab's plane
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
  }
  return t0 <= t1;
}

}  // namespace

void lazy_region_bounds(const RTCBoundsFunctionArguments* args) {
  auto* self = static_cast<const EmbreeLazyRegions*>(args->geometryUserPtr);
  const float* b = &self->boxes_[size_t(args->primID) * 6];
  RTCBounds* o = args->bounds_o;
  o->lower_x = b[0];
  o->lower_y = b[1];
  o->lower_z = b[2];
  o->upper_x = b[3];
  o->upper_y = b[4];
  o->upper_z = b[5];
}

// The region's scene traced with the ray as it is (its tfar the closest hit
// so far); a hit there becomes the region's, with its prim in the context.
void lazy_region_intersect(const RTCIntersectFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;  // only rtcIntersect1 is used
  auto* self = static_cast<EmbreeLazyRegions*>(args->geometryUserPtr);
  RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  RTCScene scene = self->scene_of(args->primID, rh->ray);
  if (!scene) return;
  const unsigned before = rh->hit.geomID;
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, args->context, rh);
  if (rh->hit.geomID == RTC_INVALID_GEOMETRY_ID) {
    rh->hit.geomID = before;
    return;
  }
  reinterpret_cast<TraceContext*>(args->context)->region_prim = self->owner(args->primID, rh->hit.primID);
  rh->hit.geomID = args->geomID;
  rh->hit.primID = args->primID;
}

void lazy_region_occluded(const RTCOccludedFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;
  auto* self = static_cast<EmbreeLazyRegions*>(args->geometryUserPtr);
  RTCRay* ray = reinterpret_cast<RTCRay*>(args->ray);
  RTCScene scene = self->scene_of(args->primID, *ray);
  if (scene) rtcOccluded1(scene, args->context, ray);
}

EmbreeLazyRegions::EmbreeLazyRegions(RTCDevice device, const KernelData& kd, const ShellPieceRegions& regions)
    : device_(device), kd_(kd), regions_(regions), region_(new Region[regions.region_count()]) {
  boxes_.resize(regions.region_count() * 6);
  for (size_t r = 0; r < regions.region_count(); ++r) regions.region_box(r, &boxes_[r * 6]);
}

EmbreeLazyRegions::~EmbreeLazyRegions() {
  for (size_t r = 0; r < regions_.region_count(); ++r)
    if (region_[r].scene) rtcReleaseScene(region_[r].scene);
}

void EmbreeLazyRegions::attach(RTCScene scene, unsigned id) {
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(geom, unsigned(regions_.region_count()));
  rtcSetGeometryUserData(geom, this);
  rtcSetGeometryBoundsFunction(geom, lazy_region_bounds, nullptr);
  rtcSetGeometryIntersectFunction(geom, lazy_region_intersect);
  rtcSetGeometryOccludedFunction(geom, lazy_region_occluded);
  rtcCommitGeometry(geom);
  rtcAttachGeometryByID(scene, geom, id);
  rtcReleaseGeometry(geom);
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
      RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
      rtcSetGeometryUserPrimitiveCount(geom, unsigned(region.data.borrowed_count));
      rtcSetGeometryUserData(geom, &region.data);
      rtcSetGeometryBoundsFunction(geom, marched_bounds, nullptr);
      rtcSetGeometryIntersectFunction(geom, marched_intersect);
      rtcSetGeometryOccludedFunction(geom, marched_occluded);
      rtcCommitGeometry(geom);
      rtcAttachGeometryByID(region.scene, geom, 0);
      rtcReleaseGeometry(geom);
      rtcCommitScene(region.scene);
      RTCError err = rtcGetDeviceError(device_);
      if (err != RTC_ERROR_NONE) throw std::runtime_error("Embree error " + std::to_string(int(err)));
    });
    // The boxes were for the commit only: their union stays.
    const std::vector<float>& b = region.pieces.bounds;
    for (int a = 0; a < 3; ++a) {
      region.box[a] = INFINITY;
      region.box[a + 3] = -INFINITY;
    }
    for (size_t i = 0; i < b.size(); i += 6)
      for (int a = 0; a < 3; ++a) {
        region.box[a] = std::min(region.box[a], b[i + a]);
        region.box[a + 3] = std::max(region.box[a + 3], b[i + a + 3]);
      }
    region.data.borrowed_boxes = nullptr;
    region.pieces.bounds.clear();
    region.pieces.bounds.shrink_to_fit();
    piece_bytes_.fetch_add(region.pieces.bytes());
    built_.fetch_add(1);
    region.state.store(Region::kBuilt, std::memory_order_release);
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(failure_mutex_);
    if (failure_.empty()) failure_ = "building shell region " + std::to_string(r) + " on first hit: " + e.what();
    region.state.store(Region::kFailed, std::memory_order_release);
  } catch (...) {
    std::lock_guard<std::mutex> lock(failure_mutex_);
    if (failure_.empty()) failure_ = "building shell region " + std::to_string(r) + " on first hit failed";
    region.state.store(Region::kFailed, std::memory_order_release);
  }
}

uint32_t EmbreeLazyRegions::owner(size_t r, unsigned piece) const { return region_[r].pieces.pieces[piece].owner; }

void EmbreeLazyRegions::throw_if_failed() const {
  std::lock_guard<std::mutex> lock(failure_mutex_);
  if (!failure_.empty()) throw std::runtime_error("Embree: " + failure_);
}

}  // namespace sdf
