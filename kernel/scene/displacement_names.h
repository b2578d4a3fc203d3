// Host-side names and validation for the displacement operators and distance
// estimators: what the command line, the Python bindings and the Blender
// add-on show and accept. The kernel core only ever sees the integer values.
#pragma once
#include <cmath>
#include <sstream>
#include <string>

#include "core/displacement.h"
#include "core/distance.h"

namespace sdf {

inline const char* displacement_op_name(int op) {
  switch (op) {
    case SDF_OP_NONE:
      return "none";
    case SDF_OP_SINXYZ:
      return "sinxyz";
    case SDF_OP_FBM:
      return "fbm";
    case SDF_OP_CELLS:
      return "cells";
    case SDF_OP_RIDGED:
      return "ridged";
    default:
      return "unknown";
  }
}

// -1 if the name is unknown. Names are exact and lower case.
inline int displacement_op_from_name(const std::string& name) {
  for (int op = 0; op < SDF_OP_COUNT; ++op)
    if (name == displacement_op_name(op)) return op;
  return -1;
}

inline const char* distance_kind_name(int kind) {
  switch (kind) {
    case SDF_DE_TRIANGLE:
      return "triangle";
    case SDF_DE_SPHERE:
      return "sphere";
    case SDF_DE_BOX:
      return "box";
    default:
      return "unknown";
  }
}

inline int distance_kind_from_name(const std::string& name) {
  for (int kind = 0; kind < SDF_DE_COUNT; ++kind)
    if (name == distance_kind_name(kind)) return kind;
  return -1;
}

// Comma-separated list of the valid names, for error messages and help text.
inline std::string displacement_op_names() {
  std::string s;
  for (int op = 0; op < SDF_OP_COUNT; ++op) s += std::string(op ? ", " : "") + displacement_op_name(op);
  return s;
}

inline std::string distance_kind_names() {
  std::string s;
  for (int k = 0; k < SDF_DE_COUNT; ++k) s += std::string(k ? ", " : "") + distance_kind_name(k);
  return s;
}

namespace detail {
inline std::string bad_param(const char* name, double value, const char* allowed) {
  std::ostringstream os;
  os << "displacement " << name << " = " << value << " is out of range: " << allowed;
  return os.str();
}
}  // namespace detail

// "" if the parameters are valid, else a message naming the first bad one, its
// value and the allowed range. freq is checked for every operator but none;
// octaves, lacunarity and gain only for fbm and ridged, which use them. The
// derived bound and Lipschitz constant must not be below what
// make_displacement computes (a hand-filled struct could break the marcher).
inline std::string displacement_check(const DisplacementParams& d) {
  if (d.op < 0 || d.op >= SDF_OP_COUNT) {
    std::ostringstream os;
    os << "displacement op = " << d.op << " is unknown: must be 0.." << SDF_OP_COUNT - 1 << " ("
       << displacement_op_names() << ")";
    return os.str();
  }
  if (!(d.scale >= 0.0f && d.scale <= 1.0e6f)) return detail::bad_param("scale", d.scale, "must be in [0, 1e6]");
  if (d.op != SDF_OP_NONE && !(std::isfinite(d.freq) && d.freq > 0.0f && d.freq <= 1.0e6f))
    return detail::bad_param("freq", d.freq, "must be in (0, 1e6]");
  if (d.op == SDF_OP_FBM || d.op == SDF_OP_RIDGED) {
    if (d.octaves < 1 || d.octaves > SDF_MAX_OCTAVES)
      return detail::bad_param("octaves", d.octaves, "must be an integer in [1, 16]");
    if (!(d.lacunarity >= 1.0f && d.lacunarity <= 4.0f))
      return detail::bad_param("lacunarity", d.lacunarity, "must be in [1, 4]");
    if (!(d.gain > 0.0f && d.gain < 1.0f)) return detail::bad_param("gain", d.gain, "must be in (0, 1)");
  }
  if (!((d.offset >= 0.0f && d.offset <= 1.0e6f) || d.offset == -1.0f))
    return detail::bad_param("offset", d.offset, "must be in [0, 1e6], or -1 for automatic (r = H)");
  float H = displacement_bound_of(d), L = displacement_lipschitz_of(d);
  if (!(d.bound >= H)) {
    std::ostringstream os;
    os << "displacement bound = " << d.bound << " is below the derived amplitude bound " << H
       << ": build the parameters with make_displacement";
    return os.str();
  }
  if (!(d.lipschitz >= L)) {
    std::ostringstream os;
    os << "displacement lipschitz = " << d.lipschitz << " is below the derived Lipschitz bound " << L
       << ": build the parameters with make_displacement";
    return os.str();
  }
  return "";
}

}  // namespace sdf
