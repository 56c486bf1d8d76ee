#include "sim/mujoco_errors.hpp"

#include <mujoco/mujoco.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "vireskill/core/log.hpp"

namespace vireskill::sim::detail {
namespace {

using Hook = void (*)(const char*);

thread_local MujocoTrap* t_trap = nullptr;
thread_local char t_message[1024] = "";

std::mutex g_chain_mutex;
Hook g_host_error = nullptr;    // the handler the host had before ours
Hook g_host_warning = nullptr;

void error_hook(const char* message) {
  if (MujocoTrap* trap = t_trap) {
    std::snprintf(t_message, sizeof t_message, "%s", message ? message : "unknown MuJoCo error");
    std::longjmp(trap->jump, 1);
  }
  Hook host = nullptr;
  {
    std::lock_guard lock(g_chain_mutex);
    host = g_host_error;
  }
  if (host) {
    host(message);
    return;
  }
  // MuJoCo's behaviour without a handler: report and exit.
  std::fprintf(stderr, "ERROR: %s\n", message ? message : "");
  std::exit(EXIT_FAILURE);
}

void warning_hook(const char* message) {
  if (t_trap) {
    log(LogLevel::warning, "sim.mujoco", message ? message : "");
    return;
  }
  Hook host = nullptr;
  {
    std::lock_guard lock(g_chain_mutex);
    host = g_host_warning;
  }
  if (host) host(message);
  else std::printf("WARNING: %s\n\n", message ? message : "");  // MuJoCo's default
}

}  // namespace

MujocoTrap*& current_mujoco_trap() { return t_trap; }
const char* trapped_mujoco_message() { return t_message; }

void chain_mujoco_hooks() {
  std::lock_guard lock(g_chain_mutex);
  if (mju_user_error != &error_hook) {
    g_host_error = mju_user_error;
    mju_user_error = &error_hook;
  }
  if (mju_user_warning != &warning_hook) {
    g_host_warning = mju_user_warning;
    mju_user_warning = &warning_hook;
  }
}

}  // namespace vireskill::sim::detail
