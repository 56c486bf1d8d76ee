#pragma once
// Shared helpers for sim_tests.

#include <catch2/catch.hpp>
#include <memory>
#include <string>

#include "vireskill/core/plan.hpp"
#include "vireskill/sim/mujoco_environment.hpp"

namespace vireskill::sim::testing {

inline std::unique_ptr<MujocoEnvironment> make_env(bool rendering, double frame_rate = 0.0, int size = 256,
                                                   const std::string& robot = "auto") {
  MujocoEnvironmentOptions o;
  o.rendering = rendering;
  o.robot = robot;
  o.frame_rate_hz = frame_rate;
  o.image_width = o.image_height = size;
  auto env = MujocoEnvironment::create(o);
  REQUIRE(env.ok());
  return std::move(env).value();
}

inline TaskDefinition builtin(const std::string& id) {
  auto suite = load_builtin_suite();
  REQUIRE(suite.ok());
  for (const auto& d : *suite)
    if (d.task.id == id) return d;
  FAIL("no built-in task " << id);
  return {};
}

/// The skill of `plan` for `def`'s task (no code yet: the executor asks the planner).
inline Skill skill_of(const TaskDefinition& def, const Plan& plan) {
  Skill skill;
  skill.task_id = def.task.id;
  skill.task_description = def.task.description;
  skill.plan = plan;
  return skill;
}

inline TaskDefinition from_json(const std::string& text) {
  auto def = parse_task(text);
  if (!def) FAIL(def.error().describe());
  return *def;
}

}  // namespace vireskill::sim::testing
