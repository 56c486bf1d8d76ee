#pragma once
// Synthetic rollouts and prompt inspection for the model-based reflector tests.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "vireskill/core/image.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/task.hpp"
#include "vireskill/testing/scripted_model.hpp"
#include "perception_scene.hpp"

namespace reflect_test {

using namespace vireskill;

inline Plan plan_of(const std::vector<std::string>& lines) {
  Plan p;
  for (const auto& l : lines) p.steps.push_back({l});
  return p;
}

inline Skill skill_of(const std::vector<std::string>& lines) {
  Skill s;
  s.task_id = "t";
  s.task_description = "put the blocks on the plate";
  s.plan = plan_of(lines);
  for (const auto& l : lines) s.code[LmpKey{LmpKind::composer, l}] = "# code for: " + l + "\nexecute(movable, affordance)\n";
  return s;
}

inline Task task_of(const std::string& id = "t") { return Task{id, "put the blocks on the plate", "test", "test", {}}; }

/// A small frame whose pixels encode its index, so every frame's PNG differs.
inline Frame frame_of(int index, int step, int width = 4, int height = 3) {
  Frame f;
  f.width = width;
  f.height = height;
  f.step_index = step;
  f.timestamp = 0.1 * index;
  f.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  for (std::size_t i = 0; i < f.rgb.size(); ++i)
    f.rgb[i] = static_cast<std::uint8_t>((index * 37 + static_cast<int>(i % 3) * 101 + index / 7) % 256);
  f.rgb[0] = static_cast<std::uint8_t>(index % 256);
  f.rgb[1] = static_cast<std::uint8_t>(index / 256);
  return f;
}

/// A failed rollout of `plan` whose step i produced frames_per_step[i]
/// consecutive frames (one record per entry; entries beyond the plan are not allowed).
inline Rollout rollout_of(const Plan& plan, const std::vector<int>& frames_per_step) {
  Rollout r;
  int f = 0;
  for (std::size_t i = 0; i < frames_per_step.size(); ++i) {
    StepRecord s;
    s.step_index = static_cast<int>(i);
    s.instruction = plan.steps[i].instruction;
    s.frame_begin = f;
    for (int k = 0; k < frames_per_step[i]; ++k) r.frames.push_back(frame_of(f++, static_cast<int>(i)));
    s.frame_end = f;
    r.steps.push_back(s);
  }
  return r;
}

inline std::uint64_t fnv1a(const std::vector<std::uint8_t>& bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (auto b : bytes) {
    h ^= b;
    h *= 1099511628211ull;
  }
  return h;
}

/// The rollout frame each image of the request shows (by hash of the PNG
/// payload against encode_png of every frame); -1 for an unknown image.
inline std::vector<int> frames_shown(const ChatRequest& request, const Rollout& rollout) {
  std::map<std::uint64_t, int> by_hash;
  for (std::size_t i = 0; i < rollout.frames.size(); ++i) {
    auto png = encode_png(rollout.frames[i]);
    if (png.ok()) by_hash.emplace(fnv1a(*png), static_cast<int>(i));
  }
  std::vector<int> out;
  for (const auto& m : request.messages)
    for (const auto& img : m.images) {
      auto it = by_hash.find(fnv1a(img.bytes));
      out.push_back(it == by_hash.end() ? -1 : it->second);
    }
  return out;
}

inline std::size_t image_count(const ChatRequest& request) {
  std::size_t n = 0;
  for (const auto& m : request.messages) n += m.images.size();
  return n;
}

/// The user text of a request (all user messages joined).
inline std::string user_text(const ChatRequest& request) {
  std::string out;
  for (const auto& m : request.messages)
    if (m.role == "user") out += m.content + "\n";
  return out;
}

inline bool has(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

inline std::vector<ChatRequest> of_phase(const testing::ScriptedModel& model, const std::string& phase) {
  std::vector<ChatRequest> out;
  for (auto& r : model.requests())
    if (r.phase == phase) out.push_back(r);
  return out;
}

inline testing::ScriptedModel::Matcher phase_is(std::string phase) {
  return [phase = std::move(phase)](const ChatRequest& r) { return r.phase == phase; };
}

inline SceneState::Object box(const std::string& name, Eigen::Vector3d min, Eigen::Vector3d max) {
  return {name, Pose{0.5 * (min + max), Eigen::Quaterniond::Identity()}, Aabb{min, max}};
}


/// Makes every frame of step i an RGB-D frame with instance masks ray-cast
/// from boxes_per_step[i] (160 x 120), keeping each frame's PNG distinct (its
/// index is stamped into the first pixel, as frame_of does).
inline void perceivable(Rollout& r, const std::vector<std::vector<LabelledBox>>& boxes_per_step) {
  for (std::size_t i = 0; i < r.steps.size() && i < boxes_per_step.size(); ++i)
    for (int f = r.steps[i].frame_begin; f < r.steps[i].frame_end; ++f) {
      Frame& frame = r.frames[static_cast<std::size_t>(f)];
      frame = render(boxes_per_step[i], 160, 120, r.steps[i].step_index);
      frame.rgb[0] = static_cast<std::uint8_t>(f % 256);
      frame.rgb[1] = static_cast<std::uint8_t>(f / 256);
    }
}

}  // namespace reflect_test
