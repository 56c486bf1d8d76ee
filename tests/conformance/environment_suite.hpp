#pragma once
// The Environment contract as a reusable check: call it from a TEST_CASE with
// any Environment and a task it can reset to (the MuJoCo world's tests use it too).

#include <catch2/catch.hpp>

#include "vireskill/core/environment.hpp"

namespace conformance {

inline void check_environment_contract(vireskill::Environment& env, const vireskill::Task& task) {
  using namespace vireskill;
  auto info = env.reset(task, 7);
  REQUIRE(info.ok());
  CHECK(info->workspace.valid());
  CHECK(info->object_names == env.object_names());
  CHECK_FALSE(env.object_names().empty());
  CHECK(env.frame_count() == 0);
  CHECK(env.frames().empty());

  // Every named object can be detected, and lies in the workspace.
  for (const auto& name : env.object_names()) {
    auto obs = env.detect(name);
    REQUIRE(obs.ok());
    CHECK(obs->name == name);
    CHECK(obs->position.allFinite());
    CHECK(obs->aabb.valid());
    CHECK(env.workspace().contains(obs->position, 0.05));
  }
  auto missing = env.detect("no such object 42");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().code == ErrorCode::not_found);

  // Following a short in-workspace trajectory records frames tagged with the step.
  const auto ee = env.end_effector();
  CHECK(ee.pose.is_finite());
  Trajectory t;
  Waypoint w;
  w.pose = ee.pose;
  w.pose.position.z() -= 0.02;
  w.gripper = 1.0;
  t.waypoints = {w, w};
  auto rep = env.follow(t, 3);
  REQUIRE(rep.ok());
  CHECK(rep->outcomes.size() <= t.size());
  const auto frames = env.frames();
  CHECK(frames.size() == env.frame_count());
  REQUIRE_FALSE(frames.empty());
  for (const auto& f : frames) {
    CHECK(f.well_formed());
    CHECK(f.step_index == 3);
  }
  CHECK((env.end_effector().pose.position - w.pose.position).norm() < 0.02);

  // Same seed, same scene.
  REQUIRE(env.reset(task, 11).ok());
  std::vector<Eigen::Vector3d> first;
  for (const auto& name : env.object_names()) first.push_back(env.detect(name)->position);
  REQUIRE(env.reset(task, 11).ok());
  CHECK(env.frame_count() == 0);
  std::size_t i = 0;
  for (const auto& name : env.object_names()) CHECK((env.detect(name)->position - first[i++]).norm() < 1e-9);
}

}  // namespace conformance
