// Errors, versions, memory and cancellation: the conventions every other
// entry point relies on.
#include <cstdlib>

#include "capi/src/internal.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/version.hpp"

namespace vireskill::capi {
namespace {
struct LastError {
  int code = VSK_OK;
  std::string message;
};
thread_local LastError t_last;
}  // namespace

int to_code(ErrorCode code) { return -static_cast<int>(code); }

int set_error(const Error& e) {
  t_last.code = to_code(e.code);
  t_last.message = e.describe();
  return t_last.code;
}
int set_error(ErrorCode code, std::string message) { return set_error(Error{code, std::move(message)}); }
void clear_error() {
  t_last.code = VSK_OK;
  t_last.message.clear();
}

char* duplicate(const std::string& text) {
  char* out = static_cast<char*>(std::malloc(text.size() + 1));
  if (!out) throw std::bad_alloc();
  std::memcpy(out, text.data(), text.size());
  out[text.size()] = '\0';
  return out;
}

}  // namespace vireskill::capi

using namespace vireskill;
using namespace vireskill::capi;

extern "C" {

int vsk_version_number(void) { return version_number(); }
const char* vsk_version_string(void) { return version_string(); }
const char* vsk_last_error_message(void) { return t_last.message.c_str(); }
int vsk_last_error_code(void) { return t_last.code; }

const char* vsk_error_code_name(int code) {
  if (code == VSK_OK) return "ok";
  if (code > 0 || code < VSK_EBUSY) return "unknown";
  // to_string views string literals: NUL-terminated static storage.
  return to_string(static_cast<ErrorCode>(-code)).data();
}

void vsk_free(void* pointer) { std::free(pointer); }

int vsk_set_log_callback(vsk_log_callback callback, void* user_data, int32_t min_level) {
  return guarded([&]() -> int {
    if (min_level < VSK_LOG_DEBUG || min_level > VSK_LOG_ERROR)
      return set_error(ErrorCode::invalid_argument, "min_level must be VSK_LOG_DEBUG .. VSK_LOG_ERROR (0..3), got " +
                                                        std::to_string(min_level));
    set_log_level(static_cast<LogLevel>(min_level));
    if (!callback) {
      set_log_sink(nullptr);
      return VSK_OK;
    }
    set_log_sink([callback, user_data](LogLevel level, std::string_view message, std::string_view source) {
      const std::string m(message), s(source);
      callback(user_data, static_cast<int32_t>(level), s.c_str(), m.c_str());
    });
    return VSK_OK;
  });
}

int vsk_cancel_create(vsk_cancel** out) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = new vsk_cancel();
    return VSK_OK;
  });
}
int vsk_cancel_request(vsk_cancel* cancel) {
  return guarded([&]() -> int {
    VSK_REQUIRE(cancel);
    cancel->source.request_stop();
    return VSK_OK;
  });
}
void vsk_cancel_destroy(vsk_cancel* cancel) { delete cancel; }

}  // extern "C"
