// Fuzz target for URDF loading (RobotModel::from_urdf_string): any text is an
// arm or a typed error with a message, never a crash. Both chains the
// corpus files name are tried; an arm that loads answers forward
// kinematics and IK with finite numbers or a typed error.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "vireskill/motion/robot_model.hpp"

using namespace vireskill;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const auto& [base, tip] : {std::pair{"panda_link0", "panda_hand"}, std::pair{"base", "fore"}}) {
    auto m = RobotModel::from_urdf_string(text, base, tip, {}, "fuzz.urdf");
    if (!m) {
      if (m.error().message.empty()) __builtin_trap();
      const auto c = m.error().code;
      if (c != ErrorCode::parse_error && c != ErrorCode::not_found && c != ErrorCode::invalid_argument) __builtin_trap();
      continue;
    }
    if (m->dof() < 1) __builtin_trap();
    const Pose p = m->forward(m->home());
    if (!p.position.allFinite()) __builtin_trap();
    IkOptions o;
    o.restarts = 1;
    o.max_iterations = 20;
    auto q = m->inverse(p, m->home(), o);
    if (q && !m->within_limits(*q)) __builtin_trap();
    (void)m->self_collision(m->home());
  }
  return 0;
}
