// SceneSummaryReflector, the REFLECT baseline (see scene_summary_reflector.hpp).

#include "vireskill/reflect/scene_summary_reflector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "reflect/reflect_support.hpp"
#include "reflect/reflector_prompts.hpp"
#include "reflect/sight.hpp"
#include "vireskill/reflect/chunking.hpp"

namespace vireskill::reflect {
namespace {

using detail::json;
using Object = SceneState::Object;

bool footprints_overlap(const Aabb& a, const Aabb& b) {
  return a.min.x() < b.max.x() && b.min.x() < a.max.x() && a.min.y() < b.max.y() && b.min.y() < a.max.y();
}
bool centre_over(const Aabb& a, const Aabb& b) {
  const Eigen::Vector3d c = a.center();
  return c.x() >= b.min.x() && c.x() <= b.max.x() && c.y() >= b.min.y() && c.y() <= b.max.y();
}
bool is_on(const Object& a, const Object& b, const SceneRelationOptions& o) {
  return footprints_overlap(a.aabb, b.aabb) && std::abs(a.aabb.min.z() - b.aabb.max.z()) <= o.on_tolerance &&
         a.aabb.center().z() > b.aabb.center().z();
}
/// A inside B: A's centre over B's footprint, A's bottom between B's bottom
/// and top, and A no wider than B (a container holds smaller things).
bool is_in(const Object& a, const Object& b, const SceneRelationOptions& o) {
  const Eigen::Vector3d ea = a.aabb.extent(), eb = b.aabb.extent();
  return centre_over(a.aabb, b.aabb) && ea.x() <= eb.x() && ea.y() <= eb.y() &&
         a.aabb.min.z() >= b.aabb.min.z() - o.on_tolerance &&
         a.aabb.min.z() < b.aabb.max.z() - o.on_tolerance;
}

}  // namespace

std::vector<std::string> spatial_relations(const SceneState& state, const SceneRelationOptions& options) {
  std::vector<std::string> out;
  const auto& objs = state.objects;
  for (std::size_t i = 0; i < objs.size(); ++i) {
    for (std::size_t j = i + 1; j < objs.size(); ++j) {
      const Object& a = objs[i];
      const Object& b = objs[j];
      const std::string an = "the " + a.name, bn = "the " + b.name;
      if (is_on(a, b, options)) {
        out.push_back(an + " is on " + bn);
        continue;
      }
      if (is_on(b, a, options)) {
        out.push_back(bn + " is on " + an);
        continue;
      }
      if (is_in(a, b, options)) {
        out.push_back(an + " is in " + bn);
        continue;
      }
      if (is_in(b, a, options)) {
        out.push_back(bn + " is in " + an);
        continue;
      }
      const Eigen::Vector3d d = a.aabb.center() - b.aabb.center();
      const double horizontal = d.head<2>().norm();
      if (horizontal <= options.near_distance) out.push_back(an + " is next to " + bn);
      if (horizontal <= options.direction_distance) {
        std::string dir;
        if (std::abs(d.y()) >= std::abs(d.x()))
          dir = d.y() < 0 ? "left of" : "right of";
        else
          dir = d.x() > 0 ? "in front of" : "behind";
        out.push_back(an + " is " + dir + " " + bn);
      }
    }
  }
  return out;
}

std::string describe_scene(const SceneState& state, const SceneRelationOptions& options) {
  std::string out = "Objects: ";
  for (std::size_t i = 0; i < state.objects.size(); ++i) out += (i ? "; " : "") + detail::describe(state.objects[i]);
  if (state.objects.empty()) out += "none";
  char opening[32];
  std::snprintf(opening, sizeof opening, "%.2f", state.end_effector.gripper_opening);
  out += ".\nThe gripper is at " + detail::point(state.end_effector.pose.position) + ", opening " + opening +
         " (0 closed, 1 open), holding " + (state.held ? "the " + *state.held : std::string("nothing")) + ".\n";
  if (!state.joints.empty()) {
    out += "Fixtures: ";
    bool first = true;
    for (const auto& [name, value] : state.joints) {
      char v[32];
      std::snprintf(v, sizeof v, "%.3f", value);
      out += (first ? "" : "; ") + name + " = " + v;
      first = false;
    }
    out += ".\n";
  }
  const auto rel = spatial_relations(state, options);
  out += "Relations: ";
  for (std::size_t i = 0; i < rel.size(); ++i) out += (i ? "; " : "") + rel[i];
  if (rel.empty()) out += "none";
  out += ".\n";
  return out;
}

SceneSummaryReflector::SceneSummaryReflector(std::shared_ptr<LanguageModel> llm, SceneSummaryReflectorOptions options)
    : llm_(std::move(llm)), options_(std::move(options)) {}

Result<std::unique_ptr<SceneSummaryReflector>> SceneSummaryReflector::create(std::shared_ptr<LanguageModel> llm,
                                                                             SceneSummaryReflectorOptions options) {
  if (!llm) return make_error(ErrorCode::invalid_argument, "SceneSummaryReflector needs an LLM");
  if (options.evidence_frames < 1 || options.max_tokens < 1)
    return make_error(ErrorCode::invalid_argument,
                      "SceneSummaryReflectorOptions: evidence_frames and max_tokens must be positive");
  return std::unique_ptr<SceneSummaryReflector>(new SceneSummaryReflector(std::move(llm), std::move(options)));
}

Result<Reflection> SceneSummaryReflector::do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) {
  if (skill.plan.steps.empty()) return make_error(ErrorCode::invalid_argument, "the skill's plan is empty");

  Reflection out;
  const auto chunks = split_into_chunks(skill.plan, rollout.steps);
  if (auto e = detail::terminal_error_diagnosis(skill, rollout, chunks, options_.evidence_frames)) {
    out.diagnosis = std::move(*e);
    return out;
  }
  detail::Sight sight(rollout, options_.noise);
  if (!sight.any_perception())
    return make_error(ErrorCode::unsupported,
                      "SceneSummaryReflector needs frames with depth, instance masks and the camera pose; this rollout has " +
                          std::to_string(rollout.frames.size()) + " frames and none carries them");

  // Per-step scene summaries, in plan order, from what the camera saw at each step's end.
  const int n_steps = static_cast<int>(skill.plan.steps.size());
  std::string scenes = "The scene after each plan step (as perceived by the camera):\n";
  for (int s = 0; s < n_steps; ++s) {
    const StepRecord* r = detail::record_of(rollout, s);
    scenes += "After [" + std::to_string(s) + "] " + skill.plan.steps[static_cast<std::size_t>(s)].instruction + ":\n";
    if (!r) {
      scenes += "(this step was not executed)\n";
      continue;
    }
    const PerceivedScene seen = sight.ending(r->frame_begin, r->frame_end);
    if (seen.frame < 0)
      scenes += "(no camera frame recorded)\n";
    else
      scenes += describe_scene(detail::perceived_state(seen, r->end_effector), options_.relations);
  }
  const std::string head =
      "Task: " + task.description + "\n\nPlan (each step is a subgoal):\n" + detail::plan_listing(skill.plan) + "\n" + scenes;

  auto request = [&](std::string_view system, std::string user, std::string phase, std::string schema_name,
                     std::string schema) {
    ChatRequest r;
    r.messages.push_back(ChatMessage{"system", std::string(system), {}});
    r.messages.push_back(ChatMessage{"user", std::move(user), {}});
    r.model = options_.llm_model;
    r.max_tokens = options_.max_tokens;
    r.phase = std::move(phase);
    r.control = control;
    r.response_format = ResponseSchema{std::move(schema_name), std::move(schema)};
    return r;
  };
  auto evidence = [&](const StepRecord* r) {
    if (!r) return std::vector<int>{};
    const auto [b, e] = detail::clamp_frames(rollout, r->frame_begin, r->frame_end);
    return sample_frames(b, e, options_.evidence_frames);
  };

  // The subgoals, verified in order.
  auto verdict = detail::ask_json(
      *llm_,
      request(prompts::kStepsSystem, head + "\nThe task was not completed.\n\n" + std::string(prompts::kStepsQuestion),
              "reflect_steps", "subgoal_check", prompts::steps_schema()),
      [&](const json& j) -> std::optional<std::string> {
        if (auto bad = detail::require_int(j, "first_failed_step", -1, n_steps - 1)) return bad;
        if (auto bad = detail::require_string(j, "explanation")) return bad;
        return detail::require_cause(j, "cause", /*optional=*/true);
      },
      out.usage);
  if (!verdict) return std::move(verdict).error();
  Diagnosis& d = out.diagnosis;
  const int failed = detail::int_or(*verdict, "first_failed_step", -1);
  const std::string explanation = (*verdict)["explanation"].get<std::string>();
  if (failed >= 0) {
    d.kind = DiagnosisKind::execution_failure;
    d.step_index = failed;
    d.chunk_index = chunk_of_step(chunks, failed);
    d.explanation = explanation;
    d.cause = detail::cause_or(*verdict, "cause", FailureCause::unknown);
    d.evidence_frames = evidence(detail::record_of(rollout, failed));
    return out;
  }

  // Every subgoal passed: a plan-level explanation.
  auto logic = detail::ask_logic_check(
      *llm_,
      request(prompts::kLogicSystem,
              head + "\nThe task was not completed, yet every step achieved its subgoal: " + explanation + "\n\n" +
                  std::string(prompts::kLogicQuestion),
              "reflect_logic", "logic_check", prompts::logic_schema()),
      skill.plan, chunks, d, out.usage);
  if (!logic) return std::move(logic).error();
  if (!rollout.steps.empty()) d.evidence_frames = evidence(&rollout.steps.back());
  return out;
}

}  // namespace vireskill::reflect
