// Cancellation and phase reporting shared by the scene build (packing,
// shell pieces), the BVH build and the render loop. The builders run on a
// worker thread; the caller's thread reads the phase for progress reports
// and sets `cancel`, which every long loop polls (per chunk in parallel
// loops) so a build stops within a fraction of a second.
#pragma once
#include <atomic>
#include <chrono>
#include <stdexcept>

namespace sdf {

struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("render cancelled") {}
};

enum class RenderPhase : int { Packing = 0, ShellPieces = 1, Bvh = 2, Rendering = 3 };

// "packing", "shell_pieces", "bvh", "rendering".
inline const char* phase_name(RenderPhase p) {
  switch (p) {
    case RenderPhase::Packing: return "packing";
    case RenderPhase::ShellPieces: return "shell_pieces";
    case RenderPhase::Bvh: return "bvh";
    case RenderPhase::Rendering: return "rendering";
  }
  return "rendering";
}

constexpr int kBuildPhases = 3;  // packing, shell pieces (or prisms), BVH

struct BuildMonitor {
  std::atomic<bool> cancel{false};
  std::atomic<int> phase{int(RenderPhase::Packing)};
  // Wall seconds spent in each build phase, summed at every enter() on the
  // builder's thread; read once the build is over.
  double phase_seconds[kBuildPhases] = {0.0, 0.0, 0.0};

  bool cancelled() const { return cancel.load(std::memory_order_relaxed); }
  void enter(RenderPhase p) {
    const auto now = std::chrono::steady_clock::now();
    const int current = phase.load(std::memory_order_relaxed);
    if (current < kBuildPhases) phase_seconds[current] += std::chrono::duration<double>(now - entered_).count();
    entered_ = now;
    phase.store(int(p), std::memory_order_relaxed);
  }

 private:
  std::chrono::steady_clock::time_point entered_ = std::chrono::steady_clock::now();
};

// Null-safe helpers for builders that may run without a monitor.
inline bool build_cancelled(const BuildMonitor* m) { return m != nullptr && m->cancelled(); }
inline void throw_if_cancelled(const BuildMonitor* m) {
  if (build_cancelled(m)) throw Cancelled();
}
inline void enter_phase(BuildMonitor* m, RenderPhase p) {
  if (m != nullptr) m->enter(p);
}

}  // namespace sdf
