#include <catch2/catch.hpp>
#include <cmath>
#include <thread>

#include "vireskill/core/control.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/core/observation.hpp"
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

namespace {
/// A 20 cm wide drawer front facing -y (its face at y = 0.2, 6 cm high) seen
/// densely, with a 8 cm bar 1 cm high standing `out` m out of the face, its
/// back `gap` m out (posts at its ends span the gap, seen sparsely).
std::vector<Eigen::Vector3d> drawer_front(double out, double gap) {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i <= 40; ++i)
    for (int k = 0; k <= 12; ++k) p.emplace_back(-0.1 + 0.005 * i, 0.2, 0.1 + 0.005 * k);
  for (int i = 0; i <= 16; ++i)
    for (int k = 0; k <= 4; ++k)
      for (double d = gap; d <= out + 1e-9; d += 0.0025) p.emplace_back(-0.04 + 0.005 * i, 0.2 - d, 0.125 + 0.0025 * k);
  for (double x : {-0.04, 0.04})
    for (double d = 0.0; d < gap; d += 0.005) p.emplace_back(x, 0.2 - d, 0.13);
  return p;
}
}  // namespace

TEST_CASE("front_handle_of: what stands out of a front, its depth and the gap behind its bar", "[core][footprint]") {
  const Eigen::Vector3d seen(0.1, -0.9, 0.4);  // a slanted view of a front facing -y
  const auto pts = drawer_front(0.04, 0.03);
  const Eigen::Vector3d n = front_normal_of(pts, seen);
  CHECK(n.x() == Approx(0.0).margin(1e-6));
  CHECK(n.y() == Approx(-1.0).margin(1e-6));
  CHECK(n.z() == 0.0);
  CHECK(front_normal_of(pts, Eigen::Vector3d::UnitZ()).norm() == 0.0);  // seen from above: no front

  // A bar on long posts: room behind it to hook a finger in.
  const auto hook = front_handle_of(pts, seen);
  REQUIRE(hook);
  CHECK(hook->face == Approx(-0.2).margin(1e-9));
  CHECK(hook->depth == Approx(0.04).margin(1e-3));
  CHECK(hook->gap == Approx(0.03).margin(0.003));
  const Aabb box = Aabb::of(hook->points);
  CHECK(box.min.x() == Approx(-0.04).margin(1e-9));
  CHECK(box.max.x() == Approx(0.04).margin(1e-9));
  CHECK(box.min.y() == Approx(0.16).margin(1e-3));
  CHECK(box.max.z() == Approx(0.135).margin(1e-9));

  // A bar on short necks (LIBERO's cabinets): little gap.
  const auto pinch = front_handle_of(drawer_front(0.03, 0.012), seen);
  REQUIRE(pinch);
  CHECK(pinch->depth == Approx(0.03).margin(1e-3));
  CHECK(pinch->gap == Approx(0.012).margin(0.003));

  // A plain box front, and a front whose protrusion spans it all (an open
  // drawer's side walls), have no handle.
  std::vector<Eigen::Vector3d> plain;
  for (int i = 0; i <= 40; ++i)
    for (int k = 0; k <= 12; ++k) plain.emplace_back(-0.1 + 0.005 * i, 0.2, 0.1 + 0.005 * k);
  CHECK_FALSE(front_handle_of(plain, seen));
  std::vector<Eigen::Vector3d> walls = plain;
  for (int i = 0; i <= 40; ++i)
    for (double d = 0.01; d <= 0.04; d += 0.005) walls.emplace_back(-0.1 + 0.005 * i, 0.2 - d, 0.1);
  CHECK_FALSE(front_handle_of(walls, seen));
  CHECK_FALSE(front_handle_of({}, seen));
}

TEST_CASE("footprint_of: the narrow horizontal axis and the extents of a point set", "[core][footprint]") {
  constexpr double kPi = 3.14159265358979323846;
  // A 4 cm x 10 cm box turned by 30 degrees about z (its long side at 30 degrees from +x).
  const double turn = kPi / 6;
  const Eigen::Vector2d along(std::cos(turn), std::sin(turn)), across(-std::sin(turn), std::cos(turn));
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 8; ++j)
      for (double z : {0.0, 0.03}) {
        const Eigen::Vector2d p = Eigen::Vector2d(0.3, -0.1) + along * (-0.05 + 0.005 * i) + across * (-0.02 + 0.005 * j);
        points.emplace_back(p.x(), p.y(), z);
      }
  points.emplace_back(std::nan(""), 0.0, 0.0);  // skipped
  const Footprint f = footprint_of(points);
  CHECK(f.narrow == Approx(0.04).margin(1e-9));
  CHECK(f.wide == Approx(0.10).margin(1e-9));
  CHECK(f.centre.x() == Approx(0.3).margin(1e-9));
  CHECK(f.centre.y() == Approx(-0.1).margin(1e-9));
  // The narrow axis is across the long side: 120 degrees, written as -60 in (-90, 90].
  CHECK(f.narrow_yaw == Approx(turn + kPi / 2 - kPi).margin(1e-9));

  // Axis-aligned: a bar along y has its narrow axis along x (heading 0), one along x at 90 degrees.
  const Footprint y_bar = footprint_of({{0, 0, 0}, {0.02, 0, 0}, {0, 0.1, 0}, {0.02, 0.1, 0}, {0.01, 0.05, 0}});
  CHECK(y_bar.narrow_yaw == Approx(0.0).margin(1e-9));
  CHECK(y_bar.narrow == Approx(0.02).margin(1e-9));
  const Footprint x_bar = footprint_of({{0, 0, 0}, {0.1, 0, 0}, {0, 0.02, 0}, {0.1, 0.02, 0}, {0.05, 0.01, 0}});
  CHECK(x_bar.narrow_yaw == Approx(kPi / 2).margin(1e-9));
  CHECK(x_bar.wide == Approx(0.1).margin(1e-9));

  // A nearly square carton (6.0 x 6.7 cm) turned by 20 degrees, seen as a
  // camera sees it: its top and, dense, two of its sides (their points fall on
  // two edges of the footprint). The sides pull the principal axes towards
  // the diagonal; the smallest rectangle is the carton's own.
  {
    const double t = 20.0 * kPi / 180.0;
    const Eigen::Vector2d l(std::cos(t), std::sin(t)), w(-std::sin(t), std::cos(t));  // 6.7 cm along l, 6.0 along w
    std::vector<Eigen::Vector3d> carton;
    auto add = [&](double a, double b, double z) {
      const Eigen::Vector2d p = l * a + w * b;
      carton.emplace_back(p.x(), p.y(), z);
    };
    for (int i = 0; i <= 13; ++i)
      for (int j = 0; j <= 12; ++j) add(-0.0335 + 0.067 * i / 13, -0.03 + 0.06 * j / 12, 0.12);
    for (int k = 0; k < 12; ++k)
      for (int i = 0; i <= 40; ++i) {
        add(0.0335, -0.03 + 0.06 * i / 40, 0.01 * k);    // the side facing +l
        add(-0.0335 + 0.067 * i / 40, 0.03, 0.01 * k);  // the side facing +w
      }
    const Footprint c = footprint_of(carton);
    CHECK(c.narrow == Approx(0.06).margin(1e-9));
    CHECK(c.wide == Approx(0.067).margin(1e-9));
    CHECK(c.narrow_yaw == Approx(t - kPi / 2).margin(1e-9));  // across the 6 cm side: w, at 110 degrees = -70
  }

  // Nothing finite: an empty footprint.
  const Footprint none = footprint_of({Eigen::Vector3d(std::nan(""), 0, 0)});
  CHECK(none.narrow == 0.0);
  CHECK(none.wide == 0.0);
}
