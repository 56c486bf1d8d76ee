#include <catch2/catch.hpp>
#include <iostream>
#include "scripted.hpp"
using namespace vireskill;
using namespace vireskill::sim;
TEST_CASE("probe") {
  MujocoEnvironmentOptions o; o.frame_rate_hz = 0;
  auto created = MujocoEnvironment::create(o);
  REQUIRE(created.ok());
  auto env = std::move(created).value();
  Task t; t.id = "object/red_block_in_basket";
  for (int seed = 0; seed < 5; ++seed) {
    auto info = env->reset(t, seed);
    if (!info) { std::cout << info.error().describe() << "\n"; FAIL(); }
    scripted::Script s(*env);
    bool ok = s.pick("red block");
    auto st = *env->state();
    std::cout << "seed " << seed << " pick ok " << ok << " held " << (st.held ? *st.held : "-") << " ee z " << st.end_effector.pose.position.z() << " block z " << st.find("red block")->aabb.min.z() << "\n";
    ok = s.place("red block", s.object("basket").aabb.center().head<2>(), s.object("basket").aabb.min.z() + 0.03, 0.26);
    REQUIRE(env->idle(0.5).ok());
    st = *env->state();
    for (auto& [k,v] : st.predicates) std::cout << "  " << k << " = " << v << "\n";
    std::cout << " success " << env->success() << " t=" << env->sim_time() << "\n";
  }
}
