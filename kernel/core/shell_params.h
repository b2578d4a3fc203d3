// The shell's quantities, derived from DisplacementParams in this one place
// (design.md, "The surface"): for F_i(p) = DE_i(p) - r + h(p),
//
//   offset     r          the shell offset (a negative DisplacementParams::offset means r = H)
//   bound      H          sup |h|
//   reach      r + H      every zero of F_i lies within it of primitive i's base shape:
//                         the growth of its box, the radius of its prism and shell pieces
//   lip_h      Lip(h)     the Lipschitz constant of h (DisplacementParams::lipschitz)
//   step_rate  1 + Lip(h) the Lipschitz constant of F_i (DE_i is 1-Lipschitz): a step of
//                         F_i / step_rate never passes a zero (MarchSettings::step_rate)
//
// DisplacementParams from make_displacement carry r >= 0 and the derived H; a
// hand-filled one is trusted for H only where it is at least the derived
// bound, so a box never misses a zero because of it.
#pragma once
#include "displacement.h"

struct ShellParams {
  float offset;     // r >= 0
  float bound;      // H >= 0
  float reach;      // r + H
  float lip_h;      // Lip(h)
  float step_rate;  // 1 + Lip(h)
};

SDF_DEVICE ShellParams make_shell_params(const SDF_PRIVATE DisplacementParams& d) {
  ShellParams s;
  s.bound = fmaxf(d.bound, displacement_bound_of(d));
  s.offset = d.offset < 0.0f ? s.bound : d.offset;
  s.reach = s.offset + s.bound;
  s.lip_h = d.lipschitz;
  s.step_rate = 1.0f + d.lipschitz;
  return s;
}
