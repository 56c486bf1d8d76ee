#pragma once
// Private: MuJoCo's errors as values, without taking MuJoCo's process-wide
// error hook away from the host.
//
// MuJoCo 2.x reports a fatal error through one global function pointer,
// `mju_user_error`, which must not return into MuJoCo. Like MuJoCo's own
// Python bindings we never throw through MuJoCo's C frames: each call into
// MuJoCo runs under a thread-local trap set with setjmp, and the hook
// longjmps back to it. The hook is chained, not replaced: an error raised
// outside our calls (the host's own use of MuJoCo, on any thread) goes to
// whatever handler the host had installed — or, if it had none, does what
// MuJoCo does without one (print and exit). A host that installs its handler
// after us is chained again at our next call. Warnings are chained the same
// way: ours go to the vireskill log sink, the host's to its handler.

#include <csetjmp>
#include <optional>
#include <string>

#include "vireskill/sim/export.hpp"

namespace vireskill::sim::detail {

struct MujocoTrap {
  std::jmp_buf jump;
  MujocoTrap* outer = nullptr;
};

// Exported for tests/sim only (not part of the installed API).
/// The innermost trap of this thread (nullptr outside mujoco_call).
VIRESKILL_SIM_EXPORT MujocoTrap*& current_mujoco_trap();
/// The message of the last error this thread's trap caught.
VIRESKILL_SIM_EXPORT const char* trapped_mujoco_message();
/// Installs (or re-chains) the hooks; cheap when already in place.
VIRESKILL_SIM_EXPORT void chain_mujoco_hooks();

/// Runs `f`, which must only call MuJoCo's C functions and hold nothing with
/// a destructor (a longjmp skips destructors). Returns MuJoCo's error
/// message if one was raised during it.
template <class F>
[[nodiscard]] std::optional<std::string> mujoco_call(F&& f) {
  chain_mujoco_hooks();
  MujocoTrap trap;
  trap.outer = current_mujoco_trap();
  current_mujoco_trap() = &trap;
  if (setjmp(trap.jump) == 0) {
    f();
    current_mujoco_trap() = trap.outer;
    return std::nullopt;
  }
  current_mujoco_trap() = trap.outer;
  return std::string(trapped_mujoco_message());
}

}  // namespace vireskill::sim::detail
