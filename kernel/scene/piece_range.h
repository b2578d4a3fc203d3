// The range of a displacement over the part of a box that one shell piece
// can reach: what zero_band (shell_pieces.cpp) cuts each piece's heights to.
#pragma once
#include <vector>

#include "core/shell_piece.h"

namespace sdf {

// Cells per axis, at most.
constexpr int kMaxRangeSplit = 6;

// [hmin, hmax] of h over the cells of an m^3 grid on [blo, bhi] (m <= 6; 1:
// the box itself) that piece p may reach: a cell is left out when one of the
// piece's half-spaces (its planes pushed out by `grow`, its slab taken as
// [slab_lo, slab_hi]) holds none of it. A tilted piece fills little of its
// box, and h over the rest would widen its band. Cells share their boundary
// coordinates, so together they cover the box.
void range_near_piece(const DisplacementParams& d, const OctaveTable& octaves, const ShellPiece& p,
                      const std::vector<float4>& more, float slab_lo, float slab_hi, float grow, float3 blo,
                      float3 bhi, int m, float& hmin, float& hmax);

}  // namespace sdf
