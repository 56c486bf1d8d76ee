#pragma once
// Cancellation, deadlines and usage accounting for long calls (OMPL's
// termination-condition idea).

#include <chrono>
#include <memory>
#include <stop_token>

namespace vireskill {

class UsageMeter;

using Clock = std::chrono::steady_clock;

/// Passed to every long operation. Default: never cancelled, no deadline.
struct CallControl {
  std::stop_token stop;                            ///< request_stop() on its source cancels the call
  Clock::time_point deadline = Clock::time_point::max();
  /// When set, every model call made under this control is counted here
  /// (core/usage.hpp). Shared: copies of the control count into one meter.
  std::shared_ptr<UsageMeter> usage;

  [[nodiscard]] bool stop_requested() const { return stop.stop_requested(); }
  [[nodiscard]] bool expired() const { return deadline != Clock::time_point::max() && Clock::now() >= deadline; }
  [[nodiscard]] bool should_stop() const { return stop_requested() || expired(); }

  /// A control whose deadline is `timeout` from now (or the existing one, if sooner).
  [[nodiscard]] CallControl within(Clock::duration timeout) const {
    CallControl c = *this;
    const auto d = Clock::now() + timeout;
    if (d < c.deadline) c.deadline = d;
    return c;
  }
};

}  // namespace vireskill
