#include <catch2/catch.hpp>

#include <limits>

#include "motion_test_support.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"

using namespace vireskill;
using namespace motion_test;

namespace {

SafetyEnvelope envelope_with(const MotionLimits& limits) {
  SafetyEnvelopeConfig c;
  c.workspace = {{-1, -1, -1}, {2, 2, 2}};
  c.limits = limits;
  auto e = SafetyEnvelope::create(c);
  REQUIRE(e.ok());
  return std::move(e).value();
}

double duration(const Trajectory& t) { return t.waypoints.back().time_from_start; }

// Independent finite-difference check of the largest linear speed.
double max_linear_speed(const Trajectory& t) {
  double m = 0.0;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    const double dt = t.waypoints[i + 1].time_from_start - t.waypoints[i].time_from_start;
    m = std::max(m, (t.waypoints[i + 1].pose.position - t.waypoints[i].pose.position).norm() / dt);
  }
  return m;
}

}  // namespace

TEST_CASE("time_parametrise samples densely and respects the limits", "[motion][timing]") {
  Trajectory path;
  path.waypoints = {waypoint(0.0, 0.0, 0.2), waypoint(0.5, 0.0, 0.2), waypoint(0.5, 0.4, 0.3),
                    waypoint(0.1, 0.1, 0.1)};
  path.waypoints[2].pose.orientation = Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ());
  TimeParametrisationOptions o;
  auto timed = time_parametrise(path, o);
  REQUIRE(timed.ok());
  const auto& w = timed->waypoints;
  CHECK(w.front().time_from_start == 0.0);
  CHECK(keeps_waypoints_in_order(path, *timed));
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    CHECK(w[i + 1].time_from_start > w[i].time_from_start);
    CHECK((w[i + 1].pose.position - w[i].pose.position).norm() <= o.max_sample_distance + 1e-12);
    CHECK(w[i].pose.orientation.angularDistance(w[i + 1].pose.orientation) <= o.max_sample_rotation + 1e-12);
  }
  CHECK(max_linear_speed(*timed) <= o.limits.max_linear_speed);
  CHECK(max_linear_speed(*timed) >= 0.5 * o.limits.max_linear_speed);  // it does not crawl either
  CHECK(envelope_with(o.limits).validate(*timed).ok());
  // Lower bound on the duration: the path is >= 1.5 m long at <= 0.5 m/s.
  CHECK(duration(*timed) > 1.5 / o.limits.max_linear_speed);
}

TEST_CASE("time_parametrise slows down for speed_scale and tighter limits", "[motion][timing]") {
  const auto path = straight(at(0.0, 0.0, 0.2), at(0.8, 0.0, 0.2));
  auto fast = time_parametrise(path);
  REQUIRE(fast.ok());
  auto scaled_path = path;
  scaled_path.waypoints[1].speed_scale = 0.25;
  auto slow = time_parametrise(scaled_path);
  REQUIRE(slow.ok());
  CHECK(duration(*slow) > 2.0 * duration(*fast));
  CHECK(max_linear_speed(*slow) <= 0.25 * 0.5 + 1e-9);

  TimeParametrisationOptions gentle;
  gentle.limits.max_linear_acceleration = 0.1;
  auto g = time_parametrise(path, gentle);
  REQUIRE(g.ok());
  CHECK(envelope_with(gentle.limits).validate(*g).ok());
  // The default-timed trajectory is too harsh for the gentle limits.
  CHECK_FALSE(envelope_with(gentle.limits).validate(*fast).ok());
}

TEST_CASE("time_parametrise stops and dwells where the gripper changes", "[motion][timing]") {
  Trajectory path;
  path.waypoints = {waypoint(0.0, 0.0, 0.3, 1.0), waypoint(0.0, 0.0, 0.1, 0.0), waypoint(0.0, 0.2, 0.3, 0.0)};
  TimeParametrisationOptions o;
  auto timed = time_parametrise(path, o);
  REQUIRE(timed.ok());
  const auto& w = timed->waypoints;
  std::size_t dwell = w.size();
  for (std::size_t i = 0; i + 1 < w.size(); ++i)
    if (w[i].pose.position == w[i + 1].pose.position) dwell = i;
  REQUIRE(dwell < w.size());
  CHECK(w[dwell].pose.position.isApprox(Eigen::Vector3d(0.0, 0.0, 0.1)));
  CHECK(w[dwell].gripper == 1.0);      // arrives open...
  CHECK(w[dwell + 1].gripper == 0.0);  // ...closes while holding still
  CHECK(w[dwell + 1].time_from_start - w[dwell].time_from_start >= o.gripper_dwell);
  CHECK(envelope_with(o.limits).validate(*timed).ok());
}

TEST_CASE("time_parametrise handles pure rotations and sharp corners", "[motion][timing]") {
  Trajectory turn;
  turn.waypoints = {waypoint(0.2, 0.0, 0.2), waypoint(0.2, 0.0, 0.2)};
  turn.waypoints[1].pose.orientation = Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitX());
  TimeParametrisationOptions o;
  auto timed = time_parametrise(turn, o);
  REQUIRE(timed.ok());
  CHECK(timed->size() >= 41);  // 2 rad at <= 0.05 rad per sample
  CHECK(duration(*timed) > 2.0 / o.limits.max_angular_speed);
  CHECK(envelope_with(o.limits).validate(*timed).ok());

  Trajectory zigzag;
  for (int i = 0; i < 12; ++i) zigzag.waypoints.push_back(waypoint(0.05 * i, (i % 2) * 0.05, 0.2));
  auto z = time_parametrise(zigzag, o);
  REQUIRE(z.ok());
  CHECK(envelope_with(o.limits).validate(*z).ok());
}

TEST_CASE("time_parametrise rejects bad input", "[motion][timing]") {
  CHECK(time_parametrise(Trajectory{}).error().code == ErrorCode::invalid_argument);
  auto path = straight(at(0.0, 0.0, 0.2), at(0.8, 0.0, 0.2));
  path.waypoints[1].pose.position.z() = std::numeric_limits<double>::infinity();
  CHECK(time_parametrise(path).error().code == ErrorCode::invalid_argument);
  path = straight(at(0.0, 0.0, 0.2), at(0.8, 0.0, 0.2));
  path.waypoints[0].speed_scale = -1.0;
  CHECK(time_parametrise(path).error().code == ErrorCode::invalid_argument);
  path.waypoints[0].speed_scale = 1.0;
  path.waypoints[0].gripper = 7.0;
  CHECK(time_parametrise(path).error().code == ErrorCode::invalid_argument);
  path.waypoints[0].gripper = 1.0;
  TimeParametrisationOptions o;
  o.max_sample_distance = 0.0;
  CHECK(time_parametrise(path, o).error().code == ErrorCode::invalid_argument);
  o = {};
  o.limits.max_angular_acceleration = -3.0;
  CHECK(time_parametrise(path, o).error().code == ErrorCode::invalid_argument);
  o = {};
  o.limit_fraction = 1.5;
  CHECK(time_parametrise(path, o).error().code == ErrorCode::invalid_argument);
  // A single waypoint is a valid (empty) motion.
  Trajectory one;
  one.waypoints.push_back(waypoint(0.1, 0.1, 0.1));
  auto r = time_parametrise(one);
  REQUIRE(r.ok());
  CHECK(r->size() == 1);
}
