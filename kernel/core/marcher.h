// Sphere tracing of one primitive's field along a ray interval. Steps are
// the safe radius F / rate (ray_field.h; never past a zero), at least the
// footprint tolerance (so grazing rays terminate), and every hit is a
// bracketed sign change refined by regula falsi: the hit lies on the exact
// surface, never on a near miss.
#pragma once
#include "ray_field.h"

struct MarchSettings {
  float step_rate;      // 1 + Lip(h), the field's Lipschitz constant (ShellParams::step_rate)
  float abs_eps;        // smallest step and finest root precision (world units)
  float cone_fraction;  // tolerance = cone_fraction * ray footprint width
  float relax;          // over-relaxation factor omega in [1, 2) (Keinert et al. 2014); 1 = plain
  int max_steps;
  int any_hit;          // occlusion queries: any bracketed zero will do, no refinement
};

struct MarchResult {
  float t;      // on the outer side of the root (F >= 0 there for rays that start outside)
  float t_err;  // width of the final bracket
  int steps;    // field evaluations
  bool hit;
  float h_t, h;  // h at ray distance h_t: the march's last step (valid when steps > 0)
};

// No hit, nothing evaluated.
SDF_DEVICE MarchResult march_miss(float tmax) {
  MarchResult miss;
  miss.t = tmax;
  miss.t_err = 0.0f;
  miss.steps = 0;
  miss.hit = false;
  miss.h_t = 0.0f;
  miss.h = 0.0f;
  return miss;
}

SDF_DEVICE float march_tolerance(Ray ray, const SDF_PRIVATE MarchSettings& ms, float t) {
  return max_f(ms.abs_eps, ms.cone_fraction * (ray.cone_width + ray.cone_spread * t));
}

// Reports the root bracketed by [ta, tb], where fa = s F(ta) >= 0 > fb = s F(tb),
// refined unless only occlusion is asked: to a hundredth of the pixel
// footprint (a tenth of the tolerance), never coarser than the footprint
// allows nor finer than abs_eps.
SDF_DEVICE void march_refine(const SDF_PRIVATE RayField& rf, Ray ray, float s, float ta, float fa, float tb,
                             float fb, const SDF_PRIVATE MarchSettings& ms, SDF_PRIVATE MarchResult& result) {
  float precision = max_f(ms.abs_eps, 0.1f * march_tolerance(ray, ms, ta));
  for (int i = 0; i < 40 && tb - ta > precision && !ms.any_hit; ++i) {
    // Regula falsi guarded towards the middle, so each step shrinks the bracket.
    float w = clamp(fa / (fa - fb), 0.1f, 0.9f);
    float tm = ta + (tb - ta) * w;
    float fm = s * ray_field_eval(rf, ray, tm);
    result.steps++;
    if (fm >= 0.0f) {
      ta = tm;
      fa = fm;
    } else {
      tb = tm;
      fb = fm;
    }
  }
  result.t = ta;
  result.t_err = tb - ta;
  result.hit = true;
}

// Whether F (made positive by the caller: fa, fb >= 0) may reach zero
// between samples at ta < tb with slopes sa, sb (ray_field_eval_slope): the
// safe radius ahead of ta and the one behind tb leave a gap. With the slopes
// (ray_field.h), a ray heading into the surface is cleared where the plain
// Lipschitz bound, fa + fb <= L (tb - ta), was not.
SDF_DEVICE bool may_dip(const SDF_PRIVATE RayField& rf, const SDF_PRIVATE StepRates& rates, float ta, float fa,
                        float sa, float tb, float fb, float sb) {
  return forward_radius(rf, rates, ta, fa, sa) + backward_radius(rf, rates, tb, fb, sb) <= tb - ta;
}

#define SDF_DIP_DEPTH 16
#define SDF_DIP_BUDGET 32

// A sample of s F on the ray, with the slope of the feature distance there.
struct MarchSample {
  float t, f, slope;
};

// The first point of [a.t, c.t] (sampled at a, b, c in order, values s F >= 0)
// where s F < 0, found by bisection that drops every sub-interval may_dip
// clears: a sliver of the solid thinner than a step. A minimum within 0.01
// abs_eps of zero is a touch of a zero-thickness sheet, reported as a hit
// there. Depth-first, left first: the pending right halves are contiguous, so
// only their right ends are kept.
SDF_DEVICE bool march_find_dip(const SDF_PRIVATE RayField& rf, Ray ray, const SDF_PRIVATE StepRates& rates,
                               MarchSample a, MarchSample b, MarchSample c,
                               const SDF_PRIVATE MarchSettings& ms, SDF_PRIVATE MarchResult& result) {
  float s = rates.s;
  MarchSample stack[SDF_DIP_DEPTH];
  int depth = 0;
  stack[depth++] = c;
  for (int budget = SDF_DIP_BUDGET; budget > 0;) {
    if (b.t - a.t > ms.abs_eps && may_dip(rf, rates, a.t, a.f, a.slope, b.t, b.f, b.slope)) {
      MarchSample m;
      float h;
      m.t = 0.5f * (a.t + b.t);
      m.f = s * ray_field_eval_slope(rf, ray, m.t, m.slope, h);
      result.steps++;
      budget--;
      if (m.f < 0.0f) {
        march_refine(rf, ray, s, a.t, a.f, m.t, m.f, ms, result);
        return true;
      }
      if (m.f <= 0.01f * ms.abs_eps) {
        result.t = m.t;
        result.t_err = b.t - a.t;
        result.hit = true;
        return true;
      }
      if (depth < SDF_DIP_DEPTH) {
        stack[depth++] = b;
        b = m;
        continue;
      }
    }
    // [a, b] is clear (or cannot be split further): go on with the next one.
    if (depth == 0) break;
    a = b;
    b = stack[--depth];
  }
  return false;
}

// First zero of the field in [t0, t1]. The caller clips [t0, t1] to the
// region that holds the primitive's zero set and to the ray's closest hit.
SDF_DEVICE MarchResult march_ray_field(const SDF_PRIVATE RayField& rf, Ray ray, float t0, float t1,
                                       const SDF_PRIVATE MarchSettings& ms) {
  MarchResult result;
  result.t = t1;
  result.t_err = 0.0f;
  result.steps = 1;
  result.hit = false;
  float t = t0, slope;
  float f = ray_field_eval_slope(rf, ray, t, slope, result.h);
  result.h_t = t;
  if (f == 0.0f) {
    result.t = t;
    result.hit = true;
    return result;
  }
  // A ray that starts inside the solid (F < 0) looks for the way out.
  float s = f < 0.0f ? -1.0f : 1.0f;
  StepRates rates = make_step_rates(rf, s, ms.step_rate);
  float omega = ms.relax;
  float t_prev = t, f_prev = f, slope_prev = slope, radius_prev = forward_radius(rf, rates, t, s * f, slope);
  while (result.steps < ms.max_steps) {
    float radius = forward_radius(rf, rates, t, s * f, slope);  // no zero closer ahead
    // Over-relaxation is kept only while consecutive safe intervals overlap;
    // otherwise step back and go on unrelaxed, so no zero can be skipped.
    if (omega > 1.0f && t > t_prev && radius_prev + backward_radius(rf, rates, t, s * f, slope) < t - t_prev) {
      t = t_prev;
      f = f_prev;
      slope = slope_prev;
      radius = radius_prev;
      omega = 1.0f;
    }
    // No zero within the safe radius: when it reaches the end, so does the
    // march, without evaluating there (most calls end this way).
    if (t >= t1 || t + radius >= t1) return result;
    // A ray that grazes the surface crawls at steps ~ F / L. After a while
    // the smallest step doubles every 32 steps: a sign change is still
    // bracketed and a thin sliver still caught by the dip search below.
    float tol = march_tolerance(ray, ms, t);
    if (result.steps > 384) tol *= exp2f(float(result.steps - 384) * (1.0f / 32.0f));
    bool min_step = radius * omega < tol;
    float step = min_step ? tol : radius * omega;
    t_prev = t;
    f_prev = f;
    slope_prev = slope;
    radius_prev = radius;
    t = min_f(t + step, t1);
    f = ray_field_eval_slope(rf, ray, t, slope, result.h);
    result.h_t = t;
    result.steps++;
    if (s * f < 0.0f) {
      if (omega > 1.0f) {
        // A relaxed step may have passed more than one zero: redo it plainly.
        t = t_prev;
        f = f_prev;
        slope = slope_prev;
        omega = 1.0f;
        continue;
      }
      march_refine(rf, ray, s, t_prev, s * f_prev, t, s * f, ms, result);
      return result;
    }
    // A minimum step can pass over a sliver of the solid thinner than the
    // step (where the shell pinches, or a grazing ray): search it unless
    // may_dip clears it (with the slopes it clears most; with the plain
    // Lipschitz bound the dip search was a fifth of the evaluations in the
    // small cases). Every other step is safe by construction.
    if (min_step && may_dip(rf, rates, t_prev, s * f_prev, slope_prev, t, s * f, slope)) {
      MarchSample a = {t_prev, s * f_prev, slope_prev}, c = {t, s * f, slope}, m;
      float h;
      m.t = 0.5f * (t_prev + t);
      m.f = s * ray_field_eval_slope(rf, ray, m.t, m.slope, h);
      result.steps++;
      if (m.f < 0.0f) {
        march_refine(rf, ray, s, a.t, a.f, m.t, m.f, ms, result);
        return result;
      }
      if (march_find_dip(rf, ray, rates, a, m, c, ms, result)) return result;
    }
  }
  return result;  // step cap: no hit reported
}

// The whole primitive's field (no core): the reference strategy, the sphere
// and box estimators, and the tests.
SDF_DEVICE MarchResult march_primitive(int de_kind, const SDF_GLOBAL PackedPrimitive& prim,
                                       const SDF_PRIVATE DisplacementParams& d, Ray ray, float t0, float t1,
                                       const SDF_PRIVATE MarchSettings& ms) {
  RayField rf = make_ray_field(de_kind, &prim, d);
  return march_ray_field(rf, ray, t0, t1, ms);
}
