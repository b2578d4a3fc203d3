// Host construction of the fast path's shell pieces (see core/shell_piece.h):
// one or two per face (its front and back halves), one per edge with a
// non-empty normal wedge and per vertex with a non-empty normal cone, of the
// displaced triangles welded by position.
#pragma once
#include <cstddef>
#include <memory>
#include <vector>

#include "core/shell_piece.h"
#include "core/primitive.h"
#include "scene/build_monitor.h"

namespace sdf {

struct ShellPieces {
  std::vector<ShellPiece> pieces;
  std::vector<float4> planes;  // half-spaces beyond each piece's inline ones
  std::vector<float> bounds;  // 6 floats per piece: lo xyz, hi xyz
  size_t bytes() const {
    return pieces.size() * sizeof(ShellPiece) + planes.size() * sizeof(float4) + bounds.size() * sizeof(float);
  }
};

// prim_ids: the packed primitives that are marched; every zero of the
// displacement d lies within rho = r + H of the mesh, and each piece is cut
// to the heights where h over its box allows one; margin grows every piece so
// neighbours overlap by float round-off. A face's halves are one two-sided
// piece where its box has no more surface than theirs, or always when
// compact (about half the pieces and BVH: less memory and a faster build,
// slower rays where the bands are tall). monitor (may be null) is polled
// between the topology's steps and every 16 triangles' pieces: throws
// Cancelled once it is set.
ShellPieces build_shell_pieces(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& prim_ids,
                               const DisplacementParams& d, float margin, const BuildMonitor* monitor = nullptr,
                               bool compact = false);

// The same pieces region by region, for a build when it pays (Embree's
// lazy_geometry, device/cpu/embree_lazy_regions.h): a region is kRegionTriangles consecutive triangles along
// the topology's space-filling curve, with the pieces of their faces and of
// the edges and vertices they own. The constructor only orders the
// triangles (the regions and their boxes need no more); the first build
// welds the topology every region's pieces read. build_region is const and
// may run on many threads at once. build_all appends every region in order:
// build_shell_pieces' pieces, in its order. prims must outlive this.
class ShellPieceRegions {
 public:
  static constexpr size_t kRegionTriangles = 4096;
  ShellPieceRegions(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& prim_ids,
                    const DisplacementParams& d, float margin, const BuildMonitor* monitor = nullptr,
                    bool compact = false);
  ~ShellPieceRegions();
  ShellPieceRegions(const ShellPieceRegions&) = delete;
  ShellPieceRegions& operator=(const ShellPieceRegions&) = delete;

  size_t region_count() const;
  // A box (lo xyz, hi xyz) that holds every hit region r's pieces can report,
  // and every hit of its triangles' own fields (primitive_bounds).
  void region_box(size_t r, float box[6]) const;
  // Region r's packed primitives, along the curve.
  void region_prims(size_t r, std::vector<uint32_t>& prims) const;
  // The topology, welded once for all regions (0.5 s at a million triangles):
  // build_region and build_all call it. Thread-safe; a second caller waits
  // for the first. monitor (may be null): throws Cancelled once it is set.
  void weld(const BuildMonitor* monitor = nullptr) const;
  bool welded() const;
  // monitor (may be null) is polled every 16 triangles: a cancelled build
  // returns what it has, for the caller to throw.
  ShellPieces build_region(size_t r, const BuildMonitor* monitor = nullptr) const;
  ShellPieces build_all(const BuildMonitor* monitor = nullptr) const;
  // The order, and once welded the topology and flags, kept for the regions
  // not built yet.
  size_t bytes() const;

 private:
  void triangles_of(size_t r, size_t& first, size_t& end) const;
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace sdf
