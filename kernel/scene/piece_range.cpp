#include "scene/piece_range.h"

#include <algorithm>

namespace sdf {
namespace {

// Which cells of the grid (cut[axis][0..m] per axis) the piece's half-spaces
// n.x <= c may all reach. The smallest n.x over a cell is a sum of one term
// per axis, so the terms are tabled once per grid, not recomputed per cell.
class CellCull {
 public:
  CellCull(const ShellPiece& p, const std::vector<float4>& more, float slab_lo, float slab_hi, float grow,
           const float (*cut)[kMaxRangeSplit + 1], int m)
      : m_(m) {
    float4 s = p.planes[0];
    add(make_f3(s.x, s.y, s.z), s.w + slab_hi, cut);
    add(make_f3(-s.x, -s.y, -s.z), -(s.w + slab_lo), cut);
    for (uint32_t i = 1; i < p.plane_count; ++i) {
      float4 pl = piece_plane(p, more.data(), i);
      add(make_f3(pl.x, pl.y, pl.z), pl.w + grow, cut);
    }
  }
  bool may_meet(int i, int j, int k) const {
    for (int q = 0; q < count_; ++q)
      if (low_[q][0][i] + low_[q][1][j] + low_[q][2][k] > bound_[q]) return false;
    return true;
  }

 private:
  static constexpr int kMaxPlanes = 16;
  // Half-spaces beyond kMaxPlanes are left out: fewer cells culled, still sound.
  void add(float3 n, float c, const float (*cut)[kMaxRangeSplit + 1]) {
    if (count_ == kMaxPlanes) return;
    for (int axis = 0; axis < 3; ++axis) {
      float na = (&n.x)[axis];
      for (int i = 0; i < m_; ++i) low_[count_][axis][i] = std::min(na * cut[axis][i], na * cut[axis][i + 1]);
    }
    bound_[count_++] = c;
  }
  int m_, count_ = 0;
  float low_[kMaxPlanes][3][kMaxRangeSplit];
  float bound_[kMaxPlanes];
};

}  // namespace

void range_near_piece(const DisplacementParams& d, const OctaveTable& octaves, const ShellPiece& p,
                      const std::vector<float4>& more, float slab_lo, float slab_hi, float grow, float3 blo,
                      float3 bhi, int m, float& hmin, float& hmax) {
  if (m <= 1 || m > kMaxRangeSplit) {
    displacement_range_with(d, &octaves, blo, bhi, hmin, hmax);
    return;
  }
  float cut[3][kMaxRangeSplit + 1];
  for (int axis = 0; axis < 3; ++axis) {
    float l = (&blo.x)[axis], h = (&bhi.x)[axis];
    for (int i = 0; i <= m; ++i) cut[axis][i] = i == m ? h : l + (h - l) * (float(i) / float(m));
  }
  // sinxyz is a product of one sine per axis: each axis's m ranges serve
  // every cell in its row.
  bool sines = d.op == SDF_OP_SINXYZ;
  float sin_lo[3][kMaxRangeSplit], sin_hi[3][kMaxRangeSplit];
  if (sines)
    for (int axis = 0; axis < 3; ++axis)
      for (int i = 0; i < m; ++i)
        sin_axis_range(d.freq, cut[axis][i], cut[axis][i + 1], sin_lo[axis][i], sin_hi[axis][i]);
  CellCull cull(p, more, slab_lo, slab_hi, grow, cut, m);
  hmin = SDF_FLT_MAX;
  hmax = -SDF_FLT_MAX;
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        if (!cull.may_meet(i, j, k)) continue;
        float l, u;
        if (sines) {
          float tl, th, a, z;
          interval_mul(sin_lo[0][i], sin_hi[0][i], sin_lo[1][j], sin_hi[1][j], tl, th);
          interval_mul(tl, th, sin_lo[2][k], sin_hi[2][k], a, z);
          displacement_scale_range(d, a, z, l, u);
        } else {
          float3 clo = make_f3(cut[0][i], cut[1][j], cut[2][k]);
          float3 chi = make_f3(cut[0][i + 1], cut[1][j + 1], cut[2][k + 1]);
          displacement_range_with(d, &octaves, clo, chi, l, u);
        }
        hmin = std::min(hmin, l);
        hmax = std::max(hmax, u);
      }
  if (hmin > hmax) displacement_range_with(d, &octaves, blo, bhi, hmin, hmax);  // float trouble: the whole box
}

}  // namespace sdf
