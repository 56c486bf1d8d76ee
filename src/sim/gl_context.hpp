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
  [[nodiscard]] virtual std::string backend() const = 0;
  /// Tries EGL (device, then surfaceless platform), then OSMesa.
  /// VIRESKILL_GL=egl|osmesa forces one. environment_error when none works.
  static Result<std::unique_ptr<GlContext>> create();
};

}  // namespace vireskill::sim::detail
