// Procedural noise for the displacement operators: integer hashing, 3D
// gradient noise and 3D cellular (Worley F1) noise, each with its analytic
// gradient and a proven value range and Lipschitz constant, because the
// marcher's step F / (1 + Lip(h)) is only safe when these are true bounds.
//
// All noise here works in lattice units (one cell per unit); the operators in
// displacement.h scale the input by the frequency and the gradient by the
// chain rule. Value-only calls go through the *_grad functions: they are
// inline, so the unused gradient arithmetic is removed by the compiler.
#pragma once
#include "lanes.h"
#include "math.h"

// Inputs are clamped to +-2^23 before the float -> int cell conversion, which
// would be undefined beyond the int range. Clamping is 1-Lipschitz, so every
// bound below still holds; at that magnitude a float has no fractional bits
// and the noise is meaningless anyway.
#define SDF_NOISE_MAX_COORD 8388608.0f

// sup |n| of the raw gradient noise below is exactly 3/2; we return (2/3) n.
#define SDF_NOISE_VALUE_SCALE 0.66666667f
// Lipschitz constant of the normalised gradient noise (proof below):
// (2/3) * 4.65 = 3.1, rounded up; 0.54% above the true supremum 37/12 = 3.0833.
#define SDF_NOISE_LIPSCHITZ 3.1001f
// Raw (unnormalised) certified gradient bound, checked by the test suite.
#define SDF_NOISE_RAW_GRAD_BOUND 4.65f
// sup of the capped cellular distance G (see cellular_f1_grad): 3 - sqrt(3).
#define SDF_CELL_MAX 1.26794919f

// --- hashing -------------------------------------------------------------------

// lowbias32 (C. Wellons): a bijective 32-bit integer mix with good avalanche.
// Integer hashing, not permutation tables: no constant memory on any backend.
// U: uint32_t or lanes_u (lanes.h), as for the templates below.
template <class U>
SDF_DEVICE U noise_hash_u32(U x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

// Seed scrambled once so that seeds 0, 1, 2... give unrelated lattices.
SDF_DEVICE uint32_t noise_seed_hash(uint32_t seed) { return noise_hash_u32(seed ^ 0x9e3779b9u); }

// One hash per lattice point from its three coordinates: independent of each
// other (no chained hashing), so the eight corners hash in parallel.
#define SDF_HASH_KX 0x8da6b343u
#define SDF_HASH_KY 0xd8163841u
#define SDF_HASH_KZ 0xcb1ab31fu
SDF_DEVICE uint32_t noise_lattice_hash(uint32_t hs, int ix, int iy, int iz) {
  return noise_hash_u32(hs ^ (uint32_t(ix) * SDF_HASH_KX) ^ (uint32_t(iy) * SDF_HASH_KY) ^
                        (uint32_t(iz) * SDF_HASH_KZ));
}

SDF_DEVICE int noise_cell(float x, SDF_PRIVATE float& frac) {
  x = clamp(x, -SDF_NOISE_MAX_COORD, SDF_NOISE_MAX_COORD);
  // floor by truncation: exact for |x| <= 2^23, and no libm call on CPUs
  // without a rounding instruction in the baseline ISA.
  int i = int(x);
  i -= int(float(i) > x);  // no branch: the sign of x is as random as the ray
  frac = x - float(i);  // exact in floating point, in [0, 1)
  return i;
}

// --- gradient noise ----------------------------------------------------------------
//
// Perlin-style: n(u) = sum_c w_c(u) g_c . (u - c) over the 8 cell corners c,
// w_c = product of the quintic fade s(t) = 6t^5 - 15t^4 + 10t^3 (or 1 - s) per
// axis, u in [0,1)^3 the position in the cell. Gradients g_c in {-1,+1}^3
// (three hash bits). The cube diagonals give the tightest ratio of gradient
// bound to value bound of the sets we measured (the 12 Perlin edge vectors give
// 3.62 against 3.08 here), and make the range bound exact.
//
// Value bound, |n| <= 3/2 (attained at the cell centre when every g_c points
// away from its corner):
//   |g_c . d| <= |d|_1 for g_c in {-1,1}^3, and the weights factor per axis, so
//   |n| <= sum_c w_c |u - c|_1 = sum_i psi(u_i),  psi(t) = (1 - s(t)) t + s(t)(1 - t).
//   With t = 1/2 + x: s(1/2 + x) = 1/2 + sigma(x), sigma odd and of the sign of x
//   (s' >= 0), so psi = 1/2 - 2 x sigma(x) <= 1/2. Hence |n| <= 3/2; we return
//   (2/3) n, clamped to [-1, 1] against float rounding (clamp is 1-Lipschitz).
//
// Lipschitz bound, |grad n| <= 4.65 (raw), i.e. 3.1001 normalised:
//   n is C^2 across cells (s' = s'' = 0 at 0 and 1), so Lip = sup |grad n|.
//   For a fixed u, sup over all gradient assignments of |grad n(u)| is the
//   largest norm of the zonotope sum_{c,k} [-1,1] m_ck with generators
//   m_ck = grad(w_c) (u - c)_k + w_c e_k (grad n = sum_ck g_ck m_ck), which is
//   computed exactly from its vertices (pairs of generators). A branch and
//   bound over u in [0,1/2]^3 (the bound is symmetric under u_i -> 1 - u_i and
//   axis permutations) bounds each box by its centre's exact value plus the
//   interval-arithmetic deviation of every generator over the box, and
//   certifies <= 4.65 in 75k boxes (test NoiseCertificate.GradientBound
//   re-runs it; 4.63 also certifies, in 700k boxes, too slow for a test).
//   Double rounding in the certificate (~1e-15) is far below the 0.025 slack.
//   The supremum itself, 37/8 = 4.625, is reached at the cell centre along an
//   axis: there d n / d u_x = sum_c g_c . (w_c e_x + d_c dw_c/du_x) with
//   w_c = 1/8, |d_c| = 1/2 per axis, |dw_c/du_x| = s'(1/2)/4 = 15/32, and the
//   best signs give |1/8 - 15/64| per x term plus 2 * 15/64 for y, z, times 8:
//   7/8 + 15/4 = 37/8.

template <class F>
SDF_DEVICE F noise_fade(F t) {
  return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f);
}
template <class F>
SDF_DEVICE F noise_fade_d(F t) {
  return 30.0f * t * t * (t - 1.0f) * (t - 1.0f);
}

// v, negated where `bit` (0 or 1) is 0: the sign bit is xor-ed in, exactly
// the product with +-1 but cheaper than making the +-1 first. F, U: float
// and uint32_t, or lanes_f and lanes_u.
template <class F, class U>
SDF_DEVICE F noise_signed(F v, U bit) {
  return uint_as_float(float_as_uint(v) ^ ((bit ^ 1u) << 31u));
}

// Corner c's term g_c . (u - c), with g_c from three hash bits (bit set: +1).
// No branch: compiled as branches, the random bits were mispredicted about
// half the time at incoherent points (fbm's 4 octaves took 426 ns there, 151
// ns without the branches; 108 ns with the xor against 115 with products).
// Each bit goes to the sign bit by one shift of ~h (the same signs as
// noise_signed, two instructions fewer per bit).
template <class F, class U>
SDF_DEVICE F noise_corner_value(U h, F dx, F dy, F dz) {
  const U flip = h ^ 0xffffffffu;
  const uint32_t sign = 0x80000000u;
  return uint_as_float(float_as_uint(dx) ^ (flip << 31u)) +
         uint_as_float(float_as_uint(dy) ^ ((flip << 30u) & sign)) +
         uint_as_float(float_as_uint(dz) ^ ((flip << 29u) & sign));
}

// noise_cell in each lane.
SDF_DEVICE lanes_i noise_cell_lanes(lanes_f x, SDF_PRIVATE lanes_f& frac) {
  x = lanes_clamp(x, -SDF_NOISE_MAX_COORD, SDF_NOISE_MAX_COORD);
  lanes_i i = lanes_trunc(x);
  i = i + lanes_greater(lanes_float(i), x);  // the mask is -1 where the truncation rounded up
  frac = x - lanes_float(i);
  return i;
}

// What the value and the gradient of the noise at four points (x[k], y[k],
// z[k]) share: the fractions u in [0, 1)^3 of their cells, the lattice hashes
// (seeds hs[k]) of the 8 corners, corner j at (j & 1, (j >> 1) & 1, j >> 2),
// the faded fractions s and the expanded trilinear interpolation (iq's form)
// n = va + k1 sx + k2 sy + k3 sz + k4 sx sy + k5 sy sz + k6 sz sx + k7 sx sy sz
// of the corner terms va..vh, whose coefficients are the derivative's too.
struct NoiseCellLanes {
  lanes_f ux, uy, uz, sx, sy, sz;
  lanes_f k1, k2, k3, k4, k5, k6, k7, n;  // n unscaled
  lanes_u h[8];
};

SDF_DEVICE_INLINE NoiseCellLanes noise_cell_eval(lanes_f x, lanes_f y, lanes_f z, lanes_u hs) {
  NoiseCellLanes c;
  // noise_lattice_hash with the coordinate products shared ((i + 1) k = i k + k
  // in wrapping uint32 arithmetic).
  lanes_u x0 = lanes_uint(noise_cell_lanes(x, c.ux)) * SDF_HASH_KX;
  lanes_u y0 = lanes_uint(noise_cell_lanes(y, c.uy)) * SDF_HASH_KY;
  lanes_u z0 = lanes_uint(noise_cell_lanes(z, c.uz)) * SDF_HASH_KZ;
  lanes_u x1 = x0 + SDF_HASH_KX, y1 = y0 + SDF_HASH_KY, z1 = z0 + SDF_HASH_KZ;
  c.h[0] = noise_hash_u32(hs ^ x0 ^ y0 ^ z0);
  c.h[1] = noise_hash_u32(hs ^ x1 ^ y0 ^ z0);
  c.h[2] = noise_hash_u32(hs ^ x0 ^ y1 ^ z0);
  c.h[3] = noise_hash_u32(hs ^ x1 ^ y1 ^ z0);
  c.h[4] = noise_hash_u32(hs ^ x0 ^ y0 ^ z1);
  c.h[5] = noise_hash_u32(hs ^ x1 ^ y0 ^ z1);
  c.h[6] = noise_hash_u32(hs ^ x0 ^ y1 ^ z1);
  c.h[7] = noise_hash_u32(hs ^ x1 ^ y1 ^ z1);
  lanes_f ux = c.ux, uy = c.uy, uz = c.uz, wx = ux - 1.0f, wy = uy - 1.0f, wz = uz - 1.0f;
  lanes_f va = noise_corner_value(c.h[0], ux, uy, uz), vb = noise_corner_value(c.h[1], wx, uy, uz);
  lanes_f vc = noise_corner_value(c.h[2], ux, wy, uz), vd = noise_corner_value(c.h[3], wx, wy, uz);
  lanes_f ve = noise_corner_value(c.h[4], ux, uy, wz), vf = noise_corner_value(c.h[5], wx, uy, wz);
  lanes_f vg = noise_corner_value(c.h[6], ux, wy, wz), vh = noise_corner_value(c.h[7], wx, wy, wz);
  c.sx = noise_fade(ux);
  c.sy = noise_fade(uy);
  c.sz = noise_fade(uz);
  c.k1 = vb - va;
  c.k2 = vc - va;
  c.k3 = ve - va;
  c.k4 = va - vb - vc + vd;
  c.k5 = va - vc - ve + vg;
  c.k6 = va - vb - ve + vf;
  c.k7 = -va + vb + vc - vd + ve - vf - vg + vh;
  lanes_f sx = c.sx, sy = c.sy, sz = c.sz;
  c.n = va + c.k1 * sx + c.k2 * sy + c.k3 * sz + c.k4 * sx * sy + c.k5 * sy * sz + c.k6 * sz * sx +
        c.k7 * sx * sy * sz;
  return c;
}

// The value alone, as the march needs it (no gradient arithmetic), at four
// points at once: lane k is the noise at (x[k], y[k], z[k]) for the seed
// hashed (noise_seed_hash) into hs[k]. The fractal operators put their
// octaves in the lanes: 4 octaves of fbm in 55 ns (31 with SSE4.1) against
// 112 one by one, values bit-identical.
SDF_DEVICE lanes_f gradient_noise_lanes(lanes_f x, lanes_f y, lanes_f z, lanes_u hs) {
  return lanes_clamp(noise_cell_eval(x, y, z, hs).n * SDF_NOISE_VALUE_SCALE, -1.0f, 1.0f);
}

// The trilinear interpolation in the faded coordinates, expanded (iq's form),
// of eight corner values a..h, corners (x,y,z) = 000, 100, 010, 110, 001,
// 101, 011, 111: for the corner gradients' components.
template <class F>
SDF_DEVICE F noise_interpolate(F a, F b, F c, F d, F e, F f, F g, F h, F sx, F sy, F sz) {
  return a + (b - a) * sx + (c - a) * sy + (e - a) * sz + (a - b - c + d) * (sx * sy) + (a - c - e + g) * (sy * sz) +
         (a - b - e + f) * (sz * sx) + (b + c - d + e - f - g + h - a) * (sx * sy * sz);
}

// gradient_noise_lanes with the gradient (lattice units) in gx, gy, gz:
// grad n = sum_c w_c g_c (the corner gradients interpolated) + the fade
// derivatives times d n / d s.
SDF_DEVICE lanes_f gradient_noise_grad_lanes(lanes_f x, lanes_f y, lanes_f z, lanes_u hs, SDF_PRIVATE lanes_f& gx,
                                             SDF_PRIVATE lanes_f& gy, SDF_PRIVATE lanes_f& gz) {
  NoiseCellLanes c = noise_cell_eval(x, y, z, hs);
  // Corner gradient components, +-1 from three hash bits (bit set: +1),
  // without a branch (as branches: fbm with gradients took 482 ns per
  // evaluation, 194 without, 4 octaves one by one).
  lanes_f one = lanes_splat(1.0f), cx[8], cy[8], cz[8];
  for (int j = 0; j < 8; ++j) {
    cx[j] = noise_signed(one, c.h[j] & 1u);
    cy[j] = noise_signed(one, (c.h[j] >> 1) & 1u);
    cz[j] = noise_signed(one, (c.h[j] >> 2) & 1u);
  }
  lanes_f sx = c.sx, sy = c.sy, sz = c.sz;
  lanes_f dsx = noise_fade_d(c.ux), dsy = noise_fade_d(c.uy), dsz = noise_fade_d(c.uz);
  lanes_f gwx = noise_interpolate(cx[0], cx[1], cx[2], cx[3], cx[4], cx[5], cx[6], cx[7], sx, sy, sz);
  lanes_f gwy = noise_interpolate(cy[0], cy[1], cy[2], cy[3], cy[4], cy[5], cy[6], cy[7], sx, sy, sz);
  lanes_f gwz = noise_interpolate(cz[0], cz[1], cz[2], cz[3], cz[4], cz[5], cz[6], cz[7], sx, sy, sz);
  gx = (gwx + dsx * (c.k1 + c.k4 * sy + c.k6 * sz + c.k7 * sy * sz)) * SDF_NOISE_VALUE_SCALE;
  gy = (gwy + dsy * (c.k2 + c.k4 * sx + c.k5 * sz + c.k7 * sz * sx)) * SDF_NOISE_VALUE_SCALE;
  gz = (gwz + dsz * (c.k3 + c.k6 * sx + c.k5 * sy + c.k7 * sx * sy)) * SDF_NOISE_VALUE_SCALE;
  return lanes_clamp(c.n * SDF_NOISE_VALUE_SCALE, -1.0f, 1.0f);
}

// Normalised gradient noise in [-1, 1] with its gradient (lattice units): a
// lane of the above.
SDF_DEVICE float gradient_noise_grad(float3 p, uint32_t seed, SDF_PRIVATE float3& grad) {
  lanes_f gx, gy, gz;
  lanes_f n = gradient_noise_grad_lanes(lanes_splat(p.x), lanes_splat(p.y), lanes_splat(p.z),
                                        lanes_splat(noise_seed_hash(seed)), gx, gy, gz);
  grad = make_f3(gx[0], gy[0], gz[0]);
  return n[0];
}

// One value, for a seed already hashed by noise_seed_hash: a lane of the
// above (as fast as scalar code on CPU, and one definition of the value).
SDF_DEVICE float gradient_noise_hashed(float3 p, uint32_t hs) {
  return gradient_noise_lanes(lanes_splat(p.x), lanes_splat(p.y), lanes_splat(p.z), lanes_splat(hs))[0];
}

SDF_DEVICE float gradient_noise(float3 p, uint32_t seed) { return gradient_noise_hashed(p, noise_seed_hash(seed)); }

// --- cellular noise --------------------------------------------------------------
//
// One feature point per cell k at k + j_k, j_k in [0,1)^3 from 30 hash bits.
// F1 = distance to the nearest feature point, searched in the 27 cells around
// p's cell. That search alone is not the true F1 where the nearest point lies
// two cells away, and it jumps at cell faces; a jump has no Lipschitz bound.
// So we return G = min(F1_27, D) with D(p) = min_i min(1 + u_i, 2 - u_i):
//   * every feature outside the 27 cells is at least D away (in the axis where
//     its cell index differs by 2 or more), so G = min(F1_true, D) exactly;
//   * F1_true is a distance to a point set, hence 1-Lipschitz; D is a min of
//     tents that match at cell faces (both sides give 1), hence 1-Lipschitz;
//     the min of 1-Lipschitz functions is 1-Lipschitz: Lip(G) = 1, and
//     |grad G| = 1 wherever it exists, so the bound is tight;
//   * G = F1_true wherever F1_true <= 1 (D >= 1), i.e. almost everywhere.
// Range: 0 <= G <= 3 - sqrt(3). With t_i = min(u_i, 1 - u_i), m = min_i t_i,
// the own cell's feature is within sqrt(sum (1 - t_i)^2) <= sqrt(3)(1 - m), and
// D = 1 + m; the min of a decreasing and an increasing line in m peaks where
// they cross, m = 2 - sqrt(3), at G = 3 - sqrt(3) = 1.2679. G = 0 at features.

SDF_DEVICE float3 cell_jitter(uint32_t h) {
  const float k = 1.0f / 1024.0f;
  return make_f3(float(h & 1023u) * k, float((h >> 10) & 1023u) * k, float((h >> 20) & 1023u) * k);
}

// G as above with its gradient (lattice units); G in [0, SDF_CELL_MAX].
SDF_DEVICE float cellular_f1_grad(float3 p, uint32_t seed, SDF_PRIVATE float3& grad) {
  float ux, uy, uz;
  int ix = noise_cell(p.x, ux), iy = noise_cell(p.y, uy), iz = noise_cell(p.z, uz);
  float3 u = make_f3(ux, uy, uz);
  uint32_t hs = noise_seed_hash(seed);
  float best = SDF_FLT_MAX;
  float3 best_r = make_f3(0.0f);
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        float3 f = make_f3(float(dx), float(dy), float(dz)) +
                   cell_jitter(noise_lattice_hash(hs, ix + dx, iy + dy, iz + dz));
        float3 r = u - f;
        float d2 = dot(r, r);
        if (d2 < best) {
          best = d2;
          best_r = r;
        }
      }
    }
  }
  float f1 = sqrtf(best);
  // D and the axis that realises it.
  float dmin = SDF_FLT_MAX;
  float3 dgrad = make_f3(0.0f);
  float uc[3] = {ux, uy, uz};
  for (int i = 0; i < 3; ++i) {
    float lo = 1.0f + uc[i], hi = 2.0f - uc[i];
    float di = fminf(lo, hi);
    if (di < dmin) {
      dmin = di;
      float s = lo <= hi ? 1.0f : -1.0f;
      dgrad = make_f3(i == 0 ? s : 0.0f, i == 1 ? s : 0.0f, i == 2 ? s : 0.0f);
    }
  }
  if (f1 <= dmin) {
    grad = f1 > 0.0f ? best_r / f1 : make_f3(0.0f);
    return f1;
  }
  grad = dgrad;
  return dmin;
}

// G alone, for the march: the same minima as cellular_f1_grad, taken
// without branches (the nearest of 27 random points is unpredictable).
SDF_DEVICE float cellular_f1(float3 p, uint32_t seed) {
  float ux, uy, uz;
  int ix = noise_cell(p.x, ux), iy = noise_cell(p.y, uy), iz = noise_cell(p.z, uz);
  float3 u = make_f3(ux, uy, uz);
  uint32_t hs = noise_seed_hash(seed);
  float best = SDF_FLT_MAX;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        float3 r = u - (make_f3(float(dx), float(dy), float(dz)) +
                        cell_jitter(noise_lattice_hash(hs, ix + dx, iy + dy, iz + dz)));
        best = min_f(best, dot(r, r));
      }
  float dmin = min_f(min_f(min_f(1.0f + ux, 2.0f - ux), min_f(1.0f + uy, 2.0f - uy)), min_f(1.0f + uz, 2.0f - uz));
  return min_f(sqrtf(best), dmin);
}
