#pragma once
// Private: what every C ABI entry point shares — the thread-local last error,
// the guard that turns anything thrown into a code, and the handle structs.

#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <stop_token>
#include <string>
#include <vector>

#include "vireskill/core/environment.hpp"
#include "vireskill/core/frame.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/robot_model.hpp"
#include "vireskill/vireskill.h"

namespace vireskill::capi {

/// A host's frame as the library's Frame: the struct's version checked, RGB
/// required, depth, masks, labels and the camera taken when given (each
/// checked: sizes, at most 255 labels, mask values that name a label, a
/// finite camera with a rotation whose columns are unit and orthogonal).
/// `what` names the frame in messages ("frame 3").
Result<Frame> frame_from_c(const vsk_frame& frame, const std::string& what);
/// Fills `out` (whose struct_size the caller set) with views of `frame`;
/// `labels` receives the label pointers and must outlive the views.
/// version_mismatch for an unknown struct_size.
Result<void> frame_to_c(const Frame& frame, vsk_frame& out, std::vector<const char*>& labels);

/// Records `e` as this thread's last error; returns its C code.
int set_error(const Error& e);
int set_error(ErrorCode code, std::string message);
void clear_error();

/// Runs an entry point's body: its int result, or the error of anything it throws.
template <class F>
int guarded(F&& body) noexcept {
  try {
    clear_error();
    return static_cast<int>(body());
  } catch (const std::bad_alloc&) {
    return set_error(ErrorCode::internal, "out of memory");
  } catch (const std::exception& e) {
    return set_error(ErrorCode::internal, std::string("unexpected exception: ") + e.what());
  } catch (...) {
    return set_error(ErrorCode::internal, "unexpected exception");
  }
}

/// A copy the caller frees with vsk_free.
char* duplicate(const std::string& text);

/// NULL where a pointer is required: VSK_EINVAL naming it.
#define VSK_REQUIRE(pointer) \
  if (!(pointer)) return ::vireskill::capi::set_error(::vireskill::ErrorCode::invalid_argument, #pointer " is NULL")

/// A struct that grew: copies the host's `struct_size` bytes into a
/// zero-initialised current struct, so fields a host compiled against an
/// older header does not know read as 0/NULL. Sizes below `oldest` (the
/// first release's size) or above the current one are VSK_EVERSION.
template <class T>
int read_grown(T& into, const T* options, const char* name, std::size_t oldest) {
  if (!options) return set_error(ErrorCode::invalid_argument, std::string(name) + " is NULL");
  if (options->struct_size < oldest || options->struct_size > sizeof(T))
    return set_error(ErrorCode::version_mismatch,
                     std::string(name) + ".struct_size is " + std::to_string(options->struct_size) +
                         "; this library reads " + std::to_string(oldest) + " to " + std::to_string(sizeof(T)) +
                         " (use its VSK_*_INIT macro)");
  into = T{};
  std::memcpy(&into, options, options->struct_size);
  into.struct_size = sizeof(T);
  return VSK_OK;
}

/// The options struct's size must be one this library knows.
template <class T>
int check_size(const T* options, const char* name) {
  if (!options) return set_error(ErrorCode::invalid_argument, std::string(name) + " is NULL");
  if (options->struct_size != sizeof(T))
    return set_error(ErrorCode::version_mismatch,
                     std::string(name) + ".struct_size is " + std::to_string(options->struct_size) + ", this library knows " +
                         std::to_string(sizeof(T)) + " (use its VSK_*_INIT macro and the header of this library)");
  return VSK_OK;
}

int to_code(ErrorCode code);

/// A host callback's failure: `user`, naming who failed, the host's code and
/// its last_error() text (escaped and bounded; may be NULL).
inline Error host_failure(const std::string& who, int code, const char* host_message) {
  return make_error(ErrorCode::user, who + " failed with code " + std::to_string(code) +
                                         (host_message && *host_message ? ": " + printable(host_message, 500)
                                                                        : std::string()));
}

}  // namespace vireskill::capi

struct vsk_cancel {
  std::stop_source source;
};

/// A host's world (environment.cpp adapts the vtable), or one of ours.
struct vsk_environment {
  std::unique_ptr<vireskill::Environment> env;
};

/// A host's model (models.cpp); shared with the planners made from it.
struct vsk_language_model {
  std::shared_ptr<vireskill::LanguageModel> model;
};

/// Shared: a run borrows the planner and reflector for all its strategies.
struct vsk_planner {
  std::shared_ptr<vireskill::Planner> planner;
};
struct vsk_reflector {
  std::shared_ptr<vireskill::Reflector> reflector;
};

/// A rollout with its frames (its JSON form has no pixels).
struct vsk_rollout {
  vireskill::Rollout rollout;
  /// Set when the library lends a rollout to a host callback (a host
  /// reflector's diagnose): read through view(), never changed, no copy.
  const vireskill::Rollout* borrowed = nullptr;
  [[nodiscard]] const vireskill::Rollout& view() const { return borrowed ? *borrowed : rollout; }
  /// The label pointers vsk_rollout_frame hands out, per frame (built on request).
  mutable std::vector<std::vector<const char*>> label_pointers{};
};

/// Planners and envelopes share their world.
struct vsk_collision_world {
  std::shared_ptr<vireskill::CollisionWorld> world;
};
struct vsk_robot_model {
  vireskill::RobotModel model;
};

/// Shared: retrievers keep their store and embedder alive.
struct vsk_skill_store {
  std::shared_ptr<vireskill::SkillStore> store;
};
struct vsk_embedder {
  std::shared_ptr<vireskill::Embedder> embedder;
};

namespace vireskill::capi {
/// The C form of an optional stop request.
inline CallControl control_of(const vsk_cancel* cancel) {
  CallControl c;
  if (cancel) c.stop = cancel->source.get_token();
  return c;
}
}  // namespace vireskill::capi
