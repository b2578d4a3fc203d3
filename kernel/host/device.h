// The sample passes of one frame over a built scene (render.cpp), used by
// RenderSession::render.
#pragma once
#include "core/kernel_data.h"
#include "device/cpu/embree_accel.h"
#include "host/render.h"

namespace sdf {

struct FrameInputs {
  const KernelData* kd = nullptr;  // kd->width / height: the full image
  const EmbreeAccel* accel = nullptr;
  PixelRect rect;                  // the pixels traced
  int spp = 1;
  double time_limit = 0.0;         // seconds from the start of the passes, 0: none
  bool transparent_background = false;
};

// Renders rect's pixels with the callbacks served on this thread. The Image
// holds rect (x_offset, y_offset, full size set); stats: seconds, rays,
// march steps, samples_done, time_limited, cancelled, and a warning for
// discarded non-finite samples. Throws Cancelled when cancelled without
// keep_partial.
Image render_frame(const FrameInputs& in, const RenderCallbacks& callbacks);

}  // namespace sdf
