#pragma once
// Private: one headless OpenGL context per environment (EGL preferred, OSMesa fallback).

#include <memory>
#include <string>

#include "vireskill/core/error.hpp"

namespace vireskill::sim::detail {

class GlContext {
 public:
  virtual ~GlContext() = default;
  /// Make this context current on the calling thread.
  virtual bool make_current() = 0;
  /// Detach it from the calling thread again. A context can be current on one
  /// thread only, and an Environment may be used from different threads one
  /// after another (a Python host's worker, the loop's workers), so it is
  /// only ever current for the duration of one use (CurrentGl).
  virtual void release() = 0;
  [[nodiscard]] virtual std::string backend() const = 0;
  /// Tries EGL (device, then surfaceless platform), then OSMesa.
  /// VIRESKILL_GL=egl|osmesa forces one. environment_error when none works.
  static Result<std::unique_ptr<GlContext>> create();
};

/// The context current on this thread for one scope (render, load, free).
class CurrentGl {
 public:
  explicit CurrentGl(GlContext* gl) : gl_(gl), ok_(gl && gl->make_current()) {}
  ~CurrentGl() {
    if (ok_) gl_->release();
  }
  CurrentGl(const CurrentGl&) = delete;
  CurrentGl& operator=(const CurrentGl&) = delete;
  [[nodiscard]] bool ok() const { return ok_; }

 private:
  GlContext* gl_;
  bool ok_;
};

}  // namespace vireskill::sim::detail
