// Headless GL: MuJoCo renders into its own offscreen framebuffer, so a
// surfaceless context is enough.
#include "sim/gl_context.hpp"

#include <cstdlib>
#include <cstring>
#include <vector>

#include "vireskill/core/log.hpp"

#ifdef VIRESKILL_SIM_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#endif
#ifdef VIRESKILL_SIM_HAVE_OSMESA
#include <GL/osmesa.h>
#endif

namespace vireskill::sim::detail {
namespace {

#ifdef VIRESKILL_SIM_HAVE_EGL
class EglContext final : public GlContext {
 public:
  EglContext(EGLDisplay display, EGLContext context) : display_(display), context_(context) {}
  ~EglContext() override {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    // The display is shared by every context in the process: not terminated here.
  }
  bool make_current() override { return eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE; }
  [[nodiscard]] std::string backend() const override { return "egl"; }

  static std::unique_ptr<GlContext> create() {
    EGLDisplay display = EGL_NO_DISPLAY;
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    if (get_platform_display && query_devices) {
      EGLDeviceEXT devices[8];
      EGLint count = 0;
      if (query_devices(8, devices, &count) && count > 0) {
        for (EGLint i = 0; i < count && display == EGL_NO_DISPLAY; ++i) {
          EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
          EGLint major = 0, minor = 0;
          if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) display = d;
        }
      }
    }
    if (display == EGL_NO_DISPLAY && get_platform_display) {
      constexpr EGLenum kSurfaceless = 0x31DD;  // EGL_PLATFORM_SURFACELESS_MESA
      EGLDisplay d = get_platform_display(kSurfaceless, EGL_DEFAULT_DISPLAY, nullptr);
      EGLint major = 0, minor = 0;
      if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) display = d;
    }
    if (display == EGL_NO_DISPLAY) return nullptr;
    const EGLint config_attribs[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
                                     EGL_DEPTH_SIZE, 24, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config;
    EGLint n = 0;
    if (!eglChooseConfig(display, config_attribs, &config, 1, &n) || n < 1) {
      // Surfaceless displays may offer no config with these bits: any GL config will do.
      const EGLint any[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      if (!eglChooseConfig(display, any, &config, 1, &n) || n < 1) return nullptr;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) return nullptr;
    EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
    if (context == EGL_NO_CONTEXT) return nullptr;
    auto out = std::make_unique<EglContext>(display, context);
    if (!out->make_current()) return nullptr;
    return out;
  }

 private:
  EGLDisplay display_;
  EGLContext context_;
};
#endif

#ifdef VIRESKILL_SIM_HAVE_OSMESA
class OsMesaContext final : public GlContext {
 public:
  explicit OsMesaContext(OSMesaContext context) : context_(context), buffer_(64 * 64 * 4) {}
  ~OsMesaContext() override { OSMesaDestroyContext(context_); }
  bool make_current() override {
    return OSMesaMakeCurrent(context_, buffer_.data(), 0x1401 /* GL_UNSIGNED_BYTE */, 64, 64) != 0;
  }
  [[nodiscard]] std::string backend() const override { return "osmesa"; }
  static std::unique_ptr<GlContext> create() {
    OSMesaContext context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
    if (!context) return nullptr;
    auto out = std::make_unique<OsMesaContext>(context);
    if (!out->make_current()) return nullptr;
    return out;
  }

 private:
  OSMesaContext context_;
  std::vector<unsigned char> buffer_;
};
#endif

}  // namespace

Result<std::unique_ptr<GlContext>> GlContext::create() {
  const char* forced = std::getenv("VIRESKILL_GL");
  const std::string want = forced ? forced : "";
#ifdef VIRESKILL_SIM_HAVE_EGL
  if (want.empty() || want == "egl") {
    if (auto c = EglContext::create()) return Result<std::unique_ptr<GlContext>>(std::move(c));
    log(LogLevel::info, "sim.gl", "EGL context unavailable; trying OSMesa");
  }
#endif
#ifdef VIRESKILL_SIM_HAVE_OSMESA
  if (want.empty() || want == "osmesa") {
    if (auto c = OsMesaContext::create()) return Result<std::unique_ptr<GlContext>>(std::move(c));
  }
#endif
  return make_error(ErrorCode::environment_error,
                    "no headless OpenGL context (tried EGL and OSMesa); create the environment with rendering = false");
}

}  // namespace vireskill::sim::detail
