// Writes a report of a small run on the fakes: two strategies, two task
// groups, diagnosed failures with evidence frames. Used by the browser test.
#include <cstdio>

#include "vireskill/loop/evaluator.hpp"
#include "vireskill/loop/report.hpp"
#include "vireskill/loop/trainer.hpp"
#include "vireskill/testing/testing.hpp"

using namespace vireskill;
using namespace vireskill::loop;
using namespace vireskill::testing;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  FakeSceneConfig cfg;
  cfg.objects = {{"red block", {{0.1, 0.1, 0.0}, {0.14, 0.14, 0.04}}, true}};
  EnvironmentFactory envs = [cfg]() -> Result<std::unique_ptr<Environment>> {
    return std::make_unique<FakeEnvironment>(cfg);
  };
  std::vector<Task> tasks{{"a/1", "put the red block on the plate", "test", "object", {}},
                          {"a/2", "put the red block in the basket", "test", "object", {}},
                          {"b/1", "put the red block next to the bowl", "test", "spatial", {}}};
  ReportInput in;
  in.title = "sample report";
  in.tasks = tasks;
  in.notes = "Fakes only: RecordingPlanner, RecordingExecutor, RecordingReflector.";
  for (const std::string name : {"voxposer", "vireskill"}) {
    RecordingPlanner planner;
    planner.script_plans({Plan{{{"grasp the red block"}, {"open gripper"}}}})
        .script_replans({Plan{{{"grasp the red block"}, {"move to 5cm on top of the plate"}, {"open gripper"}}}});
    RecordingExecutor exec;
    exec.set_outcome([](const Skill& s, const Task& t, std::uint64_t seed) {
      return s.plan.steps.size() == 3 && (t.id != "b/1" || seed % 3 == 0);
    });
    RecordingReflector refl;
    InMemorySkillStore store;
    LoopComponents parts{&planner, &exec, &store, envs};
    Strategy s{name, name == "voxposer" ? FailureResponse::keep : FailureResponse::reflect_and_replan, &refl, {}, true};
    auto tr = Trainer(parts, s).run(tasks);
    auto ev = Evaluator(parts).run(tasks);
    if (!tr || !ev) {
      std::fprintf(stderr, "run failed\n");
      return 1;
    }
    // The fake executor records no frames: attach a synthetic one to show the gallery.
    for (auto& r : tr->records)
      if (r.diagnosis) {
        Frame f;
        f.width = f.height = 16;
        f.rgb.assign(16 * 16 * 3, 0);
        for (int i = 0; i < 16; ++i) f.rgb[static_cast<std::size_t>((i * 16 + i) * 3)] = 255;
        r.evidence.push_back(f);
      }
    in.runs.push_back({name, std::move(*tr), std::move(*ev), 0.1, 0.1});
  }
  auto w = write_report(in, argv[1]);
  if (!w) {
    std::fprintf(stderr, "%s\n", w.error().describe().c_str());
    return 1;
  }
  std::printf("%s", format_table(last_iteration_table(in)).c_str());
  return 0;
}
