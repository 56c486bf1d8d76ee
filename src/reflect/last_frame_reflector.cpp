// LastFrameReflector, the Reflexion baseline (see last_frame_reflector.hpp).

#include "vireskill/reflect/last_frame_reflector.hpp"

#include "reflect/reflect_support.hpp"
#include "reflect/reflector_prompts.hpp"
#include "vireskill/reflect/chunking.hpp"
#include "vireskill/reflect/prompting.hpp"

namespace vireskill::reflect {

using detail::json;

LastFrameReflector::LastFrameReflector(std::shared_ptr<LanguageModel> vlm, LastFrameReflectorOptions options)
    : vlm_(std::move(vlm)), options_(std::move(options)), memory_(options_.memory_size) {}

Result<std::unique_ptr<LastFrameReflector>> LastFrameReflector::create(std::shared_ptr<LanguageModel> vlm,
                                                                       LastFrameReflectorOptions options) {
  if (!vlm) return make_error(ErrorCode::invalid_argument, "LastFrameReflector needs a VLM");
  if (options.memory_size < 1 || options.image_width < 1 || options.image_height < 1 || options.max_tokens < 1)
    return make_error(ErrorCode::invalid_argument,
                      "LastFrameReflectorOptions: memory_size, image size and max_tokens must be positive");
  return std::unique_ptr<LastFrameReflector>(new LastFrameReflector(std::move(vlm), std::move(options)));
}

std::vector<std::string> LastFrameReflector::memory(const TaskId& task) const { return memory_.of(task); }

void LastFrameReflector::clear_memory() { memory_.clear(); }

Result<Reflection> LastFrameReflector::do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) {
  if (skill.plan.steps.empty()) return make_error(ErrorCode::invalid_argument, "the skill's plan is empty");

  Reflection out;
  const auto chunks = split_into_chunks(skill.plan, rollout.steps);
  if (auto e = detail::terminal_error_diagnosis(skill, rollout, chunks, /*evidence_count=*/4)) {
    out.diagnosis = std::move(*e);
    out.diagnosis.earlier_reflections = memory_.add(task.id, out.diagnosis.explanation);  // every failure is remembered
    return out;
  }

  const std::vector<std::string> earlier = memory(task.id);
  std::string text = "Task: " + task.description + "\n\nThe plan you followed:\n" + detail::plan_listing(skill.plan);
  if (!earlier.empty()) {
    text += "\nYour reflections on earlier failed attempts at this task (oldest first):\n";
    for (std::size_t i = 0; i < earlier.size(); ++i) text += std::to_string(i + 1) + ". " + earlier[i] + "\n";
  }
  std::vector<Image> images;
  std::vector<int> evidence;
  if (!rollout.frames.empty()) {
    const int last = static_cast<int>(rollout.frames.size()) - 1;
    auto img = prompt_image(rollout.frames.back(), options_.image_width, options_.image_height);
    if (!img) return make_error(img.error().code, "frame " + std::to_string(last) + ": " + img.error().message);
    images.push_back(std::move(*img));
    evidence.push_back(last);
    text += "\nThe task was not completed. The image is the last camera frame of this attempt.\n";
  } else {
    text += "\nThe task was not completed. No camera frame was recorded.\n";
  }
  text += "\n" + std::string(prompts::kLastFrameQuestion);

  ChatRequest r;
  r.messages.push_back(ChatMessage{"system", std::string(prompts::kLastFrameSystem), {}});
  r.messages.push_back(ChatMessage{"user", std::move(text), std::move(images)});
  r.model = options_.vlm_model;
  r.max_tokens = options_.max_tokens;
  r.phase = "reflect";
  r.control = control;
  r.response_format = ResponseSchema{"reflection", prompts::last_frame_schema()};
  const int n_steps = static_cast<int>(skill.plan.steps.size());
  auto reply = detail::ask_json(
      *vlm_, std::move(r),
      [&](const json& j) -> std::optional<std::string> {
        if (auto bad = detail::require_string(j, "reflection")) return bad;
        if (auto bad = detail::require_string(j, "kind")) return bad;
        const auto kind = j["kind"].get<std::string>();
        if (kind != "execution_failure" && kind != "logic_error")
          return "the field 'kind' must be \"execution_failure\" or \"logic_error\"";
        if (auto bad = detail::require_int(j, "failing_step", -1, n_steps - 1, /*optional=*/true)) return bad;
        return detail::require_cause(j, "cause", /*optional=*/true);
      },
      out.usage);
  if (!reply) return std::move(reply).error();

  const std::string reflection = (*reply)["reflection"].get<std::string>();
  std::vector<std::string> prior = memory_.add(task.id, reflection);  // newest first, at most memory_size - 1

  Diagnosis& d = out.diagnosis;
  const bool logic = (*reply)["kind"].get<std::string>() == "logic_error";
  d.kind = logic ? DiagnosisKind::logic_error : DiagnosisKind::execution_failure;
  d.cause = detail::cause_or(*reply, "cause", logic ? FailureCause::goal_unmet : FailureCause::unknown);
  d.step_index = detail::int_or(*reply, "failing_step", -1);
  d.chunk_index = d.step_index >= 0 ? chunk_of_step(chunks, d.step_index) : -1;
  d.evidence_frames = std::move(evidence);
  d.explanation = reflection;
  d.earlier_reflections = std::move(prior);  // the repair prompt lists them (docs/llm_planner.md)
  return out;
}

}  // namespace vireskill::reflect
