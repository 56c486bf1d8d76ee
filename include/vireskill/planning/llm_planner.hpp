#pragma once
// LlmPlanner: the VoxPoser LMP hierarchy over a LanguageModel.
//
//   planner   task description -> plan lines `composer("grasp the cup")` ... `# done`
//   composer  one plan line    -> a program calling parse_query_obj / get_*_map / execute
//   low level parse_query_obj, get_affordance_map, get_avoidance_map, get_rotation_map,
//             get_velocity_map, get_gripper_map -> a program assigning ret_val
//   repair    execution failure / logic error -> a revised plan; a program that does
//             not compile -> one corrected program
//
// Every prompt is a template (src/planning/prompts/*.txt, embedded in the
// library; docs/llm_planner.md) filled with the scene's `objects = [...]`, the
// query and, for the planner and the repairs, the retrieved skill examples.
// Generated code is stripped of markdown fences and compiled by the LMP
// interpreter before it is returned; a compile error gets one repair call
// with the interpreter's message, then the call fails with code_error.
//
// Usage is reported by phase: "plan", "replan", "compose" (composer programs),
// the low-level kinds by their function names ("parse_query_obj",
// "get_affordance_map", ...) and "repair_code".
//
// Threading: an LlmPlanner is immutable after create(); it may be called from
// several threads at once when its LanguageModel may (the shipped ones may).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/export.hpp"
#include "vireskill/lmp/interpreter.hpp"

namespace vireskill::planning {

struct LlmPlannerConfig {
  std::string model;                    ///< ChatRequest::model; "" = the LanguageModel's configured (code) model
  double temperature = 0.0;             ///< VoxPoser: 0
  /// plan() for an attempt after the first (PlanContext::attempt > 0: Retry's
  /// fresh plan after a failure) samples at this temperature, so the retry is
  /// not the identical request again (its seed differs too).
  double retry_temperature = 0.7;
  int plan_max_tokens = 512;            ///< planner and repair replies
  int lmp_max_tokens = 512;             ///< composer / low-level programs (VoxPoser: 512)
  bool send_seed = true;                ///< pass PlanContext::seed / LmpContext::seed as ChatRequest::seed
  /// Stop sequences of every call (VoxPoser's): the model must not start the next example.
  std::vector<std::string> stop = {"# Query: ", "objects ="};
  int max_examples = 4;                 ///< retrieved skills rendered into planner / repair prompts
  std::size_t max_example_chars = 4000; ///< and at most this many characters of them
  int max_plan_lines = 30;              ///< a longer plan is bad_response
  std::size_t max_line_chars = 200;     ///< a longer plan line is bad_response
  /// A directory of <template>.txt files (planner.txt, composer.txt, ...,
  /// repair_code.txt) that replace the built-in templates of the same name;
  /// "" = built-ins only. Each file is checked at create(): unknown file
  /// names and unknown or missing placeholders are invalid_argument.
  std::string template_directory;
  lmp::Budgets budgets{};               ///< what compile() allows (source size, nesting)
};

class VIRESKILL_EXPORT LlmPlanner final : public Planner {
 public:
  /// The version of the built-in templates; an override directory appends
  /// "+custom-<hash of the overriding files>".
  static constexpr std::string_view kPromptVersion = "vireskill-prompts/2";

  /// invalid_argument for a null model, a bad config (temperature, token
  /// limits, bounds) or a template override that fails its checks; io_error /
  /// not_found for an unreadable template directory.
  [[nodiscard]] static Result<std::unique_ptr<LlmPlanner>> create(std::shared_ptr<LanguageModel> model,
                                                                 LlmPlannerConfig config = {});

  /// "llm:<config.model>", or "llm:<model->name()>" when config.model is "".
  [[nodiscard]] std::string name() const override;
  [[nodiscard]] std::string prompt_version() const override { return prompt_version_; }
  [[nodiscard]] const LlmPlannerConfig& config() const noexcept { return config_; }

  /// Template names, in a fixed order: planner, composer, parse_query_obj,
  /// get_affordance_map, get_avoidance_map, get_rotation_map,
  /// get_velocity_map, get_gripper_map, repair_execution, repair_logic, repair_code.
  [[nodiscard]] static std::span<const std::string_view> template_names() noexcept;
  /// The built-in text of a template ("" for an unknown name).
  [[nodiscard]] static std::string_view builtin_template(std::string_view name) noexcept;
  /// The template this planner uses (built-in or overridden); "" for an unknown name.
  [[nodiscard]] std::string_view template_text(std::string_view name) const noexcept;

 protected:
  /// The planner prompt -> plan lines. bad_response (with an excerpt of the
  /// reply) when the reply is not 1..max_plan_lines plan lines; the model's
  /// own errors pass through.
  Result<PlanResult> do_plan(const Task& task, const PlanContext& context) override;
  /// repair_logic for a logic_error, else repair_execution (with the failing
  /// chunk and step, the cause and the error). Output checked as do_plan's.
  Result<PlanResult> do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                               const PlanContext& context) override;
  /// The template of `kind` -> code, compiled; one repair call on a compile
  /// error, then code_error with the interpreter's message. invalid_argument
  /// for LmpKind::planner (use plan()).
  Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) override;

 private:
  LlmPlanner(std::shared_ptr<LanguageModel> model, LlmPlannerConfig config,
             std::map<std::string, std::string, std::less<>> templates, std::string prompt_version);

  std::shared_ptr<LanguageModel> model_;
  LlmPlannerConfig config_;
  std::map<std::string, std::string, std::less<>> templates_;
  std::string prompt_version_;
};

}  // namespace vireskill::planning
