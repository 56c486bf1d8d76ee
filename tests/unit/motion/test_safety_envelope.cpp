#include <catch2/catch.hpp>

#include <limits>

#include "motion_test_support.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"

using namespace vireskill;
using namespace motion_test;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

SafetyEnvelopeConfig tabletop_config() {
  SafetyEnvelopeConfig c;
  c.workspace = tabletop_workspace();
  c.table_height = 0.0;
  c.table_clearance = 0.01;
  return c;
}

SafetyEnvelope make_envelope(SafetyEnvelopeConfig c = tabletop_config(), const CollisionWorld* world = nullptr) {
  auto e = SafetyEnvelope::create(std::move(c), world);
  REQUIRE(e.ok());
  return std::move(e).value();
}

// A slow, valid, timed line of n waypoints 1 cm apart (0.1 m/s, gentle start and stop).
Trajectory slow_line(std::size_t n = 20) {
  Trajectory path = straight(at(0.3, 0.0, 0.2), at(0.3 + 0.01 * double(n - 1), 0.0, 0.2));
  TimeParametrisationOptions o;
  o.limits.max_linear_speed = 0.1;
  o.max_sample_distance = 0.01;
  auto timed = time_parametrise(path, o);
  REQUIRE(timed.ok());
  return std::move(timed).value();
}

void require_violation(const SafetyEnvelope& env, const Trajectory& t, std::size_t index, const std::string& rule) {
  const auto v = env.first_violation(t);
  INFO("expected rule " << rule << " at " << index);
  REQUIRE(v);
  INFO("got " << v->rule << " at " << v->waypoint << ": " << v->detail);
  CHECK(v->rule == rule);
  CHECK(v->waypoint == index);
  const auto r = env.validate(t);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::envelope_violation);
  CHECK(r.error().message.find("waypoint " + std::to_string(index)) != std::string::npos);
  CHECK(r.error().message.find(rule) != std::string::npos);
}

}  // namespace

TEST_CASE("SafetyEnvelope accepts a valid timed trajectory", "[motion][envelope]") {
  const auto env = make_envelope();
  const auto t = slow_line();
  CHECK(env.validate(t).ok());
  CHECK_FALSE(env.first_violation(t));
  CHECK(env.validate(Trajectory{}).error().code == ErrorCode::invalid_argument);
  Trajectory one;
  one.waypoints.push_back(t.waypoints.front());
  CHECK(env.validate(one).ok());
}

TEST_CASE("SafetyEnvelope rejects invalid configurations", "[motion][envelope]") {
  auto c = tabletop_config();
  c.workspace = {};
  CHECK(SafetyEnvelope::create(c).error().code == ErrorCode::invalid_argument);
  c = tabletop_config();
  c.limits.max_linear_speed = kNaN;
  CHECK(SafetyEnvelope::create(c).error().code == ErrorCode::invalid_argument);
  c = tabletop_config();
  c.workspace_margin = 0.4;
  CHECK(SafetyEnvelope::create(c).error().code == ErrorCode::invalid_argument);
  c = tabletop_config();
  c.max_step_distance = 0.0;
  CHECK(SafetyEnvelope::create(c).error().code == ErrorCode::invalid_argument);
  c = tabletop_config();
  c.table_height = kInf;
  CHECK(SafetyEnvelope::create(c).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("SafetyEnvelope rejects non-finite numbers anywhere", "[motion][envelope]") {
  const auto env = make_envelope();
  for (double bad : {kNaN, kInf, -kInf}) {
    for (int field = 0; field < 9; ++field) {
      auto t = slow_line();
      Waypoint& w = t.waypoints[7];
      switch (field) {
        case 0: w.pose.position.x() = bad; break;
        case 1: w.pose.position.y() = bad; break;
        case 2: w.pose.position.z() = bad; break;
        case 3: w.pose.orientation.w() = bad; break;
        case 4: w.pose.orientation.x() = bad; break;
        case 5: w.pose.orientation.z() = bad; break;
        case 6: w.gripper = bad; break;
        case 7: w.speed_scale = bad; break;
        default: w.time_from_start = bad; break;
      }
      INFO("field " << field << " value " << bad);
      require_violation(env, t, 7, "non_finite");
    }
  }
}

TEST_CASE("SafetyEnvelope rejects huge values and waypoints just outside bounds", "[motion][envelope]") {
  auto c = tabletop_config();
  c.workspace_margin = 0.02;
  const auto env = make_envelope(c);
  const Aabb ws = tabletop_workspace();

  auto t = slow_line();
  t.waypoints[3].pose.position.y() = 1e300;
  require_violation(env, t, 3, "workspace");

  // A lone waypoint exactly on the margin passes; a hair beyond fails.
  Trajectory one;
  one.waypoints.push_back(t.waypoints.front());
  one.waypoints[0].pose.position = {ws.max.x() - 0.02, 0.0, 0.2};
  CHECK(env.validate(one).ok());
  one.waypoints[0].pose.position.x() = std::nextafter(ws.max.x() - 0.02, 10.0);
  require_violation(env, one, 0, "workspace");
  one.waypoints[0].pose.position = {0.5, ws.min.y() + 0.02 - 1e-9, 0.2};
  require_violation(env, one, 0, "workspace");
  one.waypoints[0].pose.position = {0.5, 0.0, ws.max.z() - 0.02 + 1e-9};
  require_violation(env, one, 0, "workspace");

  // Table: clearance 1 cm above z = 0, but the workspace margin (2 cm) is stricter here.
  auto low = tabletop_config();
  low.workspace.min.z() = -0.5;
  const auto env_low = make_envelope(low);
  one.waypoints[0].pose.position = {0.5, 0.0, 0.01};
  CHECK(env_low.validate(one).ok());
  one.waypoints[0].pose.position.z() = 0.01 - 1e-9;
  require_violation(env_low, one, 0, "table");
  one.waypoints[0].pose.position.z() = -0.3;
  require_violation(env_low, one, 0, "table");
}

TEST_CASE("SafetyEnvelope rejects malformed commands", "[motion][envelope]") {
  const auto env = make_envelope();
  auto t = slow_line();
  t.waypoints[2].pose.orientation.coeffs() *= 1.01;
  require_violation(env, t, 2, "orientation");
  t = slow_line();
  t.waypoints[4].gripper = 1.0 + 1e-12;
  require_violation(env, t, 4, "gripper");
  t = slow_line();
  t.waypoints[4].gripper = -0.1;
  require_violation(env, t, 4, "gripper");
  t = slow_line();
  t.waypoints[5].speed_scale = 0.0;
  require_violation(env, t, 5, "speed_scale");
  t = slow_line();
  t.waypoints[5].speed_scale = 1.5;
  require_violation(env, t, 5, "speed_scale");
}

TEST_CASE("SafetyEnvelope rejects bad timing, teleports and excess speed", "[motion][envelope]") {
  const auto env = make_envelope();
  auto t = slow_line();
  for (auto& w : t.waypoints) w.time_from_start = 0.0;  // untimed
  require_violation(env, t, 1, "time");
  t = slow_line();
  t.waypoints[6].time_from_start = t.waypoints[5].time_from_start;
  require_violation(env, t, 6, "time");
  t = slow_line();
  t.waypoints[0].time_from_start = -1.0;
  require_violation(env, t, 0, "time");

  // Teleport: a single waypoint 20 cm away, with plenty of time to get there.
  t = slow_line();
  t.waypoints[9].pose.position.y() += 0.2;
  for (std::size_t i = 9; i < t.size(); ++i) t.waypoints[i].time_from_start += 100.0;
  require_violation(env, t, 9, "jump");
  t = slow_line();
  t.waypoints[9].pose.orientation = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX());
  require_violation(env, t, 9, "jump");

  // Speed: squeeze one segment's time. 1 cm in 10 ms = 1 m/s > 0.5 m/s.
  const auto squeeze = [](Trajectory traj, double dt) {
    const double shift = (traj.waypoints[10].time_from_start - traj.waypoints[9].time_from_start) - dt;
    for (std::size_t i = 10; i < traj.size(); ++i) traj.waypoints[i].time_from_start -= shift;
    return traj;
  };
  require_violation(env, squeeze(slow_line(), 0.01), 10, "linear_speed");
  // 1 cm in 25 ms = 0.4 m/s is under the speed limit, but going from ~0.1 m/s
  // to 0.4 m/s within ~65 ms needs ~4.7 m/s^2: the acceleration at 9 fails.
  require_violation(env, squeeze(slow_line(), 0.025), 9, "linear_acceleration");
  auto lenient = tabletop_config();
  lenient.limits.max_linear_acceleration = 5.0;
  CHECK(make_envelope(lenient).validate(squeeze(slow_line(), 0.025)).ok());

  // Spinning on the spot too fast: 0.25 rad per 50 ms = 5 rad/s > 1.5 rad/s.
  t = slow_line(3);
  Trajectory spin;
  for (int i = 0; i < 4; ++i) {
    Waypoint w = t.waypoints[0];
    w.pose.orientation = Eigen::AngleAxisd(0.25 * i, Eigen::Vector3d::UnitZ());
    w.time_from_start = 0.05 * i;
    spin.waypoints.push_back(w);
  }
  require_violation(env, spin, 1, "angular_speed");
  auto fast_spin = tabletop_config();
  fast_spin.limits.max_angular_speed = 10.0;
  require_violation(make_envelope(fast_spin), spin, 0, "angular_acceleration");  // 5 rad/s within 25 ms
}

TEST_CASE("SafetyEnvelope rejects an abrupt start or stop", "[motion][envelope]") {
  const auto env = make_envelope();
  const auto line = [](double dt) {
    Trajectory t;
    for (int i = 0; i < 10; ++i) {
      Waypoint w = waypoint(0.3 + 0.01 * i, 0.0, 0.2);
      w.time_from_start = dt * i;
      t.waypoints.push_back(w);
    }
    return t;
  };
  // 1 cm per 0.1 s from rest: 0.1 m/s reached within half a segment = 2 m/s^2 > 1.
  require_violation(env, line(0.1), 0, "linear_acceleration");
  // 1 cm per 0.2 s: 0.05 m/s, 0.5 m/s^2 at both ends: fine.
  CHECK(env.validate(line(0.2)).ok());
  // Same, but stopping dead at the end of a faster final segment.
  auto t = line(0.2);
  t.waypoints.back().time_from_start -= 0.15;  // 0.2 m/s, then a dead stop
  const auto v = env.first_violation(t);
  REQUIRE(v);
  CHECK(v->rule == "linear_acceleration");
  CHECK(v->waypoint >= 8);
}

TEST_CASE("SafetyEnvelope rejects collisions unless allowed", "[motion][envelope]") {
  CollisionWorldOptions o;
  o.workspace = tabletop_workspace();
  o.table_height = 0.0;
  auto world = CollisionWorld::create(o);
  REQUIRE(world.ok());
  REQUIRE(world->add_box("mug", Aabb{{0.4, -0.05, 0.0}, {0.45, 0.05, 0.25}}).ok());
  const auto env = make_envelope(tabletop_config(), &world.value());
  auto t = slow_line(20);  // x from 0.30 to 0.49 at z = 0.2: through the mug
  const auto v = env.first_violation(t);
  REQUIRE(v);
  CHECK(v->rule == "collision");
  CHECK(v->detail.find("mug") != std::string::npos);
  CHECK(v->waypoint >= 5);  // the fingers (1 cm deep) reach the mug near x = 0.38..0.39
  CHECK(v->waypoint <= 10);
  REQUIRE(world->allow_contact("mug").ok());
  CHECK(env.validate(t).ok());
  // A single waypoint in collision is caught too.
  world->clear_allowed_contacts();
  Trajectory one;
  one.waypoints.push_back(t.waypoints[12]);
  require_violation(env, one, 0, "collision");
}

TEST_CASE("motion configs: their JSON forms read back equal and name bad paths", "[motion][json]") {
  SafetyEnvelopeConfig e;
  e.workspace = Aabb{{-1, -2, 0}, {1, 2, 1.5}};
  e.table_height = 0.1;
  e.limits.max_linear_speed = 0.25;
  e.max_step_rotation = 0.2;
  auto e2 = safety_envelope_config_from_json(to_json(e));
  REQUIRE(e2);
  CHECK(to_json(*e2) == to_json(e));
  CHECK(e2->limits.max_linear_speed == 0.25);
  CHECK(e2->table_height == 0.1);
  CHECK(safety_envelope_config_from_json(R"({"workspace_margin": 0.1})").error().message.find("$.workspace") !=
        std::string::npos);  // required

  TimeParametrisationOptions t;
  t.gripper_dwell = 0.5;
  t.limits.max_angular_acceleration = 2.0;
  auto t2 = time_parametrisation_options_from_json(to_json(t));
  REQUIRE(t2);
  CHECK(to_json(*t2) == to_json(t));

  MotionPlannerOptions m;
  m.planner = "BiTRRT";
  m.seed = 7;
  m.simplify = false;
  auto m2 = motion_planner_options_from_json(to_json(m));
  REQUIRE(m2);
  CHECK(to_json(*m2) == to_json(m));
  CHECK(m2->planner == "BiTRRT");

  CollisionWorldOptions w;
  w.workspace = Aabb{{0, 0, 0}, {1, 1, 1}};
  w.table_height = std::nullopt;
  w.voxel_size = 0.02;
  auto w2 = collision_world_options_from_json(to_json(w));
  REQUIRE(w2);
  CHECK(to_json(*w2) == to_json(w));
  CHECK_FALSE(w2->table_height);

  for (const auto& [r, path] : std::vector<std::pair<Error, std::string>>{
           {motion_planner_options_from_json(R"({"time_budget": -1})").error(), "$.time_budget"},
           {motion_planner_options_from_json(R"({"planer": "RRT"})").error(), "$.planer"},
           {time_parametrisation_options_from_json(R"({"limits": {"speed": 1}})").error(), "$.limits.speed"},
           {collision_world_options_from_json("{").error(), ""}}) {
    CHECK(r.code == ErrorCode::parse_error);
    CHECK(r.message.find(path) != std::string::npos);
  }
}
