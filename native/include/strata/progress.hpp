// Strata core: progress and cancellation for long calls.
//
// The binding runs a long call on a worker thread and polls `fraction` from Blender's main
// thread (progress bar); Esc in Blender sets `cancel`. Long loops call step() now and then
// and return Status::cancelled() when it says so. A null Progress* is always allowed.
#pragma once

#include <atomic>

namespace strata {

struct Progress {
  std::atomic<double> fraction{0.0};  // 0..1, monotonic
  std::atomic<bool> cancel{false};

  // record progress; false means "stop now, the user cancelled"
  static bool step(Progress* progress, double value) {
    if (!progress) return true;
    double previous = progress->fraction.load(std::memory_order_relaxed);
    if (value > previous) progress->fraction.store(value > 1.0 ? 1.0 : value, std::memory_order_relaxed);
    return !progress->cancel.load(std::memory_order_relaxed);
  }
  static bool cancelled(const Progress* progress) {
    return progress && progress->cancel.load(std::memory_order_relaxed);
  }
};

}  // namespace strata
