// Solvability of the tasks imported from LIBERO's BDDL files (issue #20):
// for each task and seed, doing nothing must fail and the scripted solution
// (tests/sim/libero_solver.hpp: privileged state, waypoint programs) must
// succeed. Prints a table; fails when doing nothing ever succeeds, or when
// more than --max-unsupported tasks succeed on fewer than --min-successes seeds.
//
//   libero_solvability --libero DIR | --builtin [--seeds 10] [--min-successes 8]
//                      [--max-unsupported 4] [--jobs 2] [--tasks a,b] [--verbose] [--robot panda]
//                      [--script generic|own] [--timestep S]
//
// --script own (with --builtin): each built-in task's hand-written solution
// (solutions.hpp) instead of the generic script.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../libero_solver.hpp"
#include "../solutions.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/sim/libero.hpp"
#include "vireskill/sim/task_suite.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

struct Outcome {
  int solved = 0;
  int idle_succeeded = 0;
  int errors = 0;
  std::string first_error;
  double seconds = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string dir;
  int seeds = 10, min_successes = 8, max_unsupported = 4, jobs = 2;
  bool verbose = false;
  std::string png_dir;  // debugging: the front camera after each attempt
  std::string robot = "floating";  // --robot panda: the scripted solutions on the arm
  std::string script = "generic";
  double timestep = 0.0;  // --timestep: the physics step (s); 0 = the world's default
  std::vector<std::string> only;
  for (int i = 1; i < argc; ++i) {
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", argv[i]);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--libero")) dir = next();
    else if (!std::strcmp(argv[i], "--builtin")) dir = "builtin";
    else if (!std::strcmp(argv[i], "--seeds")) seeds = std::atoi(next().c_str());
    else if (!std::strcmp(argv[i], "--min-successes")) min_successes = std::atoi(next().c_str());
    else if (!std::strcmp(argv[i], "--max-unsupported")) max_unsupported = std::atoi(next().c_str());
    else if (!std::strcmp(argv[i], "--jobs")) jobs = std::max(1, std::atoi(next().c_str()));
    else if (!std::strcmp(argv[i], "--verbose")) verbose = true;
    else if (!std::strcmp(argv[i], "--robot")) robot = next();
    else if (!std::strcmp(argv[i], "--png")) png_dir = next();
    else if (!std::strcmp(argv[i], "--script")) script = next();
    else if (!std::strcmp(argv[i], "--timestep")) timestep = std::atof(next().c_str());
    else if (!std::strcmp(argv[i], "--tasks")) {
      std::string list = next();
      for (std::size_t start = 0; start <= list.size();) {
        const auto comma = list.find(',', start);
        only.push_back(list.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
    } else {
      std::fprintf(stderr, "unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  if (script != "generic" && !(script == "own" && dir == "builtin")) {
    std::fprintf(stderr, "--script is generic, or own with --builtin\n");
    return 2;
  }
  if (dir.empty()) {
    std::fprintf(stderr, "usage: libero_solvability --libero DIR [--seeds N] ...\n");
    return 2;
  }
  if (std::getenv("PROBE_VERBOSE")) set_log_level(LogLevel::info);  // the world says what the gripper hit
  // --builtin: the built-in suite's tasks, solved by the same generic script.
  auto all = dir == "builtin" ? load_builtin_suite() : load_libero_directory(dir);
  if (!all) {
    std::fprintf(stderr, "%s\n", all.error().describe().c_str());
    return 2;
  }
  std::vector<TaskDefinition> tasks;
  for (auto& d : *all)
    if (only.empty() || std::find(only.begin(), only.end(), d.task.id) != only.end()) tasks.push_back(std::move(d));

  std::vector<Outcome> outcomes(tasks.size());
  std::atomic<std::size_t> next_unit{0};
  std::mutex print;
  const std::size_t units = tasks.size() * static_cast<std::size_t>(seeds);
  auto worker = [&] {
    MujocoEnvironmentOptions o;
    o.rendering = !png_dir.empty();  // the script reads state, not frames
    o.robot = robot;
    o.frame_rate_hz = 0.0;
    if (timestep > 0.0) o.timestep = timestep;
    auto env = MujocoEnvironment::create(o);
    if (!env) {
      std::fprintf(stderr, "%s\n", env.error().describe().c_str());
      std::exit(2);
    }
    for (std::size_t u; (u = next_unit++) < units;) {
      const std::size_t t = u / static_cast<std::size_t>(seeds);
      const auto seed = static_cast<std::uint64_t>(u % static_cast<std::size_t>(seeds));
      const auto start = std::chrono::steady_clock::now();
      bool idle_ok = false, solved = false;
      std::string error;
      if (auto r = (*env)->reset(tasks[t], seed); !r) {
        error = r.error().describe();
      } else {
        // Doing nothing: the goal must not hold at the start nor after two quiet seconds.
        idle_ok = (*env)->success();
        if (auto i = (*env)->idle(2.0); !i) error = i.error().describe();
        idle_ok = idle_ok || (*env)->success();
        if (error.empty() && (*env)->reset(tasks[t], seed)) {
          try {
            if (script == "own") {
              scripted::Script own(**env);
              scripted::solutions().at(tasks[t].task.id)(own);
            } else {
              scripted::LiberoSolver solver(**env);
              solver.solve();
            }
            (void)(*env)->idle(1.0);
            solved = (*env)->success();
            if (verbose && !solved) {
              const auto st = (*env)->state();
              for (const auto& g : (*env)->goal_predicates()) {
                std::fprintf(stderr, "  goal %s\n", g.c_str());
                if (auto leaf = scripted::parse_leaf(g); leaf && leaf->args.size() == 2)
                  if (auto box = (*env)->region_box(leaf->args[1]))
                    std::fprintf(stderr, "    region centre %.3f %.3f %.3f half %.3f %.3f %.3f\n", box->centre.x(), box->centre.y(),
                                 box->centre.z(), box->half.x(), box->half.y(), box->half.z());
              }
              for (const auto& [part, q] : st->joints) std::fprintf(stderr, "  joint %s = %.3f\n", part.c_str(), q);
              for (const auto& ob : st->objects)
                std::fprintf(stderr, "  %-28s origin %.3f %.3f %.3f  box %.3f..%.3f %.3f..%.3f %.3f..%.3f\n", ob.name.c_str(),
                             ob.pose.position.x(), ob.pose.position.y(), ob.pose.position.z(), ob.aabb.min.x(), ob.aabb.max.x(),
                             ob.aabb.min.y(), ob.aabb.max.y(), ob.aabb.min.z(), ob.aabb.max.z());
            }
            if (!png_dir.empty())
              if (auto v = (*env)->render("front", false)) {
                std::string file = tasks[t].task.id + "_" + std::to_string(seed) + ".png";
                std::replace(file.begin(), file.end(), '/', '_');
                (void)write_png(png_dir + "/" + file, v->color);
              }
          } catch (const std::exception& e) {
            error = e.what();
          }
        }
      }
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::lock_guard lock(print);
      auto& out = outcomes[t];
      out.solved += solved ? 1 : 0;
      out.idle_succeeded += idle_ok ? 1 : 0;
      if (!error.empty() && out.errors++ == 0) out.first_error = error;
      out.seconds += secs;
      if (verbose)
        std::fprintf(stderr, "%s seed %llu: %s%s (%.1f s)\n", tasks[t].task.id.c_str(), static_cast<unsigned long long>(seed),
                     solved ? "solved" : "not solved", idle_ok ? ", IDLE SUCCEEDED" : "", secs);
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < jobs; ++k) pool.emplace_back(worker);
  for (auto& th : pool) th.join();

  int unsupported = 0, idle_failures = 0;
  std::printf("| task | scripted solution | doing nothing | s per seed |\n|---|---|---|---|\n");
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    const auto& o = outcomes[t];
    const bool ok = o.solved >= min_successes;
    unsupported += ok ? 0 : 1;
    idle_failures += o.idle_succeeded;
    std::printf("| %s | %d/%d%s | %s | %.1f |\n", tasks[t].task.id.c_str(), o.solved, seeds, ok ? "" : " (below)",
                o.idle_succeeded ? "SUCCEEDED" : "fails", o.seconds / seeds);
    if (o.errors) std::printf("|   error | %s | | |\n", o.first_error.c_str());
  }
  std::printf("\n%zu tasks, %d seeds: %d below %d/%d (at most %d allowed); doing nothing succeeded %d times\n", tasks.size(), seeds,
              unsupported, min_successes, seeds, max_unsupported, idle_failures);
  return idle_failures == 0 && unsupported <= max_unsupported ? 0 : 1;
}
