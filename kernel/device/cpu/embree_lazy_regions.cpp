#include "device/cpu/embree_lazy_regions.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <stdexcept>

#include "core/bounds.h"
#include "core/region.h"
#include "device/cpu/embree_callbacks.h"
#include "scene/scene.h"

namespace sdf {

struct EmbreeLazyRegions::Region {
  enum State : int { kUnbuilt, kBuilt, kFailed };
  std::atomic<int> state{kUnbuilt};
  std::mutex mutex;  // held by the one thread that builds the pieces
  ShellPieces pieces;
  KernelData kd{};  // the accel's, with this region's pieces
  EmbreeAccel::GeometryData data;
  RTCGeometry geometry = nullptr;  // the pieces as user geometry, in the region's scene and once merged the world's
  RTCScene scene = nullptr;        // traced nested until merged
  Bounds box;  // of the pieces built, tighter than the region's box in the world BVH
  // The coarse tier: the triangles' own prims, until the pieces are merged.
  std::mutex coarse_mutex;  // held while it is built
  std::atomic<bool> coarse_ready{false};
  EmbreeAccel::GeometryData coarse_data;
  RTCScene coarse = nullptr;
  std::atomic<int64_t> coarse_ns{0};  // what its rays have cost there
};

namespace {

// Guesses before anything is measured, in nanoseconds. A region's pieces:
// 10 us a triangle, under what the 991k-triangle Suzanne's took with sinxyz
// large (56 ms a region) and fbm large (231 ms); the weld: that mesh's,
// 0.5 s on 2 cores, about 1 us a triangle of one core.
constexpr int64_t kFirstRegionBuildNs = int64_t(ShellPieceRegions::kRegionTriangles) * 10000;
constexpr int64_t kWeldNsPerTriangle = 1000;
// A region is built once its coarse rays have cost this fraction of its
// build. The coarse tier is far slower per ray than the pieces (fbm large at
// 991k triangles, 320x240: a region's build paid for itself after about a
// thousand rays), so waiting for the whole build's worth (1) made a 16-spp
// render 1.7x the eager one's time; waiting for none would build regions a
// single ray grazes. The weld's gate keeps a first image coarse either way.
constexpr double kBuildPaysAt = 0.25;

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Whether the ray's [tnear, tfar] meets box (the core's slab test).
bool ray_meets_box(const RTCRay& r, const Bounds& box) {
  const Ray ray = make_ray(make_f3(r.org_x, r.org_y, r.org_z), make_f3(r.dir_x, r.dir_y, r.dir_z), r.tnear, r.tfar);
  float t0 = r.tnear, t1 = r.tfar;
  return !box.empty() && clip_ray_box(ray, box.lo, box.hi, t0, t1);
}

// A scene of one user geometry over data's boxes, committed; throws on an
// Embree error. Its geometry goes to *geometry when asked for.
RTCScene commit_marched_scene(RTCDevice device, EmbreeAccel::GeometryData& data, unsigned count,
                              RTCGeometry* geometry, RTCBuildQuality quality = RTC_BUILD_QUALITY_MEDIUM) {
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(scene, quality);
  RTCGeometry geom = new_marched_geometry(device, count, &data);
  rtcAttachGeometryByID(scene, geom, 0);
  if (geometry) *geometry = geom;
  else rtcReleaseGeometry(geom);
  const RTCError err = commit_scene(device, scene);
  if (err != RTC_ERROR_NONE) {
    rtcReleaseScene(scene);
    throw std::runtime_error("scene build failed: " + embree_error_text(err));
  }
  return scene;
}

}  // namespace

void lazy_region_bounds(const RTCBoundsFunctionArguments* args) {
  auto* g = static_cast<const EmbreeLazyRegions::LazyGeometry*>(args->geometryUserPtr);
  write_rtc_bounds(&g->self->boxes_[size_t(g->regions[args->primID]) * 6], args->bounds_o);
}

template <class Trace>
void EmbreeLazyRegions::trace_counted(size_t r, bool coarse, Trace trace) {
  if (!coarse) {
    trace();
    return;
  }
  const int64_t start = now_ns();
  trace();
  const int64_t spent = now_ns() - start;
  region_[r].coarse_ns.fetch_add(spent, std::memory_order_relaxed);
  coarse_ns_.fetch_add(spent, std::memory_order_relaxed);
}

// The region's scene traced with the ray as it is (its tfar the closest hit
// so far); a hit there becomes the region's, with its prim in the context.
void lazy_region_intersect(const RTCIntersectFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;  // only rtcIntersect1 is used
  auto* g = static_cast<const EmbreeLazyRegions::LazyGeometry*>(args->geometryUserPtr);
  const uint32_t r = g->regions[args->primID];
  RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  bool coarse = false;
  RTCScene scene = g->self->scene_of(r, rh->ray, coarse);
  if (!scene) return;
  const unsigned before = rh->hit.geomID;
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  g->self->trace_counted(r, coarse, [&] { rtcIntersect1(scene, args->context, rh); });
  if (rh->hit.geomID == RTC_INVALID_GEOMETRY_ID) {
    rh->hit.geomID = before;
    return;
  }
  reinterpret_cast<TraceContext*>(args->context)->region_prim = g->self->hit_prim_of(r, coarse, rh->hit.primID);
  rh->hit.geomID = args->geomID;
  rh->hit.primID = args->primID;
}

void lazy_region_occluded(const RTCOccludedFunctionNArguments* args) {
  if (args->N != 1 || !args->valid[0]) return;
  auto* g = static_cast<const EmbreeLazyRegions::LazyGeometry*>(args->geometryUserPtr);
  const uint32_t r = g->regions[args->primID];
  RTCRay* ray = reinterpret_cast<RTCRay*>(args->ray);
  bool coarse = false;
  RTCScene scene = g->self->scene_of(r, *ray, coarse);
  if (scene) g->self->trace_counted(r, coarse, [&] { rtcOccluded1(scene, args->context, ray); });
}

EmbreeLazyRegions::EmbreeLazyRegions(RTCDevice device, const KernelData& kd, const ShellPieceRegions& regions,
                                     unsigned lazy_id, unsigned first_region_id, Rule rule)
    : device_(device),
      kd_(kd),
      regions_(regions),
      lazy_id_(lazy_id),
      first_region_id_(first_region_id),
      rule_(rule),
      region_(new Region[regions.region_count()]),
      region_build_ns_(kFirstRegionBuildNs),
      weld_ns_(kWeldNsPerTriangle * int64_t(regions.region_count() * ShellPieceRegions::kRegionTriangles)) {
  boxes_.resize(regions.region_count() * 6);
  tbb::parallel_for(size_t(0), regions.region_count(), [&](size_t r) { regions.region_box(r, &boxes_[r * 6]); });
}

EmbreeLazyRegions::~EmbreeLazyRegions() {
  for (size_t r = 0; r < regions_.region_count(); ++r) {
    if (region_[r].scene) rtcReleaseScene(region_[r].scene);
    if (region_[r].geometry) rtcReleaseGeometry(region_[r].geometry);
    if (region_[r].coarse) rtcReleaseScene(region_[r].coarse);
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
    // Its rays now go through the world's BVH: its own scenes are not traced
    // again (none is in flight, by attach's contract).
    if (region.scene) rtcReleaseScene(region.scene);
    region.scene = nullptr;
    release_coarse(region);
  }
  attached_.clear();
}

void EmbreeLazyRegions::release_coarse(Region& region) {
  if (region.coarse) rtcReleaseScene(region.coarse);
  region.coarse = nullptr;
  bytes_.fetch_sub(region.coarse_data.prim_index.size() * sizeof(uint32_t));
  region.coarse_data.prim_index = std::vector<uint32_t>();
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

RTCScene EmbreeLazyRegions::scene_of(size_t r, const RTCRay& ray, bool& coarse) {
  Region& region = region_[r];
  if (region.state.load(std::memory_order_acquire) == Region::kUnbuilt && pays_to_build(region)) try_build(region, r);
  const int state = region.state.load(std::memory_order_acquire);
  coarse = state == Region::kUnbuilt;
  if (coarse) return coarse_scene(region, r);
  return state == Region::kBuilt && ray_meets_box(ray, region.box) ? region.scene : nullptr;
}

bool EmbreeLazyRegions::pays_to_build(const Region& region) const {
  if (rule_ != Rule::WhenItPays) return rule_ == Rule::OnFirstVisit;
  const double threshold = kBuildPaysAt * double(region_build_ns_.load(std::memory_order_relaxed));
  if (double(region.coarse_ns.load(std::memory_order_relaxed)) < threshold) return false;
  // The first build welds the topology too: once all regions' rays have
  // cost that.
  return regions_.welded() || coarse_ns_.load(std::memory_order_relaxed) >= weld_ns_;
}

void EmbreeLazyRegions::try_build(Region& region, size_t r) {
  // Once it pays, one ray builds while the region's others go on through
  // its coarse tier; the tests' rule waits, so each region builds on its
  // first visit.
  const bool wait = rule_ == Rule::OnFirstVisit;
  std::unique_lock<std::mutex> lock(region.mutex, std::defer_lock);
  std::unique_lock<std::mutex> weld_lock(weld_mutex_, std::defer_lock);
  if (wait) lock.lock();
  else if (!lock.try_lock()) return;
  if (region.state.load(std::memory_order_relaxed) != Region::kUnbuilt) return;
  if (!regions_.welded()) {
    if (wait) weld_lock.lock();
    else if (!weld_lock.try_lock()) return;  // another ray welds: this one stays coarse
  }
  build(region, r);
}

RTCScene EmbreeLazyRegions::coarse_scene(Region& region, size_t r) {
  if (region.coarse_ready.load(std::memory_order_acquire)) return region.coarse;
  std::lock_guard<std::mutex> lock(region.coarse_mutex);
  if (region.coarse_ready.load(std::memory_order_relaxed) || region.state.load() == Region::kFailed)
    return region.coarse;
  try {
    // Isolated, as build(): no other tile's rays come back to this lock.
    tbb::this_task_arena::isolate([&] {
      EmbreeAccel::GeometryData& data = region.coarse_data;
      data.kd = &kd_;
      data.item_kind = SDF_BVH_ITEM_PRIM;
      regions_.region_prims(r, data.prim_index);
      data.boxes.resize(data.prim_index.size() * 6);
      for (size_t i = 0; i < data.prim_index.size(); ++i) {
        float3 lo, hi;
        primitive_bounds(kd_.intersect.de_kind, kd_.prims[data.prim_index[i]], kd_.intersect.disp, lo, hi);
        const float b[6] = {lo.x, lo.y, lo.z, hi.x, hi.y, hi.z};
        std::copy(b, b + 6, &data.boxes[i * 6]);
      }
      // Low quality (Embree's Morton builder): the tier lives for a few
      // rays. Time to first pixel at 991k, two runs of 3: sinxyz large
      // 1.54 / 1.92x against 1.90 / 2.02x at medium, fbm large 1.80 / 2.01x
      // against 2.43 / 2.00x; its BVH 31 MiB against 86.
      region.coarse = commit_marched_scene(device_, data, unsigned(data.prim_index.size()), nullptr,
                                           RTC_BUILD_QUALITY_LOW);
      data.boxes = std::vector<float>();  // read during the commit only
      bytes_.fetch_add(data.prim_index.size() * sizeof(uint32_t));
    });
  } catch (const std::exception& e) {
    fail(region, r, e.what());
    return nullptr;
  } catch (...) {
    fail(region, r, "unknown error");
    return nullptr;
  }
  region.coarse_ready.store(true, std::memory_order_release);
  return region.coarse;
}

void EmbreeLazyRegions::build(Region& region, size_t r) {
  try {
    // Isolated: while this thread waits inside the build's parallel loops it
    // takes no other tile, whose rays could come back to this region's lock.
    tbb::this_task_arena::isolate([&] {
      regions_.weld();  // first (build_region would), so the time below is the region's alone
      const int64_t start = now_ns();
      region.pieces = regions_.build_region(r);
      region.kd = kd_;
      region.kd.pieces = region.pieces.pieces.data();
      region.kd.piece_count = uint32_t(region.pieces.pieces.size());
      region.kd.piece_planes = region.pieces.planes.data();
      region.data.kd = &region.kd;
      region.data.item_kind = SDF_BVH_ITEM_PIECE;
      region.data.borrowed_boxes = region.pieces.bounds.data();
      region.data.borrowed_count = region.pieces.pieces.size();
      region.scene = commit_marched_scene(device_, region.data, unsigned(region.data.borrowed_count), &region.geometry);
      // The next regions' threshold: what this one cost (wall time, as the
      // rays' time is counted).
      region_build_ns_.store(now_ns() - start, std::memory_order_relaxed);
    });
    // The union of the boxes: a ray that misses it skips the nested trace.
    // The boxes themselves stay for the world scene's commits (merging).
    const std::vector<float>& b = region.pieces.bounds;
    for (size_t i = 0; i < b.size(); i += 6) {
      region.box.grow(make_f3(b[i], b[i + 1], b[i + 2]));
      region.box.grow(make_f3(b[i + 3], b[i + 4], b[i + 5]));
    }
    bytes_.fetch_add(region.pieces.bytes());
    built_pieces_.fetch_add(region.pieces.pieces.size());
    built_regions_.fetch_add(1);
    region.state.store(Region::kBuilt, std::memory_order_release);
  } catch (const std::exception& e) {
    fail(region, r, e.what());
  } catch (...) {
    fail(region, r, "unknown error");
  }
}

void EmbreeLazyRegions::fail(Region& region, size_t r, const char* why) {
  std::lock_guard<std::mutex> lock(failure_mutex_);
  if (failure_.empty()) failure_ = "building shell region " + std::to_string(r) + ": " + why;
  region.state.store(Region::kFailed, std::memory_order_release);
}

uint32_t EmbreeLazyRegions::owner(size_t r, unsigned piece) const { return region_[r].pieces.pieces[piece].owner; }

uint32_t EmbreeLazyRegions::hit_prim_of(size_t r, bool coarse, unsigned prim_id) const {
  return coarse ? region_[r].coarse_data.prim_index[prim_id] : owner(r, prim_id);
}

void EmbreeLazyRegions::throw_if_failed() const {
  std::lock_guard<std::mutex> lock(failure_mutex_);
  if (!failure_.empty()) throw std::runtime_error("Embree: " + failure_);
}

}  // namespace sdf
