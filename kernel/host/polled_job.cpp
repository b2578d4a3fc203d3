#include "host/polled_job.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <future>

namespace sdf {

void PollState::offer_preview(std::unique_ptr<Image> image) {
  std::lock_guard<std::mutex> lock(mutex_);
  preview_ = std::move(image);  // an unserved older one is dropped: only the latest matters
}

std::unique_ptr<Image> PollState::take_preview() {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::move(preview_);
}

void run_polled(PollState& state, const RenderCallbacks& cb, const std::function<void()>& work) {
  std::future<void> done = std::async(std::launch::async, work);
  std::exception_ptr callback_error;
  auto fail = [&] {
    callback_error = std::current_exception();
    state.monitor.cancel = true;
  };
  while (done.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
    if (state.monitor.cancelled()) continue;
    if (std::unique_ptr<Image> preview = state.take_preview(); preview && cb.preview) {
      try {
        cb.preview(std::move(*preview));
      } catch (...) {
        fail();
        continue;
      }
    }
    if (!cb.progress) continue;
    try {
      float f = state.fraction ? std::clamp(state.fraction(), 0.0f, 1.0f) : 0.0f;
      if (!cb.progress(f, RenderPhase(state.monitor.phase.load()))) state.monitor.cancel = true;
    } catch (...) {
      fail();
    }
  }
  std::exception_ptr work_error;
  try {
    done.get();
  } catch (...) {
    work_error = std::current_exception();
  }
  if (callback_error) std::rethrow_exception(callback_error);
  if (work_error) std::rethrow_exception(work_error);
  // A preview the worker offered just before it ended is still served:
  // with fast passes it may be the only one.
  if (std::unique_ptr<Image> preview = state.take_preview(); preview && cb.preview && !state.monitor.cancelled())
    cb.preview(std::move(*preview));
}

}  // namespace sdf
