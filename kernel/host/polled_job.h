// Runs long work (a scene build, the sample passes) on a worker thread while
// the calling thread serves the callbacks: progress at least 4 times a
// second, previews the worker hands over, and cancellation.
#pragma once
#include <functional>
#include <memory>
#include <mutex>

#include "host/render.h"

namespace sdf {

struct PollState {
  BuildMonitor monitor;             // cancel flag and phase, shared with the builders
  std::function<float()> fraction;  // read on the calling thread; empty: 0

  // The worker stores a preview here; the calling thread takes it.
  void offer_preview(std::unique_ptr<Image> image);
  std::unique_ptr<Image> take_preview();

 private:
  std::mutex mutex_;
  std::unique_ptr<Image> preview_;
};

// Calls work() on a worker thread and waits for it, calling the callbacks
// about every 50 ms meanwhile. A false return from progress, or an exception
// from either callback, sets state.monitor.cancel (the callbacks are not
// called again). Afterwards rethrows the callbacks' exception, else the
// work's (Cancelled from a cancelled build). A preview still pending when
// the work ends is served then.
void run_polled(PollState& state, const RenderCallbacks& callbacks, const std::function<void()>& work);

}  // namespace sdf
