#include <catch2/catch.hpp>
#include <thread>

#include "vireskill/core/control.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/version.hpp"

using namespace vireskill;

TEST_CASE("Skill content hash covers plan and code, not provenance", "[core]") {
  Skill a;
  a.task_id = "t";
  a.plan.steps = {{"grasp the cup"}};
  a.code[{LmpKind::composer, "grasp the cup"}] = "x = 1";
  Skill b = a;
  b.provenance.iteration = 9;
  CHECK(a.content_hash() == b.content_hash());
  b.code[{LmpKind::composer, "grasp the cup"}] = "x = 2";
  CHECK(a.content_hash() != b.content_hash());
  Skill c = a;
  c.plan.steps = {{"grasp the cu"}, {"p"}};
  CHECK(a.content_hash() != c.content_hash());
  CHECK(a.content_hash().size() == 16);
}

TEST_CASE("LmpKind names round-trip", "[core]") {
  for (auto k : {LmpKind::planner, LmpKind::composer, LmpKind::parse_query_obj, LmpKind::affordance,
                 LmpKind::avoidance, LmpKind::rotation, LmpKind::velocity, LmpKind::gripper}) {
    auto back = lmp_kind_from_string(to_string(k));
    REQUIRE(back);
    CHECK(*back == k);
  }
  CHECK(to_string(LmpKind::affordance) == "get_affordance_map");
  CHECK_FALSE(lmp_kind_from_string("exec"));
}

TEST_CASE("Aabb helpers", "[core]") {
  Aabb box{{0, 0, 0}, {1, 2, 3}};
  CHECK(box.valid());
  CHECK(box.center().isApprox(Eigen::Vector3d(0.5, 1, 1.5)));
  CHECK(box.contains({1, 2, 3}));
  CHECK_FALSE(box.contains({1.1, 0, 0}));
  CHECK(box.contains({1.1, 0, 0}, 0.2));
  CHECK(Aabb::of({}).valid() == false);
  auto b = Aabb::of({{1, 1, 1}, {-1, 2, 0}});
  CHECK(b.min.isApprox(Eigen::Vector3d(-1, 1, 0)));
  CHECK(b.max.isApprox(Eigen::Vector3d(1, 2, 1)));
  CHECK(b.overlaps(box));
  Aabb nan_box{{0, 0, 0}, {std::nan(""), 1, 1}};
  CHECK_FALSE(nan_box.valid());
}

TEST_CASE("CallControl reports stop and deadline", "[core]") {
  CallControl c;
  CHECK_FALSE(c.should_stop());
  std::stop_source src;
  c.stop = src.get_token();
  CHECK_FALSE(c.should_stop());
  src.request_stop();
  CHECK(c.should_stop());
  CallControl d = CallControl{}.within(std::chrono::milliseconds(-1));
  CHECK(d.expired());
  CallControl e = CallControl{}.within(std::chrono::hours(1));
  CHECK_FALSE(e.expired());
  CHECK(e.within(std::chrono::hours(2)).deadline == e.deadline);  // keeps the sooner one
}

TEST_CASE("The log sink is replaceable and filters by level", "[core][log]") {
  struct Seen {
    LogLevel level;
    std::string message, source;
  };
  std::vector<Seen> seen;
  set_log_sink([&](LogLevel l, std::string_view m, std::string_view s) {
    seen.push_back({l, std::string(m), std::string(s)});
  });
  set_log_level(LogLevel::info);
  log(LogLevel::debug, "test", "dropped");
  log(LogLevel::info, "test.src", "kept");
  log(LogLevel::error, "test", "also kept");
  set_log_level(LogLevel::warning);
  set_log_sink(nullptr);
  REQUIRE(seen.size() == 2);
  CHECK(seen[0].message == "kept");
  CHECK(seen[0].source == "test.src");
  CHECK(seen[1].level == LogLevel::error);
}

TEST_CASE("Run-time version matches the header", "[core]") {
  CHECK(version_number() == VIRESKILL_VERSION_NUMBER);
  CHECK(std::string(version_string()) == VIRESKILL_VERSION_STRING);
}
