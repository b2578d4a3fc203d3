// A brute-force root finder for the union field of a small displaced mesh,
// the tests' independent reference for the marcher:
//
//   F(p) = min_i F_i(p),  F_i(p) = DE_i(p) - r + h(p)   (field_eval, the definition)
//
// sampled on a fixed grid along the ray, the first sign change bisected. It
// uses only the core's distance and displacement evaluation (field_eval),
// never the marcher, ray fields, shell pieces, region clipping or Embree.
//
// Why a grid can be trusted: F is Lipschitz along a unit ray with L = 1 +
// Lip(h) (DE_i is 1-Lipschitz, make_displacement's Lip(h) is proven in
// displacement.h). Between samples a < b with F(a), F(b) > 0 no zero exists
// when F(a) + F(b) > L (b - a); only cells that fail that test are split
// (left first, so the first zero is found first). So the grid step sets the
// cost, not the correctness; cells still undecided at a width of 1e-6 of the
// ray distance are a tangent touch within L * 1e-6 t of zero, and the ray is
// flagged `grazing` (its first zero is not trusted).
//
// Only prims whose bounding sphere (radius grown by r + H and one grid
// step's Lipschitz reach) the ray passes are evaluated, each only on the ray
// interval inside that sphere: elsewhere F_i >= |p - centroid| - R - r - H is
// above L times the step, so it can neither change the sign of F nor fail the
// cell test for a cell of at most one step (see sphere_interval).
//
// grow, grow_per_t: the field tested is F(p(t)) - (grow + grow_per_t t), i.e.
// the surface grown (positive) or shrunk (negative) by a tolerance that
// follows the ray's footprint, such as a fraction of the pixel cone's width.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/field.h"

namespace bruteforce {

struct Root {
  bool hit = false;
  float t = std::numeric_limits<float>::infinity();  // first zero (on its outer side, to 1e-6 t)
  bool grazing = false;  // some cell before t stayed undecided: a tangent touch
  long evaluations = 0;  // field_eval calls
};

class UnionField {
 public:
  // prims: the displaced prims of the scene (all of them are marched). step:
  // the grid spacing along rays, chosen by the caller well below the
  // displacement's feature size (see grid_step).
  UnionField(std::vector<PackedPrimitive> prims, DisplacementParams d, float step)
      : prims_(std::move(prims)), d_(d), step_(step) {
    for (const PackedPrimitive& p : prims_) {
      float3 a = prim_v0(p), b = prim_v1(p), c = prim_v2(p);
      float3 m = (a + b + c) * (1.0f / 3.0f);
      float R = std::max({length(a - m), length(b - m), length(c - m)});
      centres_.push_back(m);
      radii_.push_back(R);
    }
  }

  float lipschitz() const { return 1.0f + d_.lipschitz; }

  // F at p, over every prim (no culling): for spot checks of the culling.
  float eval(float3 p) const {
    float f = std::numeric_limits<float>::infinity();
    for (const PackedPrimitive& prim : prims_) f = std::min(f, field_eval(SDF_DE_TRIANGLE, prim, d_, p));
    return f;
  }

  // First zero of F - (grow + grow_per_t t) on origin + dir t, t in [t0, t1] (dir unit).
  Root first_root(float3 origin, float3 dir, float t0, float t1, float grow = 0.0f, float grow_per_t = 0.0f) const {
    Root out;
    RayScan scan{this, origin, dir, grow, grow_per_t, lipschitz() + std::fabs(grow_per_t), {}, 0};
    // One step's Lipschitz reach beyond r + H and any growth (sphere_interval;
    // a shrunk surface needs none, so t1 may be unbounded there).
    float growth = std::max(grow, 0.0f) + (grow_per_t > 0.0f ? grow_per_t * t1 : 0.0f);
    float reach = d_.offset + d_.bound + growth + scan.L * step_ * 1.01f + 1e-6f;
    float lo = t1, hi = t0;
    for (size_t i = 0; i < prims_.size(); ++i) {
      float ta, tb;
      if (!sphere_interval(origin, dir, centres_[i], radii_[i] + reach, ta, tb)) continue;
      ta = std::max(ta, t0);
      tb = std::min(tb, t1);
      if (ta > tb) continue;
      scan.active.push_back({uint32_t(i), ta, tb});
      lo = std::min(lo, ta);
      hi = std::max(hi, tb);
    }
    if (scan.active.empty()) return out;
    // Outside [lo, hi] every F_i is positive: no zero there.
    Sample a = scan.at(lo);
    if (a.f < 0.0f) {  // inside already at the start: report the start, as a hit
      out.hit = true;
      out.t = lo;
    }
    for (float t = lo; !out.hit && t < hi;) {
      float tb = std::min(t + step_, hi);
      Sample b = scan.at(tb);
      if (b.f < 0.0f) {
        scan.bisect(a, b, out);
        break;
      }
      if (scan.search_cell(a, b, out)) break;
      a = b;
      t = tb;
    }
    out.evaluations = scan.evaluations;
    return out;
  }

 private:
  struct Candidate {
    uint32_t prim;
    float ta, tb;  // the ray interval inside the prim's grown sphere
  };
  struct Sample {
    float t, f;
  };

  // The interval where |origin + dir t - m| <= rho. Outside it, for a point
  // p of the ray, F_i(p) >= DE_i(p) - r - H >= |p - m| - R - r - H, which
  // exceeds the reach beyond R + r + H: one grid step's L times its width.
  static bool sphere_interval(float3 o, float3 dir, float3 m, float rho, float& ta, float& tb) {
    float3 om = o - m;
    float b = dot(om, dir), c = dot(om, om) - rho * rho;
    float disc = b * b - c;
    if (disc < 0.0f) return false;
    float s = std::sqrt(disc);
    ta = -b - s;
    tb = -b + s;
    return true;
  }

  struct RayScan {
    const UnionField* field;
    float3 origin, dir;
    float grow, grow_per_t, L;
    std::vector<Candidate> active;
    long evaluations;

    // min over the prims whose interval holds t; +inf where none does (then
    // every F_i is above the cell test's reach anyway).
    Sample at(float t) {
      float3 p = origin + dir * t;
      float f = std::numeric_limits<float>::infinity();
      for (const Candidate& c : active) {
        if (t < c.ta || t > c.tb) continue;
        f = std::min(f, field_eval(SDF_DE_TRIANGLE, field->prims_[c.prim], field->d_, p));
        evaluations++;
      }
      return {t, f - (grow + grow_per_t * t)};
    }

    // [a, b] with f(a) >= 0 > f(b): bisection to 1e-6 of t (a few float
    // ulps of the position above the float resolution of the evaluation).
    void bisect(Sample a, Sample b, Root& out) {
      while (b.t - a.t > 1e-6f * b.t + 1e-9f) {
        Sample m = at(0.5f * (a.t + b.t));
        if (m.t <= a.t || m.t >= b.t) break;
        (m.f < 0.0f ? b : a) = m;
      }
      out.hit = true;
      out.t = a.t;
    }

    // Whether a zero lies inside the cell [a, b] (both samples >= 0): split
    // every half the Lipschitz test cannot clear, left first.
    bool search_cell(Sample a, Sample b, Root& out, int depth = 0) {
      if (a.f + b.f > L * (b.t - a.t)) return false;  // no zero can fit
      if (b.t - a.t <= 1e-6f * b.t || depth > 40) {
        out.grazing = true;  // a touch within L (b - a) of zero: undecided
        return false;
      }
      Sample m = at(0.5f * (a.t + b.t));
      if (m.f < 0.0f) {
        bisect(a, m, out);
        return true;
      }
      return search_cell(a, m, out, depth + 1) || search_cell(m, b, out, depth + 1);
    }
  };

  std::vector<PackedPrimitive> prims_;
  std::vector<float3> centres_;
  std::vector<float> radii_;
  DisplacementParams d_;
  float step_;
};

// A grid step well below the displacement's feature size. The feature sizes
// (displacement.h): sinxyz has period 2 pi / freq, so a crest is pi / freq
// wide; the noise operators vary on the scale of a cell, 1 / freq, and the
// octaves above the first are finer by lacunarity^k (but weaker by gain^k).
// A step of 1/32 of the finest of those (at most 1/32 of the shell's
// thickness 2 (r + H) where that is thinner) puts tens of samples across
// every bump, so the cell test rarely has to split; correctness rests on the
// cell test, not on this choice.
inline float grid_step(const DisplacementParams& d, float scene_diagonal) {
  float feature = 0.01f * scene_diagonal;
  if (d.op == SDF_OP_SINXYZ) feature = SDF_PI / std::fabs(d.freq);
  if (d.op == SDF_OP_FBM || d.op == SDF_OP_RIDGED || d.op == SDF_OP_CELLS) {
    // The octave whose amplitude gain^k still exceeds 1/8 of the first's.
    float f = std::fabs(d.freq);
    for (int k = 1; d.op != SDF_OP_CELLS && k < d.octaves && std::pow(std::fabs(d.gain), float(k)) > 0.125f; ++k)
      f *= std::fabs(d.lacunarity);
    feature = 1.0f / f;
  }
  float shell = 2.0f * (d.offset + d.bound);
  if (shell > 0.0f) feature = std::min(feature, shell);
  return feature / 32.0f;
}

}  // namespace bruteforce
