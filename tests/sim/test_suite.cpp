// The built-in suite: every task is solvable by its scripted reference
// solution on at least 9 of 10 seeds, and doing nothing does not succeed.
#include <set>

#include "libero_solver.hpp"
#include "sim_fixtures.hpp"
#include "solutions.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

// Of 18 on >= 2 of 3 seeds, either script: 18 when measured, a margin of one.
constexpr int kMeasuredArmSuiteTasks = 17;
// Of 18 on >= 2 of 3 seeds by the generic script alone: 14 when measured, a margin of one.
constexpr int kMeasuredGenericArmSuiteTasks = 13;

// The hand-written solutions on the floating gripper they were written for
// (on the Panda: the test case below).
void check_group(const std::string& group) {
  auto env = testing::make_env(/*rendering=*/false, 0.0, 256, "floating");
  auto suite = load_builtin_suite();
  REQUIRE(suite.ok());
  int tasks = 0;
  for (const auto& def : *suite) {
    if (def.task.group != group) continue;
    ++tasks;
    INFO("task " << def.task.id);
    const auto& all = scripted::solutions();
    auto solution = all.find(def.task.id);
    REQUIRE(solution != all.end());
    int successes = 0;
    for (std::uint64_t seed = 0; seed < 10; ++seed) {
      REQUIRE(env->reset(def, seed).ok());
      scripted::Script script(*env);
      solution->second(script);
      REQUIRE(env->idle(0.5).ok());
      successes += env->success() ? 1 : 0;
    }
    CHECK(successes >= 9);
    // Doing nothing: the scene alone never satisfies the goal.
    for (std::uint64_t seed = 0; seed < 3; ++seed) {
      REQUIRE(env->reset(def, seed).ok());
      REQUIRE(env->idle(1.0).ok());
      CHECK_FALSE(env->success());
    }
  }
  CHECK(tasks >= 2);
}

}  // namespace

TEST_CASE("suite: at least 16 tasks in the five groups - each with a reference solution", "[sim][suite]") {
  auto suite = load_builtin_suite();
  REQUIRE(suite.ok());
  CHECK(suite->size() >= 16);
  std::set<std::string> groups, ids;
  for (const auto& d : *suite) {
    groups.insert(d.task.group);
    ids.insert(d.task.id);
    CHECK_FALSE(d.task.description.empty());
    CHECK(scripted::solutions().count(d.task.id) == 1);
  }
  CHECK(groups == std::set<std::string>{"goal", "long", "object", "rlbench", "spatial"});
  CHECK(ids.size() == suite->size());
}

// The built-in suite's scripted solutions on the Panda (issue 35): each task's
// hand-written solution (written for the floating gripper's 10 cm jaws) and
// the generic script that solves LIBERO's tasks on the arm (libero_solver.hpp:
// grasps, releases and pushes where the Panda's palm fits). A task is solved
// on the arm when either script solves it on >= 2 of 3 seeds; the table of
// both is printed.
TEST_CASE("suite: the scripted solutions on the Panda", "[sim][suite][arm]") {
  auto made = testing::make_env(/*rendering=*/false, 0.0, 256, "panda");
  auto& env = *made;
  auto suite = load_builtin_suite();
  REQUIRE(suite.ok());
  int solved_tasks = 0, by_generic = 0;
  std::string table;
  for (const auto& def : *suite) {
    const auto& solution = scripted::solutions().at(def.task.id);
    int own = 0, generic = 0;
    std::string why;
    for (std::uint64_t seed = 0; seed < 3; ++seed) {
      if (auto r = env.reset(def, seed); !r) {
        why = r.error().describe();
        break;
      }
      scripted::Script script(env);
      solution(script);
      REQUIRE(env.idle(0.5).ok());
      own += env.success() ? 1 : 0;
      REQUIRE(env.reset(def, seed).ok());
      try {
        scripted::LiberoSolver solver(env);
        solver.solve();
      } catch (const std::exception& e) {  // a goal it cannot read ("no object table")
        why = e.what();
      }
      REQUIRE(env.idle(0.5).ok());
      generic += env.success() ? 1 : 0;
    }
    solved_tasks += std::max(own, generic) >= 2 ? 1 : 0;
    by_generic += generic >= 2 ? 1 : 0;
    table += def.task.id + ": own " + std::to_string(own) + "/3, generic " + std::to_string(generic) + "/3" +
             (why.empty() ? "" : " (" + why + ")") + "\n";
  }
  WARN(table);
  CHECK(solved_tasks >= kMeasuredArmSuiteTasks);
  CHECK(by_generic >= kMeasuredGenericArmSuiteTasks);
}

TEST_CASE("suite: object tasks solved on >= 9/10 seeds", "[sim][suite]") { check_group("object"); }
TEST_CASE("suite: spatial tasks solved on >= 9/10 seeds", "[sim][suite]") { check_group("spatial"); }
TEST_CASE("suite: goal tasks solved on >= 9/10 seeds", "[sim][suite]") { check_group("goal"); }
TEST_CASE("suite: long tasks solved on >= 9/10 seeds", "[sim][suite]") { check_group("long"); }
TEST_CASE("suite: rlbench tasks solved on >= 9/10 seeds", "[sim][suite]") { check_group("rlbench"); }
