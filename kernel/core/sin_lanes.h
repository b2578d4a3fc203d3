// Sine and cosine of four arguments at once, for sinxyz's three sines per
// evaluation of h (the march's hot path: glibc's sinf, one lane at a time,
// was a tenth of the render time of sinxyz large on the bunny). The same
// polynomials on every backend, so CPU, CUDA and Metal evaluate the same h.
//
// Reduction to [-pi/4, pi/4] by the nearest even multiple j of pi/4 with
// pi/4 split in three (Cody and Waite; the constants of Moshier's Cephes
// sinf): j DP1 and j DP2 are exact while |x| < 8192, and the error stays
// within 1e-7 of the true sine and cosine there (9.2e-8 over 2M arguments
// against double precision: SinLanes tests). Lanes beyond that, or NaN, take libm's sinf and cosf,
// one at a time. |result| <= 1 always: sin_range's bounds hold for it.
#pragma once
#include "lanes.h"

#define SDF_SIN_LANES_MAX 8192.0f

// The minimax polynomials of sin and cos on [-pi/4, pi/4] (Cephes sinf).
SDF_DEVICE lanes_f sin_poly(lanes_f r, lanes_f z) {
  return r + r * z * ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f);
}
SDF_DEVICE lanes_f cos_poly(lanes_f z) {
  return 1.0f - 0.5f * z +
         z * z * ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f);
}

SDF_DEVICE void sincos_lanes(lanes_f x, SDF_PRIVATE lanes_f& s, SDF_PRIVATE lanes_f& c) {
  const lanes_u sign_bit = lanes_splat(0x80000000u);
  const lanes_f ax = lanes_abs(x);
  const lanes_f zero = lanes_splat(0.0f), one = lanes_splat(1.0f);
  // Any lane out of range (or NaN): the fallback, after the lanes' work
  // (the reduction below would be garbage there, never a trap).
  const float far = lanes_hmax(lanes_select(lanes_less(ax, lanes_splat(SDF_SIN_LANES_MAX)), zero, one));
  // j: ax * 4 / pi truncated, rounded up to even; octant j mod 8 in {0, 2, 4, 6}.
  lanes_i j = lanes_trunc(ax * 1.27323954473516f);
  j = j + (j & 1);
  const lanes_f y = lanes_float(j);
  const lanes_f r = ((ax - y * 0.78515625f) - y * 2.4187564849853515625e-4f) - y * 3.77489497744594108e-8f;
  const lanes_f z = r * r;
  const lanes_f ps = sin_poly(r, z), pc = cos_poly(z);
  // Octants 2 and 6 swap the polynomials; 4 and 6 negate sin, 2 and 4 cos.
  const lanes_i swap = lanes_greater(lanes_float(j & 2), zero);
  const lanes_u flip_s = lanes_uint(j & 4) << 29u;
  const lanes_u flip_c = (lanes_uint(j & 4) << 29u) ^ (lanes_uint(j & 2) << 30u);
  s = uint_as_float(float_as_uint(lanes_select(swap, pc, ps)) ^ flip_s ^ (float_as_uint(x) & sign_bit));
  c = uint_as_float(float_as_uint(lanes_select(swap, ps, pc)) ^ flip_c);
  s = lanes_clamp(s, -1.0f, 1.0f);
  c = lanes_clamp(c, -1.0f, 1.0f);
  if (far > 0.0f) {
    for (int i = 0; i < 4; ++i) {
      if (ax[i] < SDF_SIN_LANES_MAX) continue;
      s[i] = sinf(x[i]);
      c[i] = cosf(x[i]);
    }
  }
}

SDF_DEVICE lanes_f sin_lanes(lanes_f x) {
  lanes_f s, c;
  sincos_lanes(x, s, c);
  return s;
}
