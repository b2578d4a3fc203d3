// Displacement operators h(p), evaluated at the world-space point during the
// march, with their proven amplitude bound H = sup|h| and Lipschitz constant
// Lip(h). The surface of primitive i is the zero set of DE_i(p) - r + h(p): it
// lies r - h(p) from the base shape, so a NEGATIVE h raises the surface.
//
// Frequencies: `freq` is in radians per world unit for sinxyz (iq's operator,
// period 2 pi / freq) and in noise cells per world unit for the noise-based
// operators (feature size about 1 / freq).
//
// Every operator is normalised so that |h| <= |scale| = H; displacement_eval
// also clamps to [-H, H] so the bound survives float rounding.
#pragma once
#include "noise.h"
#include "sin_lanes.h"

enum DisplacementOp {
  SDF_OP_NONE = 0,
  SDF_OP_SINXYZ = 1,  // scale sin(f x) sin(f y) sin(f z)
  SDF_OP_FBM = 2,     // fractal sum of gradient noise octaves
  SDF_OP_CELLS = 3,   // cellular (Worley F1): dimples at the features, creases between cells
  SDF_OP_RIDGED = 4,  // fractal sum of 2|n| - 1: sharp raised ridges along the noise zero sets
  SDF_OP_COUNT = 5
};

#define SDF_MAX_OCTAVES 16

struct DisplacementParams {
  int op;            // DisplacementOp
  float scale;       // amplitude: |h| <= |scale|
  float freq;        // radians (sinxyz) or noise cells (the rest) per world unit
  int octaves;       // fbm, ridged: 1..16
  float lacunarity;  // fbm, ridged: frequency ratio between octaves (default 2)
  float gain;        // fbm, ridged: amplitude ratio between octaves (default 0.5)
  float offset;      // shell offset r (make_displacement resolves r < 0 to H)
  float bound;       // H, filled by make_displacement
  float lipschitz;   // Lip(h), filled by make_displacement
  uint32_t seed;     // noise lattice seed
};

// --- shared octave bookkeeping -----------------------------------------------------

SDF_DEVICE int displacement_octaves(const SDF_PRIVATE DisplacementParams& d) {
  return d.octaves < 1 ? 1 : (d.octaves > SDF_MAX_OCTAVES ? SDF_MAX_OCTAVES : d.octaves);
}

// Octave k: amplitude w_k = gain^k, frequency f_k = freq lacunarity^k, its own
// seed and a hashed lattice shift, so the octaves' zeros (every noise lattice
// point is a zero) do not line up at the origin. Shifts and seeds do not change
// any bound.
SDF_DEVICE uint32_t octave_seed(uint32_t seed, int k) { return seed + uint32_t(k) * 0x632be5abu; }
SDF_DEVICE float3 octave_shift(uint32_t seed, int k) {
  uint32_t h = noise_hash_u32(octave_seed(seed, k) ^ 0xa511e9b3u);
  return cell_jitter(h) * 64.0f;
}

// The per-octave constants, made once per render so that an evaluation
// hashes only the noise cells' corners and forms no per-octave products:
// f_k and w_k as the octave loop forms them (one multiplication per octave),
// norm = scale / sum_k |w_k|, octaves past count with weight and frequency 0.
// count = 0: not made, computed on the fly. Part of the kernel contract (a
// device buffer): arrays of floats (one octave's shift per index of three),
// so that four octaves' constants are four consecutive floats.
struct OctaveTable {
  float shift_x[SDF_MAX_OCTAVES], shift_y[SDF_MAX_OCTAVES], shift_z[SDF_MAX_OCTAVES];
  uint32_t seed_hash[SDF_MAX_OCTAVES];
  float freq[SDF_MAX_OCTAVES], weight[SDF_MAX_OCTAVES];
  float norm;
  int count;
};

// W = sum_k |w_k| and Q = sum_k |w_k| f_k / freq = sum_k |gain|^k lacunarity^k.
SDF_DEVICE void octave_sums(const SDF_PRIVATE DisplacementParams& d, SDF_PRIVATE float& w_sum,
                            SDF_PRIVATE float& wf_sum) {
  int n = displacement_octaves(d);
  float w = 1.0f, l = 1.0f, g = fabsf(d.gain), lac = fabsf(d.lacunarity);
  w_sum = 0.0f;
  wf_sum = 0.0f;
  for (int k = 0; k < n; ++k) {
    w_sum += w;
    wf_sum += w * l;
    w *= g;
    l *= lac;
  }
}

// scale / sum_k |w_k| (the table's norm, or formed as it is).
SDF_DEVICE float octave_norm(const SDF_PRIVATE DisplacementParams& d, const SDF_GLOBAL OctaveTable* table) {
  if (table != 0) return table->norm;
  float w_sum, wf_sum;
  octave_sums(d, w_sum, wf_sum);
  return d.scale / w_sum;
}

SDF_DEVICE OctaveTable make_octave_table(const SDF_PRIVATE DisplacementParams& d) {
  OctaveTable t;
  t.count = displacement_octaves(d);
  float f = d.freq, w = 1.0f;
  for (int k = 0; k < SDF_MAX_OCTAVES; ++k) {
    float3 shift = octave_shift(d.seed, k);
    t.shift_x[k] = shift.x;
    t.shift_y[k] = shift.y;
    t.shift_z[k] = shift.z;
    t.seed_hash[k] = noise_seed_hash(octave_seed(d.seed, k));
    bool used = k < t.count;
    t.freq[k] = used ? f : 0.0f;
    t.weight[k] = used ? w : 0.0f;
    f *= d.lacunarity;
    w *= d.gain;
  }
  t.norm = octave_norm(d, 0);
  return t;
}

SDF_DEVICE float3 octave_table_shift(const SDF_GLOBAL OctaveTable& t, int k) {
  return make_f3(t.shift_x[k], t.shift_y[k], t.shift_z[k]);
}

// `table` when it was made for d's octave count, else null (computed on the fly).
SDF_DEVICE const SDF_GLOBAL OctaveTable* octave_table_for(const SDF_PRIVATE DisplacementParams& d,
                                                          const SDF_GLOBAL OctaveTable* table) {
  return table != 0 && table->count == displacement_octaves(d) ? table : 0;
}

// Octaves k0 .. k0 + 3 in lanes: frequency, weight, shift and hashed seed;
// lanes past the octave count have weight 0 (and frequency 0). From the
// table, or formed as make_octave_table forms them, f and w carrying octave
// k0's frequency and weight from group to group (`table` may be null, or
// make_octave_table(d)).
struct OctaveGroup {
  lanes_f freq, weight, sx, sy, sz;
  lanes_u hs;
};

SDF_DEVICE OctaveGroup octave_group(const SDF_PRIVATE DisplacementParams& d,
                                    const SDF_GLOBAL OctaveTable* table, int k0, SDF_PRIVATE float& f,
                                    SDF_PRIVATE float& w) {
  OctaveGroup g;
  if (table != 0) {
    g.freq = lanes_load(table->freq + k0);
    g.weight = lanes_load(table->weight + k0);
    g.sx = lanes_load(table->shift_x + k0);
    g.sy = lanes_load(table->shift_y + k0);
    g.sz = lanes_load(table->shift_z + k0);
    g.hs = lanes_load(table->seed_hash + k0);
    return g;
  }
  int n = displacement_octaves(d);
  g.freq = g.weight = g.sx = g.sy = g.sz = lanes_splat(0.0f);
  g.hs = lanes_splat(0u);
  for (int j = 0; j < 4 && k0 + j < n; ++j) {
    float3 shift = octave_shift(d.seed, k0 + j);
    g.freq[j] = f;
    g.weight[j] = w;
    g.sx[j] = shift.x;
    g.sy[j] = shift.y;
    g.sz[j] = shift.z;
    g.hs[j] = noise_seed_hash(octave_seed(d.seed, k0 + j));
    f *= d.lacunarity;
    w *= d.gain;
  }
  return g;
}

// The group's noise arguments p f_k + shift_k.
SDF_DEVICE void octave_points(const SDF_PRIVATE OctaveGroup& g, float3 p, SDF_PRIVATE lanes_f& x,
                              SDF_PRIVATE lanes_f& y, SDF_PRIVATE lanes_f& z) {
  x = lanes_splat(p.x) * g.freq + g.sx;
  y = lanes_splat(p.y) * g.freq + g.sy;
  z = lanes_splat(p.z) * g.freq + g.sz;
}

// An octave's term from its noise value: n (fbm) or 2 |n| - 1 (ridged).
SDF_DEVICE lanes_f octave_terms(lanes_f n, bool ridged) {
  return ridged ? lanes_abs(n) * 2.0f - lanes_splat(1.0f) : n;
}

// --- bounds ------------------------------------------------------------------------
//
// NONE:   h = 0: H = 0, Lip = 0.
// SINXYZ: h = s sx sy sz with sx = sin(f x) etc. |h| <= |s|, attained. grad h =
//   s f (cx sy sz, sx cy sz, sx sy cz), so |grad h|^2 = (s f)^2 q with
//   q = (1-a) b c + a (1-b) c + a b (1-c) = ab + bc + ca - 3abc, a = sx^2 etc.
//   q is affine in each of a, b, c on [0,1]^3, so its max is at a vertex:
//   values 0, 0, 1, 0 for 0..3 ones: q <= 1, Lip = |s| f, attained.
// FBM:    h = s sum_k w_k n_k(f_k p) / W, |n_k| <= 1 (noise.h): |h| <= |s|.
//   |grad h| <= |s| sum_k |w_k| f_k Ln / W = |s| f Ln Q / W, Ln = 3.1001.
// RIDGED: h = s sum_k w_k (2|n_k| - 1) / W: each term in [-1, 1], |h| <= |s|;
//   2|n| - 1 is 2-Lipschitz in n, so Lip = 2 |s| f Ln Q / W.
// CELLS:  h = s (1 - 2 G / Gmax), G in [0, Gmax] (noise.h): |h| <= |s|, attained
//   at every feature point (G = 0). Lip(G) = 1 in cells: Lip = 2 |s| f / Gmax,
//   attained almost everywhere (|grad G| = 1).

SDF_DEVICE float displacement_bound_of(const SDF_PRIVATE DisplacementParams& d) {
  if (d.op <= SDF_OP_NONE || d.op >= SDF_OP_COUNT) return 0.0f;
  return fabsf(d.scale);
}

// The factor 1 + 1e-6 (about 8 ulps) covers the float rounding of these
// products and of the evaluated gradients, so sinxyz and cells, whose bounds
// are attained, never exceed the constant by an ulp.
SDF_DEVICE float displacement_lipschitz_of(const SDF_PRIVATE DisplacementParams& d) {
  float sf = fabsf(d.scale) * fabsf(d.freq) * 1.000001f;
  float w_sum, wf_sum;
  switch (d.op) {
    case SDF_OP_SINXYZ:
      return sf;
    case SDF_OP_FBM:
      octave_sums(d, w_sum, wf_sum);
      return sf * SDF_NOISE_LIPSCHITZ * (wf_sum / w_sum);
    case SDF_OP_RIDGED:
      octave_sums(d, w_sum, wf_sum);
      return 2.0f * sf * SDF_NOISE_LIPSCHITZ * (wf_sum / w_sum);
    case SDF_OP_CELLS:
      return 2.0f * sf / SDF_CELL_MAX;
    default:
      return 0.0f;
  }
}

// A bound on h's second derivative along any unit line, where one is known
// (0: none). SINXYZ: sx sy sz = (sin(x+y-z) + sin(y+z-x) + sin(z+x-y) -
// sin(x+y+z)) / 4, so along p + t u it is at most s f^2 times the sum of the
// four (u1 +- u2 +- u3)^2 over 4, which is |u|^2 = 1 (the cross terms cancel).
// The noises' octaves multiply it by their frequencies squared: none.
SDF_DEVICE float displacement_curvature_of(const SDF_PRIVATE DisplacementParams& d) {
  if (d.op != SDF_OP_SINXYZ) return 0.0f;
  return fabsf(d.scale) * d.freq * d.freq * 1.000001f;
}

// offset < 0 selects r = H, the smallest offset that leaves no holes with the
// unsigned triangle distance (F = DE - r + h needs r - h >= 0 everywhere).
SDF_DEVICE DisplacementParams make_displacement(int op, float scale, float freq, int octaves,
                                                float lacunarity, float gain, float offset, uint32_t seed) {
  DisplacementParams d;
  d.op = op;
  d.scale = scale;
  d.freq = freq;
  d.octaves = octaves;
  d.lacunarity = lacunarity;
  d.gain = gain;
  d.seed = seed;
  d.bound = displacement_bound_of(d);
  d.lipschitz = displacement_lipschitz_of(d);
  d.offset = offset < 0.0f ? d.bound : offset;
  return d;
}

SDF_DEVICE DisplacementParams make_displacement_none() {
  return make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, 0.0f, 0u);
}

// --- evaluation --------------------------------------------------------------------

// The three sines' arguments f p as lanes (the fourth unused).
SDF_DEVICE lanes_f sinxyz_args(float f, float3 p) {
  lanes_f a = lanes_splat(0.0f);
  a[0] = f * p.x;
  a[1] = f * p.y;
  a[2] = f * p.z;
  return a;
}

SDF_DEVICE float sinxyz_grad(float s, float f, float3 p, SDF_PRIVATE float3& grad) {
  lanes_f sl, cl;
  sincos_lanes(sinxyz_args(f, p), sl, cl);
  float sx = sl[0], sy = sl[1], sz = sl[2], cx = cl[0], cy = cl[1], cz = cl[2];
  float sfs = s * f;
  grad = make_f3(sfs * cx * sy * sz, sfs * sx * cy * sz, sfs * sx * sy * cz);
  return s * sx * sy * sz;
}

// Octave sum for fbm (ridged = false) and ridged (ridged = true): one loop so
// both share the bookkeeping and the bound proofs above. Each lane sums its
// octaves' weighted terms, the lanes are added in a fixed order (lanes_hsum),
// as displacement_eval_with adds them: the same h.
SDF_DEVICE float octave_sum_grad(const SDF_PRIVATE DisplacementParams& d, float3 p, bool ridged,
                                 SDF_PRIVATE float3& grad) {
  int n = displacement_octaves(d);
  float f = d.freq, w = 1.0f;
  lanes_f h = lanes_splat(0.0f), gx = h, gy = h, gz = h;
  for (int k0 = 0; k0 < n; k0 += 4) {
    OctaveGroup o = octave_group(d, 0, k0, f, w);
    lanes_f x, y, z, nx, ny, nz;
    octave_points(o, p, x, y, z);
    lanes_f nl = gradient_noise_grad_lanes(x, y, z, o.hs, nx, ny, nz);
    h += o.weight * octave_terms(nl, ridged);
    // d term / d p = w_k f_k grad n_k, times 2 sign(n_k) for ridged.
    lanes_f k = o.weight * o.freq;
    if (ridged) {
      const lanes_f zero = lanes_splat(0.0f), two = lanes_splat(2.0f);
      k *= lanes_select(lanes_greater(nl, zero), two, lanes_select(lanes_less(nl, zero), -two, zero));
    }
    gx += nx * k;
    gy += ny * k;
    gz += nz * k;
  }
  float norm = octave_norm(d, 0);
  grad = make_f3(lanes_hsum(gx), lanes_hsum(gy), lanes_hsum(gz)) * norm;
  return lanes_hsum(h) * norm;
}

SDF_DEVICE float displacement_eval_grad(const SDF_PRIVATE DisplacementParams& d, float3 p,
                                        SDF_PRIVATE float3& grad) {
  float h = 0.0f, H = fabsf(d.scale);
  float3 g = make_f3(0.0f);
  switch (d.op) {
    case SDF_OP_SINXYZ:
      h = sinxyz_grad(d.scale, d.freq, p, g);
      break;
    case SDF_OP_FBM:
      h = octave_sum_grad(d, p, false, g);
      break;
    case SDF_OP_RIDGED:
      h = octave_sum_grad(d, p, true, g);
      break;
    case SDF_OP_CELLS: {
      float G = cellular_f1_grad(p * d.freq, d.seed, g);
      float k = -2.0f * d.scale / SDF_CELL_MAX;
      h = d.scale + k * G;
      g = g * (k * d.freq);
      break;
    }
    default:
      break;
  }
  grad = g;
  return clamp(h, -H, H);
}

// h alone (the march's hot path): the same sums as displacement_eval_grad
// without the gradients, which cost as much again. `octaves` may be null, or
// make_octave_table(d).
SDF_DEVICE float displacement_eval_with(const SDF_PRIVATE DisplacementParams& d,
                                        const SDF_GLOBAL OctaveTable* octaves, float3 p) {
  float h = 0.0f, H = fabsf(d.scale);
  switch (d.op) {
    case SDF_OP_SINXYZ: {
      lanes_f sl = sin_lanes(sinxyz_args(d.freq, p));
      h = d.scale * sl[0] * sl[1] * sl[2];
      break;
    }
    case SDF_OP_FBM:
    case SDF_OP_RIDGED: {
      bool ridged = d.op == SDF_OP_RIDGED;
      int n = displacement_octaves(d);
      const SDF_GLOBAL OctaveTable* table = octave_table_for(d, octaves);
      float f = d.freq, w = 1.0f;
      lanes_f sum = lanes_splat(0.0f);
      for (int k0 = 0; k0 < n; k0 += 4) {
        OctaveGroup o = octave_group(d, table, k0, f, w);
        lanes_f x, y, z;
        octave_points(o, p, x, y, z);
        sum += o.weight * octave_terms(gradient_noise_lanes(x, y, z, o.hs), ridged);
      }
      h = lanes_hsum(sum) * octave_norm(d, table);
      break;
    }
    case SDF_OP_CELLS:
      h = d.scale - 2.0f * d.scale / SDF_CELL_MAX * cellular_f1(p * d.freq, d.seed);
      break;
    default:
      break;
  }
  return clamp(h, -H, H);
}

SDF_DEVICE float displacement_eval(const SDF_PRIVATE DisplacementParams& d, float3 p) {
  return displacement_eval_with(d, 0, p);
}

// --- range over a box --------------------------------------------------------------

// Range of sin over [a, b]: the endpoint values, widened to +-1 where the
// interval (grown by a little for the float rounding of the test) holds a
// crest or a trough. Falls back to [-1, 1] where float can't resolve a period.
// The 1e-6 widening also holds sinxyz's own sines (sin_lanes: within 1e-7
// of the true sine, like libm's sinf here).
SDF_DEVICE void sin_range(float a, float b, SDF_PRIVATE float& lo, SDF_PRIVATE float& hi) {
  const float two_pi = 2.0f * SDF_PI;
  if (!(b - a < two_pi) || max_f(fabsf(a), fabsf(b)) > 1.0e5f) {
    lo = -1.0f;
    hi = 1.0f;
    return;
  }
  float sa = sinf(a), sb = sinf(b);
  float slack = 1.0e-6f * (1.0f + max_f(fabsf(a), fabsf(b)));
  lo = max_f(min_f(sa, sb) - 1.0e-6f, -1.0f);
  hi = min_f(max_f(sa, sb) + 1.0e-6f, 1.0f);
  float a0 = a - slack, b0 = b + slack;
  float crest = 0.5f * SDF_PI + two_pi * ceilf((a0 - 0.5f * SDF_PI) / two_pi);
  if (crest - slack <= b0) hi = 1.0f;
  float trough = -0.5f * SDF_PI + two_pi * ceilf((a0 + 0.5f * SDF_PI) / two_pi);
  if (trough - slack <= b0) lo = -1.0f;
}

SDF_DEVICE void interval_mul(float alo, float ahi, float blo, float bhi, SDF_PRIVATE float& lo,
                             SDF_PRIVATE float& hi) {
  float p0 = alo * blo, p1 = alo * bhi, p2 = ahi * blo, p3 = ahi * bhi;
  lo = min_f(min_f(p0, p1), min_f(p2, p3));
  hi = max_f(max_f(p0, p1), max_f(p2, p3));
}

// Range of sin(f x) over x in [a, b], for f of either sign: the float
// arguments f x of the interval lie between f a and f b (rounding is monotone).
SDF_DEVICE void sin_axis_range(float f, float a, float b, SDF_PRIVATE float& lo, SDF_PRIVATE float& hi) {
  sin_range(min_f(f * a, f * b), max_f(f * a, f * b), lo, hi);
}

// [hmin, hmax] of h from the range [a, b] of the normalised operator (before
// the scale), widened by a relative slack for the float evaluation error and
// kept inside [-H, H].
SDF_DEVICE void displacement_scale_range(const SDF_PRIVATE DisplacementParams& d, float a, float b,
                                         SDF_PRIVATE float& hmin, SDF_PRIVATE float& hmax) {
  float H = displacement_bound_of(d), s = d.scale;
  float l = s >= 0.0f ? s * a : s * b, u = s >= 0.0f ? s * b : s * a;
  float slack = 4.0e-6f * H;
  hmin = max_f(l - slack, -H);
  hmax = min_f(u + slack, H);
}

// Distance (lattice units) by which the float noise argument p * f + shift can
// sit from its exact value, for arguments up to `mag` per axis: half an ulp
// for the product and for the sum, for p and for the centre, in 3 axes
// (2 * sqrt(3) * 1.2e-7 < 5e-7). The noise is Lipschitz in the argument it is
// actually given, so this is added to the distance from the centre.
SDF_DEVICE float range_arg_error(float mag) { return 5.0e-7f * mag; }

// Conservative [hmin, hmax] of h over the box [lo, hi], inside [-H, H].
// sinxyz: interval arithmetic on each sine (the float arguments f * x of any
// point of the box lie between f * lo.x and f * hi.x: rounding is monotone).
// fbm / ridged: per octave, n_k(c_k) +- Ln f_k R (c the box centre, R its half
// diagonal), each clamped to [-1, 1] before the sum, so the high octaves that
// vary across the box cost at most their own amplitude; where that slack is
// between 1/4 and 1, the union of the same bound over the eight half-size
// boxes (half the slack), between 1 and 3 over the 27 third-size boxes (a
// third of it), and none where it is above 3.
// cells: G(c) +- f R clamped to [0, Gmax]. For the noise, the rounding of the argument is added
// (range_arg_error), and a relative slack covers the float evaluation error.
// `octaves` may be null, or make_octave_table(d) (as for displacement_eval_with).
SDF_DEVICE void displacement_range_with(const SDF_PRIVATE DisplacementParams& d, const SDF_GLOBAL OctaveTable* octaves,
                                        float3 lo, float3 hi, SDF_PRIVATE float& hmin, SDF_PRIVATE float& hmax) {
  float3 c = (lo + hi) * 0.5f;
  float R = length(hi - lo) * 0.5f, cmag = max_component(abs(c));
  float a = 0.0f, b = 0.0f;  // range of the normalised operator before scaling
  switch (d.op) {
    case SDF_OP_SINXYZ: {
      float xl, xh, yl, yh, zl, zh, tl, th;
      sin_axis_range(d.freq, lo.x, hi.x, xl, xh);
      sin_axis_range(d.freq, lo.y, hi.y, yl, yh);
      sin_axis_range(d.freq, lo.z, hi.z, zl, zh);
      interval_mul(xl, xh, yl, yh, tl, th);
      interval_mul(tl, th, zl, zh, a, b);
      break;
    }
    case SDF_OP_FBM:
    case SDF_OP_RIDGED: {
      bool ridged = d.op == SDF_OP_RIDGED;
      int n = displacement_octaves(d);
      const SDF_GLOBAL OctaveTable* table = octave_table_for(d, octaves);
      float w = 1.0f, f = d.freq, w_sum = 0.0f;
      for (int k = 0; k < n; ++k) {
        float3 shift = table ? octave_table_shift(*table, k) : octave_shift(d.seed, k);
        uint32_t hs = table ? table->seed_hash[k] : noise_seed_hash(octave_seed(d.seed, k));
        float arg_err = range_arg_error(fabsf(f) * (cmag + R) + 64.0f);
        float e = SDF_NOISE_LIPSCHITZ * (fabsf(f) * R + arg_err);
        float nl = -1.0f, nh = 1.0f;
        if (e < 3.0f) {
          // The centre's value and the Lipschitz bound, over m^3 boxes of 1/m
          // the size (1/m the slack) where the slack is larger.
          int m = e < 0.25f ? 1 : (e < 1.0f ? 2 : 3);
          float inv = 1.0f / float(m);
          float em = SDF_NOISE_LIPSCHITZ * (inv * fabsf(f) * R + arg_err);
          float3 step = (hi - lo) * inv;
          nl = 1.0f;
          nh = -1.0f;
          // The m^3 centres go four at a time through the noise's lanes
          // (spare lanes repeat the last centre).
          int count = m * m * m, ci = 0, cj = 0, ck = 0;
          for (int b0 = 0; b0 < count; b0 += 4) {
            lanes_f x = lanes_splat(0.0f), y = x, z = x;
            for (int j = 0; j < 4; ++j) {
              float3 q = (lo + step * make_f3(float(ci) + 0.5f, float(cj) + 0.5f, float(ck) + 0.5f)) * f + shift;
              x[j] = q.x;
              y[j] = q.y;
              z[j] = q.z;
              if (b0 + j + 1 < count && ++ci == m) {
                ci = 0;
                if (++cj == m) {
                  cj = 0;
                  ++ck;
                }
              }
            }
            lanes_f nv = gradient_noise_lanes(x, y, z, lanes_splat(hs));  // in [-1, 1], never NaN
            for (int j = 0; j < 4; ++j) {
              nl = min_f(nl, nv[j] - em);
              nh = max_f(nh, nv[j] + em);
            }
          }
          nl = max_f(nl, -1.0f);
          nh = min_f(nh, 1.0f);
        }  // else the octave may take any value over the box
        float tl = nl, th = nh;
        if (ridged) {  // 2|n| - 1 over [nl, nh]
          float al = (nl <= 0.0f && nh >= 0.0f) ? 0.0f : fminf(fabsf(nl), fabsf(nh));
          float ah = fmaxf(fabsf(nl), fabsf(nh));
          tl = 2.0f * al - 1.0f;
          th = 2.0f * ah - 1.0f;
        }
        a += w >= 0.0f ? w * tl : w * th;
        b += w >= 0.0f ? w * th : w * tl;
        w_sum += fabsf(w);
        w *= d.gain;
        f *= d.lacunarity;
      }
      a /= w_sum;
      b /= w_sum;
      break;
    }
    case SDF_OP_CELLS: {
      float G = cellular_f1(c * d.freq, d.seed);
      float e = fabsf(d.freq) * R + range_arg_error(fabsf(d.freq) * (cmag + R));
      float gl = fmaxf(G - e, 0.0f), gh = fminf(G + e, SDF_CELL_MAX);
      a = 1.0f - 2.0f * gh / SDF_CELL_MAX;
      b = 1.0f - 2.0f * gl / SDF_CELL_MAX;
      break;
    }
    default:
      break;
  }
  displacement_scale_range(d, a, b, hmin, hmax);
}

SDF_DEVICE void displacement_range(const SDF_PRIVATE DisplacementParams& d, float3 lo, float3 hi,
                                   SDF_PRIVATE float& hmin, SDF_PRIVATE float& hmax) {
  displacement_range_with(d, 0, lo, hi, hmin, hmax);
}
