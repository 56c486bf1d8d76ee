// Headless GL: MuJoCo renders into its own offscreen framebuffer, so a
// surfaceless context is enough.
#include "sim/gl_context.hpp"

#include <cstdlib>
#include <cstring>
#include <vector>

#include "vireskill/core/log.hpp"

#include <dlfcn.h>
#include <mutex>

#ifdef VIRESKILL_SIM_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#endif
#ifdef VIRESKILL_SIM_HAVE_OSMESA
#include <GL/osmesa.h>
#endif

// The GL platform libraries are opened at run time, not linked: MuJoCo's GL
// loader picks the first *GetProcAddress it finds among global symbols, so
// only the backend actually in use may be global (otherwise an OSMesa context
// would be driven through EGL's dispatch). MuJoCo also loads GL once per
// process, so the first backend that works is used by every environment.

namespace vireskill::sim::detail {
namespace {

enum class Backend { none, egl, osmesa };
std::mutex g_backend_mutex;
Backend g_backend = Backend::none;

#ifdef VIRESKILL_SIM_HAVE_EGL
struct EglApi {
  void* lib = nullptr;
  decltype(&eglGetProcAddress) get_proc = nullptr;
  decltype(&eglInitialize) initialize = nullptr;
  decltype(&eglChooseConfig) choose_config = nullptr;
  decltype(&eglBindAPI) bind_api = nullptr;
  decltype(&eglCreateContext) create_context = nullptr;
  decltype(&eglDestroyContext) destroy_context = nullptr;
  decltype(&eglMakeCurrent) make_current = nullptr;
  bool load() {
    if (lib) return true;
    lib = dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!lib) return false;
    get_proc = reinterpret_cast<decltype(get_proc)>(dlsym(lib, "eglGetProcAddress"));
    initialize = reinterpret_cast<decltype(initialize)>(dlsym(lib, "eglInitialize"));
    choose_config = reinterpret_cast<decltype(choose_config)>(dlsym(lib, "eglChooseConfig"));
    bind_api = reinterpret_cast<decltype(bind_api)>(dlsym(lib, "eglBindAPI"));
    create_context = reinterpret_cast<decltype(create_context)>(dlsym(lib, "eglCreateContext"));
    destroy_context = reinterpret_cast<decltype(destroy_context)>(dlsym(lib, "eglDestroyContext"));
    make_current = reinterpret_cast<decltype(make_current)>(dlsym(lib, "eglMakeCurrent"));
    return get_proc && initialize && choose_config && bind_api && create_context && destroy_context && make_current;
  }
};
EglApi g_egl;

class EglContext final : public GlContext {
 public:
  EglContext(EGLDisplay display, EGLContext context) : display_(display), context_(context) {}
  ~EglContext() override {
    g_egl.make_current(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    g_egl.destroy_context(display_, context_);
    // The display is shared by every context in the process: not terminated here.
  }
  bool make_current() override {
    return g_egl.make_current(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE;
  }
  void release() override { g_egl.make_current(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }
  [[nodiscard]] std::string backend() const override { return "egl"; }

  static std::unique_ptr<GlContext> create() {
    if (!g_egl.load()) return nullptr;
    EGLDisplay display = EGL_NO_DISPLAY;
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(g_egl.get_proc("eglGetPlatformDisplayEXT"));
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(g_egl.get_proc("eglQueryDevicesEXT"));
    EGLint major = 0, minor = 0;
    if (get_platform_display && query_devices) {
      EGLDeviceEXT devices[8];
      EGLint count = 0;
      if (query_devices(8, devices, &count) && count > 0) {
        for (EGLint i = 0; i < count && display == EGL_NO_DISPLAY; ++i) {
          EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
          if (d != EGL_NO_DISPLAY && g_egl.initialize(d, &major, &minor)) display = d;
        }
      }
    }
    if (display == EGL_NO_DISPLAY && get_platform_display) {
      constexpr EGLenum kSurfaceless = 0x31DD;  // EGL_PLATFORM_SURFACELESS_MESA
      EGLDisplay d = get_platform_display(kSurfaceless, EGL_DEFAULT_DISPLAY, nullptr);
      if (d != EGL_NO_DISPLAY && g_egl.initialize(d, &major, &minor)) display = d;
    }
    if (display == EGL_NO_DISPLAY) return nullptr;
    // Device displays may offer no configs: MuJoCo draws into its own
    // framebuffer, so a config-less context (EGL_KHR_no_config_context) is fine.
    const EGLint config_attribs[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                                     EGL_DEPTH_SIZE, 24, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint n = 0;
    if (!g_egl.choose_config(display, config_attribs, &config, 1, &n) || n < 1) config = nullptr;
    if (!g_egl.bind_api(EGL_OPENGL_API)) return nullptr;
    EGLContext context = g_egl.create_context(display, config, EGL_NO_CONTEXT, nullptr);
    if (context == EGL_NO_CONTEXT) return nullptr;
    auto out = std::make_unique<EglContext>(display, context);
    if (!out->make_current()) return nullptr;
    out->release();  // made current per use (CurrentGl)
    return out;
  }

 private:
  EGLDisplay display_;
  EGLContext context_;
};
#endif

#ifdef VIRESKILL_SIM_HAVE_OSMESA
struct OsMesaApi {
  void* lib = nullptr;
  decltype(&OSMesaCreateContextExt) create = nullptr;
  decltype(&OSMesaDestroyContext) destroy = nullptr;
  decltype(&OSMesaMakeCurrent) make_current = nullptr;
  bool load() {
    if (lib) return true;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"}) {
      lib = dlopen(name, RTLD_NOW | RTLD_GLOBAL);
      if (lib) break;
    }
    if (!lib) return false;
    create = reinterpret_cast<decltype(create)>(dlsym(lib, "OSMesaCreateContextExt"));
    destroy = reinterpret_cast<decltype(destroy)>(dlsym(lib, "OSMesaDestroyContext"));
    make_current = reinterpret_cast<decltype(make_current)>(dlsym(lib, "OSMesaMakeCurrent"));
    return create && destroy && make_current;
  }
};
OsMesaApi g_osmesa;

class OsMesaContext final : public GlContext {
 public:
  explicit OsMesaContext(OSMesaContext context) : context_(context), buffer_(64 * 64 * 4) {}
  ~OsMesaContext() override { g_osmesa.destroy(context_); }
  bool make_current() override {
    return g_osmesa.make_current(context_, buffer_.data(), 0x1401 /* GL_UNSIGNED_BYTE */, 64, 64) != 0;
  }
  // OSMesaMakeCurrent(NULL, ...) detaches the calling thread's context.
  void release() override { g_osmesa.make_current(nullptr, nullptr, 0, 0, 0); }
  [[nodiscard]] std::string backend() const override { return "osmesa"; }
  static std::unique_ptr<GlContext> create() {
    if (!g_osmesa.load()) return nullptr;
    OSMesaContext context = g_osmesa.create(OSMESA_RGBA, 24, 8, 0, nullptr);
    if (!context) return nullptr;
    auto out = std::make_unique<OsMesaContext>(context);
    if (!out->make_current()) return nullptr;
    out->release();  // made current per use (CurrentGl)
    return out;
  }

 private:
  OSMesaContext context_;
  std::vector<unsigned char> buffer_;
};
#endif

}  // namespace

Result<std::unique_ptr<GlContext>> GlContext::create() {
  std::lock_guard<std::mutex> lock(g_backend_mutex);
  const char* forced = std::getenv("VIRESKILL_GL");
  const std::string want = forced ? forced : "";
#ifdef VIRESKILL_SIM_HAVE_EGL
  if ((g_backend == Backend::none && (want.empty() || want == "egl")) || g_backend == Backend::egl) {
    if (auto c = EglContext::create()) {
      if (g_backend == Backend::none) {
        // Promote EGL's symbols to global so MuJoCo's loader finds eglGetProcAddress.
        dlopen("libEGL.so.1", RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD);
        g_backend = Backend::egl;
      }
      return Result<std::unique_ptr<GlContext>>(std::move(c));
    }
    if (g_backend == Backend::egl) return make_error(ErrorCode::environment_error, "sim: cannot create another EGL context");
    log(LogLevel::info, "sim.gl", "EGL context unavailable; trying OSMesa");
  }
#endif
#ifdef VIRESKILL_SIM_HAVE_OSMESA
  if (g_backend == Backend::none || g_backend == Backend::osmesa) {
    if (want.empty() || want == "osmesa" || g_backend == Backend::osmesa) {
      if (auto c = OsMesaContext::create()) {
        g_backend = Backend::osmesa;
        return Result<std::unique_ptr<GlContext>>(std::move(c));
      }
    }
  }
#endif
  return make_error(ErrorCode::environment_error,
                    "no headless OpenGL context (tried EGL and OSMesa); create the environment with rendering = false");
}

}  // namespace vireskill::sim::detail
