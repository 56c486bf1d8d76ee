// A recorded end-to-end run of the method on the MuJoCo world: the LlmPlanner
// and the VideoReflector over a scripted model (recorded into a call log),
// two tasks trained through failure -> reflection -> replan -> success ->
// replay with zero calls; then the same run served by ReplayModel from the
// log, with identical results and no unrecorded request.

#include <filesystem>

#include "sim_fixtures.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/trainer.hpp"
#include "vireskill/models/call_log.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/video_reflector.hpp"
#include "vireskill/testing/in_memory_skill_store.hpp"

using namespace vireskill;
using namespace vireskill::sim;
using namespace vireskill::sim::testing;

namespace {

std::string composer_lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += "composer(\"" + l + "\")\n";
  return out + "# done\n";
}

const std::vector<std::string> kBlockNoRelease = {
    "move to 10cm on top of the red block", "grasp the red block at 70% of its height", "move up by 15cm at 50% speed",
    "move the red block into the basket, 3cm above its rim at 60% speed", "back to default pose"};
const std::vector<std::string> kBlockGood = {
    "move to 10cm on top of the red block", "grasp the red block at 70% of its height", "move up by 15cm at 50% speed",
    "move the red block into the basket, 3cm above its rim at 60% speed", "open gripper", "back to default pose"};
const std::vector<std::string> kRubbishNoRelease = {"move to 10cm on top of the rubbish", "grasp the rubbish at 40% of its height",
                                                    "move up by 15cm", "move the rubbish into the bin, 3cm above its rim",
                                                    "back to default pose"};
const std::vector<std::string> kRubbishGood = {"move to 10cm on top of the rubbish", "grasp the rubbish at 95% of its height",
                                               "move up by 15cm", "move the rubbish into the bin, 3cm above its rim",
                                               "open gripper", "back to default pose"};

/// A stand-in for an LLM + VLM: plans and repairs from a script, writes the
/// programs the OfflinePlanner would, and answers the reflector's questions.
class ScriptedBrain final : public LanguageModel {
 public:
  ScriptedBrain() : offline_(std::move(planning::OfflinePlanner::create()).value()) {}
  [[nodiscard]] std::string name() const override { return "scripted-brain"; }

 protected:
  Result<Completion> do_complete(const ChatRequest& r) override {
    const std::string& text = r.messages.back().content;
    const bool block = text.find("red block") != std::string::npos;
    Completion c;
    c.prompt_tokens = static_cast<long long>(text.size() / 4);
    c.completion_tokens = 20;
    if (r.phase == "plan") {
      c.text = composer_lines(block ? kBlockNoRelease : kRubbishNoRelease);
    } else if (r.phase == "replan") {
      c.text = composer_lines(block ? kBlockGood : kRubbishGood);
    } else if (r.phase == "summarise") {
      c.text = "The robot grasps an object and carries it to its target.";
    } else if (r.phase == "reflect_video") {
      c.text = R"({"first_failing_chunk": -1, "reason": "every chunk did what its summary says"})";
    } else if (r.phase == "reflect_chunk") {
      c.text = R"({"explanation": "the object slipped", "cause": "slipped", "failing_step": 1})";
    } else if (r.phase == "reflect_logic") {
      c.text = R"({"explanation": "The plan never opens the gripper, so the block is never released into the basket.", "failing_step": -1})";
    } else {
      const auto at = text.rfind("# Query: ");
      if (at == std::string::npos) return make_error(ErrorCode::bad_response, "no query in a " + r.phase + " prompt");
      std::string query = text.substr(at + 9, text.find('\n', at) - at - 9);
      while (!query.empty() && (query.back() == '.' || query.back() == ' ')) query.pop_back();
      const auto kind = r.phase == "compose" ? std::optional<LmpKind>(LmpKind::composer) : lmp_kind_from_string(r.phase);
      if (!kind) return make_error(ErrorCode::bad_response, "unknown phase " + r.phase);
      auto code = offline_->generate_lmp(*kind, query, LmpContext{});
      if (!code) return std::move(code).error();
      c.text = "```python\n" + code->code + "```\n";
    }
    return c;
  }

 private:
  std::unique_ptr<planning::OfflinePlanner> offline_;
};

struct RunOutcome {
  loop::TrainingResult training;
  loop::EvaluationResult evaluation;
};

RunOutcome train_and_evaluate(LanguageModel& model) {
  // Non-owning shared_ptr: the model outlives the run.
  std::shared_ptr<LanguageModel> m(&model, [](LanguageModel*) {});
  auto planner = planning::LlmPlanner::create(m);
  REQUIRE(planner.ok());
  // On the floating gripper: the scripted brain's programs were written for
  // its 10 cm jaws (this checks the loop's recording and replay, not the arm).
  auto executor = lmp::VoxelExecutor::create(sim::executor_config("floating"));
  REQUIRE(executor.ok());
  vireskill::testing::InMemorySkillStore store;
  auto reflector_made = reflect::VideoReflector::create(m, m, reflect::VideoReflectorOptions{.frames = 6});
  REQUIRE(reflector_made.ok());
  auto& reflector = **reflector_made;
  loop::LoopComponents parts{planner->get(), executor->get(), &store, []() -> Result<std::unique_ptr<Environment>> {
                               MujocoEnvironmentOptions o;
                               o.robot = "floating";
                               o.image_width = o.image_height = 64;
                               o.frame_rate_hz = 2;
                               auto env = MujocoEnvironment::create(o);
                               if (!env) return std::move(env).error();
                               return std::unique_ptr<Environment>(std::move(*env));
                             }};
  loop::Strategy strategy;
  strategy.name = "vireskill";
  strategy.on_failure = loop::FailureResponse::reflect_and_replan;
  strategy.reflector = &reflector;
  loop::TrainerOptions to;
  to.rounds = 1;
  to.iterations_per_round = 3;
  to.seed = 11;
  loop::Trainer trainer(parts, strategy, to);
  const std::vector<Task> tasks = {builtin("object/red_block_in_basket").task, builtin("rlbench/rubbish_in_bin").task};
  auto trained = trainer.run(tasks);
  REQUIRE(trained.ok());
  loop::EvaluatorOptions eo;
  eo.snapshots = 3;
  eo.trials = 2;
  eo.seed = 11;
  loop::Evaluator evaluator(parts, eo);
  auto evaluated = evaluator.run(tasks);
  REQUIRE(evaluated.ok());
  return {std::move(*trained), std::move(*evaluated)};
}

}  // namespace

TEST_CASE("recorded run: failure, video reflection, replan, success, replay with zero calls", "[sim][recorded]") {
  const auto dir = std::filesystem::temp_directory_path() / "vireskill_recorded_loop";
  std::filesystem::create_directories(dir);
  const std::string log_path = (dir / "calls.jsonl").string();
  std::filesystem::remove(log_path);

  ScriptedBrain brain;
  RunOutcome live;
  {
    auto log = CallLog::open(log_path, false);
    REQUIRE(log.ok());
    RecordingModel recording(brain, *log);
    live = train_and_evaluate(recording);
  }
  REQUIRE(live.training.records.size() == 6);
  for (int t = 0; t < 2; ++t) {
    const auto& first = live.training.records[static_cast<std::size_t>(3 * t)];
    const auto& second = live.training.records[static_cast<std::size_t>(3 * t + 1)];
    const auto& third = live.training.records[static_cast<std::size_t>(3 * t + 2)];
    INFO(first.task);
    CHECK_FALSE(first.success);
    CHECK(first.action == loop::IterationAction::replanned);
    REQUIRE(first.diagnosis);
    CHECK(first.model_calls() > 0);
    CHECK(second.success);
    CHECK(second.action == loop::IterationAction::stored);
    CHECK(third.success);
    CHECK(third.model_calls() == 0);  // the stored skill is replayed
  }
  // Neither first plan released its object: the VLM saw every chunk
  // succeed, the LLM found the logic error. (The rubbish's first plan used to
  // grasp too low and be refused, diagnosed from the error with no call; the
  // offline programs now raise a grasp clear of the table, and that path is
  // tested in unit_reflect.)
  for (std::size_t r : {std::size_t{0}, std::size_t{3}}) {
    INFO(live.training.records[r].diagnosis->explanation);
    CHECK(live.training.records[r].diagnosis->kind == DiagnosisKind::logic_error);
    CHECK(live.training.records[r].diagnosis->explanation.find("never opens the gripper") != std::string::npos);
    CHECK(live.training.records[r].usage.count("reflect_video") == 1);
  }
  for (const auto& s : live.evaluation.scores) {
    CHECK(s.model_calls == 0);
    if (s.snapshot >= 2) CHECK(s.successes == s.trials);
  }

  // The same run from the call log: no scripted brain, identical outcome.
  auto replay = ReplayModel::open(log_path, ReplayOptions{.repeat_last = false});
  REQUIRE(replay.ok());
  const RunOutcome again = train_and_evaluate(**replay);
  REQUIRE(again.training.records.size() == live.training.records.size());
  for (std::size_t i = 0; i < again.training.records.size(); ++i) {
    CHECK(again.training.records[i].success == live.training.records[i].success);
    CHECK(again.training.records[i].skill_hash == live.training.records[i].skill_hash);
    CHECK(again.training.records[i].action == live.training.records[i].action);
  }
  CHECK((*replay)->served_calls() == (*replay)->recorded_calls());
  std::filesystem::remove_all(dir);
}
