// Range checks of render settings and displacement parameters, shared by
// the command line, the Python module and the add-on (through the module).
#pragma once
#include "core/displacement.h"
#include "host/render.h"

namespace sdf {

// Each throws std::invalid_argument naming the parameter, its value and the
// allowed range.
void check_render_settings(const RenderSettings& settings);
void check_displacement(const DisplacementParams& displacement);

}  // namespace sdf
