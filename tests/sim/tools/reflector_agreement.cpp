// How often the perception-grounded reflector agrees with the oracle
// (StateReflector, privileged state) on failed rollouts of the built-in suite:
// the same first failing chunk and the same FailureCause.
//
//   reflector_agreement [--failures N] [--min-agreement F] [--image PX] [--frame-rate HZ] [--jobs J]
//
// Rollouts are the offline planner's first plans for each task with planner
// seeds 1, 2, ... (executed with the same seeds), until N have failed. Prints
// the agreement over all failures and over those the reflectors had to
// judge from the scene (not ended by an error, which every reflector
// diagnoses the same way), and the confusion of causes. Exits 1 when the
// judged agreement is below --min-agreement (the ctest threshold).
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/perception.hpp"
#include "vireskill/reflect/perception_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/sim/task_suite.hpp"

using namespace vireskill;

namespace {

struct Pair {
  std::string task;
  std::uint64_t seed = 0;
  Diagnosis oracle, perceived;
  bool terminal = false;
  std::string error;  ///< the terminal error's code, if any
};

int arg_int(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == name) return std::atoi(argv[i + 1]);
  return fallback;
}
double arg_real(int argc, char** argv, const char* name, double fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == name) return std::atof(argv[i + 1]);
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  int wanted = arg_int(argc, argv, "--failures", 200);
  const double min_agreement = arg_real(argc, argv, "--min-agreement", 0.0);
  const int image = arg_int(argc, argv, "--image", 128);
  const double frame_rate = arg_real(argc, argv, "--frame-rate", 2.0);
  const int jobs = std::max(1, arg_int(argc, argv, "--jobs", 2));
  const bool verbose = arg_int(argc, argv, "--verbose", 0) != 0;
  std::string only_task;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--task") only_task = argv[i + 1];
  const auto only_seed = static_cast<std::uint64_t>(arg_int(argc, argv, "--seed", 1));
  // --judged N: collect until N failures not ended by an error (0: count every failure).
  const int judged_wanted = arg_int(argc, argv, "--judged", 0);

  if (judged_wanted > 0) wanted = judged_wanted;
  auto suite = sim::load_builtin_suite();
  auto planner = planning::OfflinePlanner::create();
  auto executor = lmp::VoxelExecutor::create(sim::executor_config());
  auto oracle = reflect::StateReflector::create();
  auto perceiving = reflect::PerceptionReflector::create();
  if (!suite || !planner || !executor || !oracle || !perceiving) {
    std::fprintf(stderr, "setup failed\n");
    return 2;
  }
  std::vector<Pair> pairs;
  std::mutex mutex;
  std::atomic<int> next{0}, failures{0}, rollouts{0};
  auto worker = [&] {
    sim::MujocoEnvironmentOptions eo;
    eo.image_width = eo.image_height = image;
    eo.frame_rate_hz = frame_rate;
    eo.record_perception = arg_int(argc, argv, "--perception", 1) != 0;
    auto env = sim::MujocoEnvironment::create(eo);
    if (!env) return;
    const int tasks = static_cast<int>(suite->size());
    for (int n = next++; failures.load() < wanted && n < 200 * tasks; n = next++) {
      const auto& def = (*suite)[static_cast<std::size_t>(n % tasks)];
      const std::uint64_t seed = static_cast<std::uint64_t>(n / tasks + 1);
      auto info = (*env)->reset(def.task, seed);
      if (!info) continue;
      PlanContext ctx;
      ctx.object_names = info->object_names;
      ctx.seed = seed * 7919;
      auto plan = (*planner)->plan(def.task, ctx);
      if (!plan) continue;
      Skill skill{def.task.id, def.task.description, plan->plan, {}, {}};
      if (!only_task.empty() && (def.task.id != only_task || seed != only_seed)) continue;
      ExecOptions x;
      x.seed = seed;
      x.code_generator = planner->get();
      auto rollout = (*executor)->run(skill, def.task, **env, x);
      if (rollout && !only_task.empty()) {
        // --task ID --seed S: what each step ended with, seen and as the simulator knows it.
        for (const auto& r : rollout->steps) {
          std::printf("step %d '%s' frames [%d, %d)\n", r.step_index, r.instruction.c_str(), r.frame_begin, r.frame_end);
          if (r.end_effector)
            std::printf("  gripper at (%.3f %.3f %.3f) opening %.2f\n", r.end_effector->pose.position.x(),
                        r.end_effector->pose.position.y(), r.end_effector->pose.position.z(), r.end_effector->gripper_opening);
          if (r.frame_end > r.frame_begin) {
            auto seen = reflect::perceive(rollout->frames[static_cast<std::size_t>(r.frame_end - 1)], {}, 1);
            if (seen)
              for (const auto& o : seen->objects)
                std::printf("  seen  %-14s min (%.3f %.3f %.3f) max (%.3f %.3f %.3f) px %d lit %.2f rgb (%.2f %.2f %.2f)\n",
                            o.label.c_str(), o.box.min.x(), o.box.min.y(), o.box.min.z(), o.box.max.x(), o.box.max.y(),
                            o.box.max.z(), o.pixels, o.lit_fraction, o.mean_rgb.x(), o.mean_rgb.y(), o.mean_rgb.z());
          }
          if (r.end_state)
            for (const auto& [j, v] : r.end_state->joints) std::printf("  joint %-14s %.3f\n", j.c_str(), v);
          if (r.end_state)
            for (const auto& o : r.end_state->objects)
              std::printf("  truth %-14s min (%.3f %.3f %.3f) max (%.3f %.3f %.3f)%s\n", o.name.c_str(), o.aabb.min.x(),
                          o.aabb.min.y(), o.aabb.min.z(), o.aabb.max.x(), o.aabb.max.y(), o.aabb.max.z(),
                          r.end_state->held == o.name ? " held" : "");
        }
      }
      ++rollouts;
      if (!rollout || rollout->success) continue;
      for (auto& [k, code] : rollout->generated_code) skill.code[k] = code;
      auto a = (*oracle)->diagnose(def.task, skill, *rollout);
      auto b = (*perceiving)->diagnose(def.task, skill, *rollout);
      if (!a || !b) {
        std::fprintf(stderr, "%s seed %llu: %s\n", def.task.id.c_str(), static_cast<unsigned long long>(seed),
                     (!a ? a.error() : b.error()).describe().c_str());
        continue;
      }
      std::lock_guard lock(mutex);
      if (failures.load() >= wanted) break;
      if (verbose && !(a->diagnosis.chunk_index == b->diagnosis.chunk_index && a->diagnosis.cause == b->diagnosis.cause))
        std::printf("DIFF %s seed %llu\n  oracle    : chunk %d step %d %s: %s\n  perception: chunk %d step %d %s: %s\n",
                    def.task.id.c_str(), static_cast<unsigned long long>(seed), a->diagnosis.chunk_index,
                    a->diagnosis.step_index, std::string(to_string(a->diagnosis.cause)).c_str(),
                    a->diagnosis.explanation.c_str(), b->diagnosis.chunk_index, b->diagnosis.step_index,
                    std::string(to_string(b->diagnosis.cause)).c_str(), b->diagnosis.explanation.c_str());
      const Error* e = rollout->terminal_error();
      pairs.push_back({def.task.id, seed, a->diagnosis, b->diagnosis, e != nullptr, e ? std::string(to_string(e->code)) : ""});
      if (judged_wanted == 0 || !e) ++failures;
    }
  };
  {
    std::vector<std::jthread> pool;
    for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  }

  int same_all = 0, judged = 0, same_judged = 0, same_chunk_judged = 0;
  std::map<std::pair<std::string, std::string>, int> confusion;
  std::map<std::string, int> errors;
  for (const auto& p : pairs)
    if (p.terminal) ++errors[p.error];
  std::map<std::string, std::pair<int, int>> by_task;  // agreeing, judged
  for (const auto& p : pairs) {
    const bool same = p.oracle.chunk_index == p.perceived.chunk_index && p.oracle.cause == p.perceived.cause;
    same_all += same;
    if (p.terminal) continue;
    ++judged;
    same_judged += same;
    same_chunk_judged += p.oracle.chunk_index == p.perceived.chunk_index;
    ++confusion[{std::string(to_string(p.oracle.cause)), std::string(to_string(p.perceived.cause))}];
    auto& t = by_task[p.task];
    t.first += same;
    ++t.second;
  }
  const double all = pairs.empty() ? 0.0 : static_cast<double>(same_all) / static_cast<double>(pairs.size());
  const double judged_rate = judged == 0 ? 0.0 : static_cast<double>(same_judged) / judged;
  std::printf("rollouts %d, failed %zu (image %d px, %.1f frames/s)\n", rollouts.load(), pairs.size(), image, frame_rate);
  std::printf("agreement (same first failing chunk and cause), all failures:        %5.1f %% (%d / %zu)\n", 100 * all,
              same_all, pairs.size());
  std::printf("agreement, failures judged from the scene (no terminal error):       %5.1f %% (%d / %d)\n",
              100 * judged_rate, same_judged, judged);
  std::printf("same first failing chunk, judged failures:                           %5.1f %% (%d / %d)\n",
              judged == 0 ? 0.0 : 100.0 * same_chunk_judged / judged, same_chunk_judged, judged);
  std::printf("\nrollouts ended by an error (diagnosed alike by every reflector):");
  for (const auto& [code, n] : errors) std::printf(" %s %d", code.c_str(), n);
  std::printf("\n\n| oracle cause | perception cause | count |\n|---|---|---|\n");
  for (const auto& [k, n] : confusion) std::printf("| %s | %s | %d |\n", k.first.c_str(), k.second.c_str(), n);
  std::printf("\n| task | agreeing / judged |\n|---|---|\n");
  for (const auto& [t, c] : by_task) std::printf("| %s | %d / %d |\n", t.c_str(), c.first, c.second);
  if (judged == 0 || judged_rate < min_agreement) {
    std::printf("\nFAIL: judged agreement %.3f is below %.3f\n", judged_rate, min_agreement);
    return 1;
  }
  return 0;
}
