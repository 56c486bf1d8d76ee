#include <catch2/catch.hpp>
#include <cstdlib>
#include <iostream>
#include "vireskill/core/log.hpp"
#include "solutions.hpp"
using namespace vireskill;
using namespace vireskill::sim;
TEST_CASE("probe", "[.probe]") {
  MujocoEnvironmentOptions o; o.frame_rate_hz = 0; o.rendering = false;
  auto created = MujocoEnvironment::create(o);
  REQUIRE(created.ok());
  auto env = std::move(created).value();
  auto suite = load_builtin_suite();
  REQUIRE(suite.ok());
  if (std::getenv("PROBE_VERBOSE")) set_log_level(LogLevel::debug);
  const char* only = std::getenv("PROBE_TASK");
  for (const auto& def : *suite) {
    if (only && def.task.id.find(only) == std::string::npos) continue;
    int wins = 0;
    std::string fails;
    for (int seed = 0; seed < 10; ++seed) {
      auto info = env->reset(def, seed);
      if (!info) { std::cout << def.task.id << " " << info.error().describe() << "\n"; break; }
      scripted::Script s(*env);
      bool ran = scripted::solutions().at(def.task.id)(s);
      REQUIRE(env->idle(0.5).ok());
      bool ok = env->success();
      wins += ok;
      if (!ok) {
        fails += " s" + std::to_string(seed) + (ran ? "" : "(run!)");
        if (std::getenv("PROBE_VERBOSE")) {
          auto st = *env->state();
          for (auto& [k, v] : st.predicates) std::cout << "    " << k << "=" << v << "\n";
          for (auto& [k, v] : st.joints) std::cout << "    joint " << k << "=" << v << "\n";
          for (auto& o : st.objects) std::cout << "    " << o.name << " z " << o.aabb.min.z() << ".." << o.aabb.max.z() << "\n";
          std::cout << "    ee " << st.end_effector.pose.position.transpose() << "\n";
        }
      }
    }
    std::cout << def.task.id << ": " << wins << "/10" << fails << "\n";
  }
}
