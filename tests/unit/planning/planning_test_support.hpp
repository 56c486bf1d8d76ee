#pragma once
// Helpers for the LlmPlanner tests: planners over a ScriptedModel, the
// few-shot examples of a template, a FakeEnvironment scene per example, and
// the blocks fixtures of the executor tests (tests/unit/lmp).

#include <memory>
#include <regex>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "unit/lmp/voxposer_test_support.hpp"
#include "vireskill/lmp/voxposer_api.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "vireskill/testing/testing.hpp"

namespace planning_test {

using namespace vireskill;
using namespace vireskill::planning;
using voxposer_test::blocks_scene;
using voxposer_test::blocks_task;
inline Skill red_on_blue() { return voxposer_test::red_on_blue_skill(); }
inline lmp::VoxelExecutorConfig fake_executor_config() { return voxposer_test::fake_config(); }

inline std::unique_ptr<LlmPlanner> make_planner(std::shared_ptr<LanguageModel> model, LlmPlannerConfig cfg = {}) {
  auto p = LlmPlanner::create(std::move(model), std::move(cfg));
  if (!p) FAIL("LlmPlanner::create: " << p.error().describe());
  return std::move(p).value();
}

inline bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// The query of the last `# Query:` line of the request's prompt (without the final '.').
inline std::string last_query(const ChatRequest& r) {
  if (r.messages.size() < 2) return {};
  const std::string& p = r.messages[1].content;
  const auto at = p.rfind("# Query: ");
  if (at == std::string::npos) return {};
  std::string q = p.substr(at + 9, p.find('\n', at) - at - 9);
  if (!q.empty() && q.back() == '.') q.pop_back();
  return q;
}

/// composer("...") lines and "# done": a planner reply for `plan`.
inline std::string plan_reply(const Plan& plan) {
  std::string s;
  for (const auto& st : plan.steps) s += "composer(\"" + st.instruction + "\")\n";
  return s + "# done\n";
}

struct FewShot {
  std::vector<std::string> objects;
  std::string query;
  std::string code;  ///< the lines after `# Query:` up to the next example
};

/// The few-shot examples of a template: each starts with a literal
/// `objects = [...]` line; its answer follows the next `# Query:` line.
inline std::vector<FewShot> examples_of(const std::string& text) {
  std::vector<FewShot> out;
  std::vector<std::string> lines;
  for (std::size_t pos = 0; pos <= text.size();) {
    const auto nl = text.find('\n', pos);
    lines.push_back(text.substr(pos, nl == std::string::npos ? std::string::npos : nl - pos));
    if (nl == std::string::npos) break;
    pos = nl + 1;
  }
  const std::regex quoted("'([^']*)'");
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind("objects = [", 0) != 0) continue;
    FewShot ex;
    for (std::sregex_iterator it(lines[i].begin(), lines[i].end(), quoted), end; it != end; ++it)
      ex.objects.push_back((*it)[1]);
    std::size_t j = i + 1;
    while (j < lines.size() && lines[j].rfind("# Query: ", 0) != 0) ++j;
    if (j == lines.size()) break;
    ex.query = lines[j].substr(9);
    if (!ex.query.empty() && ex.query.back() == '.') ex.query.pop_back();
    std::size_t k = j + 1;
    for (; k < lines.size() && lines[k].rfind("objects =", 0) != 0 && lines[k].rfind("{{", 0) != 0; ++k)
      ex.code += lines[k] + "\n";
    while (ex.code.size() >= 2 && ex.code.substr(ex.code.size() - 2) == "\n\n") ex.code.pop_back();
    out.push_back(std::move(ex));
    i = k - 1;
  }
  return out;
}

/// A FakeEnvironment holding the example's objects (small boxes, each
/// further back and further right than the one before) and the VoxPoser API
/// over it; every parse_query_obj('<name>') is the detect program.
struct ExampleScene {
  std::unique_ptr<testing::FakeEnvironment> env;
  testing::RecordingPlanner generator;
  Skill skill;
  std::unique_ptr<lmp::LmpProvider> provider;
  lmp::ProgramCache cache;
  std::unique_ptr<lmp::VoxPoserApi> api;

  explicit ExampleScene(const std::vector<std::string>& objects) {
    testing::FakeSceneConfig cfg;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const double x = 0.25 - 0.12 * static_cast<double>(i), y = -0.2 + 0.1 * static_cast<double>(i);
      cfg.objects.push_back({objects[i], voxposer_test::block_at(x, y, 0.03), true});
      generator.script_lmp(LmpKind::parse_query_obj, objects[i], testing::detect_program(objects[i]));
    }
    generator.script_lmp(LmpKind::parse_query_obj, "gripper", testing::detect_program("gripper"));
    env = std::make_unique<testing::FakeEnvironment>(cfg);
    REQUIRE(env->reset(Task{"t", "example", "", "", {}}, 0));
    provider = std::make_unique<lmp::LmpProvider>(skill, &generator);
    lmp::VoxPoserApiConfig api_cfg;
    api_cfg.table_height = 0.0;
    auto a = lmp::VoxPoserApi::create(*env, *provider, cache, nullptr, api_cfg);
    REQUIRE(a);
    api = std::move(a).value();
  }
};

}  // namespace planning_test
