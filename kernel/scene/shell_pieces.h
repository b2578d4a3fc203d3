// Host construction of the fast path's shell pieces (see core/shell_piece.h):
// one or two per face (its front and back halves), one per edge with a
// non-empty normal wedge and per vertex with a non-empty normal cone, of the
// displaced triangles welded by position.
#pragma once
#include <vector>

#include "core/shell_piece.h"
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

}  // namespace sdf
