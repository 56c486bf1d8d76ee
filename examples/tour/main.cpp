// vireskill_tour: the built-in demo until the lifelong-loop CLI lands.
//
// Runs the real components on the built-in MuJoCo world, end to end for one
// motion: camera perception -> voxel value maps -> VoxPoser trajectory
// optimiser (exact and improved modes) -> collision-free refinement (OMPL +
// FCL) -> safety envelope -> the simulated robot follows it; then the skill
// memory: SQLite store, lexical embeddings and formula-R retrieval.
// Writes PNG frames and a skill database under the output directory.
//
//   vireskill_tour [OUTPUT_DIR]      (default: out/tour)

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "vireskill/memory/retriever.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"
#include "vireskill/models/lexical_embedder.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/sim/mujoco_environment.hpp"
#include "vireskill/sim/task_suite.hpp"
#include "vireskill/testing/example_skills.hpp"
#include "vireskill/vireskill.hpp"

using namespace vireskill;
namespace fs = std::filesystem;

namespace {
int fail(const char* what, const Error& e) {
  std::fprintf(stderr, "tour: %s: %s\n", what, e.describe().c_str());
  return 1;
}
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

int main(int argc, char** argv) {
  const fs::path out = argc > 1 ? argv[1] : "out/tour";
  fs::create_directories(out);
  std::printf("vireskill %s tour — output in %s\n\n", version_string(), out.string().c_str());

  // 1. The built-in suite.
  auto suite = sim::load_builtin_suite();
  if (!suite) return fail("loading the built-in suite", suite.error());
  std::map<std::string, int> per_group;
  for (const auto& d : *suite) ++per_group[d.task.group];
  std::printf("1. Built-in MuJoCo suite: %zu tasks (", suite->size());
  for (const auto& [g, n] : per_group) std::printf(" %s %d", g.c_str(), n);
  std::printf(" )\n");
  const sim::TaskDefinition* def = &suite->front();
  for (const auto& d : *suite)
    if (d.task.id == "object/red_block_in_basket") def = &d;
  std::printf("   task %s: \"%s\"\n", def->task.id.c_str(), def->task.description.c_str());

  auto env = sim::MujocoEnvironment::create();
  if (!env) return fail("creating the MuJoCo world", env.error());
  auto info = (*env)->reset(*def, 1);
  if (!info) return fail("reset", info.error());

  // 2. Perception from the rendered camera (depth + segmentation back-projected).
  std::printf("\n2. Perception (camera depth + segmentation):\n");
  std::map<std::string, ObjectObservation> seen;
  for (const auto& name : info->object_names) {
    auto obs = (*env)->detect(name);
    if (!obs) {
      std::printf("   %-14s not visible: %s\n", name.c_str(), obs.error().describe().c_str());
      continue;
    }
    const Eigen::Vector3d e = obs->aabb.extent() * 100.0;
    std::printf("   %-14s at (%.3f, %.3f, %.3f) m, %5zu points, box %.1f x %.1f x %.1f cm\n", name.c_str(),
                obs->position.x(), obs->position.y(), obs->position.z(), obs->points.size(), e.x(), e.y(), e.z());
    seen.emplace(name, std::move(*obs));
  }
  if (auto view = (*env)->render("front", false); view) {
    if (auto w = sim::write_png((out / "scene.png").string(), view->color); w)
      std::printf("   wrote %s\n", (out / "scene.png").string().c_str());
  }

  // 3. Voxel value maps and the VoxPoser trajectory optimiser.
  const std::string target = seen.count("basket") ? "basket" : seen.begin()->first;
  const Aabb ws = (*env)->workspace();
  auto mapping = WorkspaceMapping::create(ws, GridShape::cube(100));
  if (!mapping) return fail("workspace mapping", mapping.error());
  auto affordance = empty_scalar_map(ValueMapKind::affordance, mapping->shape());
  auto avoidance = empty_scalar_map(ValueMapKind::avoidance, mapping->shape());
  auto scene = OccupancyMap::create(mapping->shape(), 0);
  if (!affordance || !avoidance || !scene) return fail("maps", Error{ErrorCode::internal, "allocation"});
  const Aabb& box = seen.at(target).aabb;
  const Eigen::Vector3d goal(box.center().x(), box.center().y(), box.max.z() + 0.10);
  affordance->at_clamped(mapping->world_to_voxel(goal)) = 1.0;
  const PointCloud points = (*env)->scene_points();
  if (auto n = points_to_voxel_map(points.points, *mapping, *scene); !n) return fail("scene voxels", n.error());
  const VoxelIndex start = mapping->world_to_voxel((*env)->end_effector().pose.position);
  if (auto p = preprocess_avoidance(*avoidance, *affordance, *scene, MovableVoxels{start, nullptr}); !p)
    return fail("avoidance", p.error());
  std::printf("\n3. Value maps at 100^3 over the workspace; target: 10 cm above the %s\n", target.c_str());
  VoxelPath best;
  for (auto mode : {OptimiserMode::voxposer, OptimiserMode::improved}) {
    OptimiserConfig cfg;
    cfg.mode = mode;
    auto opt = ValueMapOptimiser::create(cfg);
    if (!opt) return fail("optimiser", opt.error());
    const auto t0 = Clock::now();
    auto path = opt->optimise(PlanRequest{start, &*affordance, &*avoidance, false});
    const double ms = ms_since(t0);
    if (!path) {
      std::printf("   %-8s mode: %s (%.1f ms)\n", mode == OptimiserMode::voxposer ? "voxposer" : "improved",
                  path.error().describe().c_str(), ms);
      continue;
    }
    std::printf("   %-8s mode: %3zu walk steps -> %3zu waypoints, reached target: %s, %.1f ms\n",
                mode == OptimiserMode::voxposer ? "voxposer" : "improved", path->raw_path.size(), path->path.size(),
                path->reached_target ? "yes" : "no", ms);
    if (mode == OptimiserMode::voxposer) best = std::move(*path);
  }
  if (best.path.empty()) return fail("optimise", Error{ErrorCode::no_path, "no voxel path"});

  // 4. Collision-free refinement, the safety envelope, and the robot follows.
  auto coarse = path_to_trajectory(best.path, *mapping, WaypointMaps{});
  if (!coarse) return fail("waypoints", coarse.error());
  CollisionWorldOptions cwo;
  cwo.workspace = ws;
  cwo.table_height = ws.min.z();
  auto world = CollisionWorld::from_environment(**env, cwo);
  if (!world) return fail("collision world", world.error());
  auto planner = MotionPlanner::create(*world);
  if (!planner) return fail("motion planner", planner.error());
  auto t0 = Clock::now();
  auto motion = planner->plan(*coarse);
  if (!motion) return fail("motion planning", motion.error());
  std::printf("\n4. Motion: %zu coarse waypoints -> %zu collision-free waypoints in %.1f ms\n", coarse->size(),
              motion->size(), ms_since(t0));
  auto timed = time_parametrise(*motion);
  if (!timed) return fail("time parametrisation", timed.error());
  *motion = std::move(*timed);
  SafetyEnvelopeConfig sec;
  sec.workspace = ws;
  sec.table_height = ws.min.z();
  auto envelope = SafetyEnvelope::create(sec, &*world);
  if (!envelope) return fail("envelope", envelope.error());
  if (auto v = envelope->first_violation(*motion)) {
    std::printf("   safety envelope rejects waypoint %zu (%s: %s); not sent to the robot\n", v->waypoint,
                v->rule.c_str(), v->detail.c_str());
  } else {
    t0 = Clock::now();
    auto followed = (*env)->follow(*motion, 0);
    if (!followed) return fail("follow", followed.error());
    int reached = 0;
    for (auto o : followed->outcomes) reached += o == WaypointOutcome::reached;
    const auto frames = (*env)->frames();
    std::printf("   envelope: passed; robot followed %d/%zu waypoints in %.0f ms, %zu frames recorded\n", reached,
                motion->size(), ms_since(t0), frames.size());
    if (!frames.empty() && sim::write_png((out / "after_motion.png").string(), frames.back()))
      std::printf("   wrote %s\n", (out / "after_motion.png").string().c_str());
  }

  // 5. A whole skill through the LMP executor: the plan's composer programs and
  //    low-level LMPs (hand-written here, as an LLM would write them) run in
  //    the sandbox, with no model: a replay.
  {
    const Skill skill = testing::pick_and_place_skill(
        {def->task.id, def->task.description, "red block", "basket", 10, true});
    lmp::VoxelExecutorConfig ec;
    ec.api.table_height = ws.min.z();
    auto executor = lmp::VoxelExecutor::create(ec);
    if (!executor) return fail("executor", executor.error());
    ExecOptions eo;
    eo.seed = 2;
    const auto te = Clock::now();
    auto rollout = (*executor)->run(skill, def->task, **env, eo);
    if (!rollout) return fail("executor", rollout.error());
    std::printf("\n5. The skill \"%s\" through the LMP executor (replay, %d model calls): %s in %.1f s, %zu frames\n",
                def->task.description.c_str(), rollout->model_calls(), rollout->success ? "SUCCESS" : "failed",
                ms_since(te) / 1000.0, rollout->frames.size());
    for (const auto& st : rollout->steps)
      std::printf("   step %d %-36s frames %3d-%3d %s\n", st.step_index + 1, ("'" + st.instruction + "'").c_str(),
                  st.frame_begin, st.frame_end, st.error ? st.error->describe().c_str() : "");
    if (!rollout->frames.empty() && sim::write_png((out / "after_skill.png").string(), rollout->frames.back()))
      std::printf("   wrote %s\n", (out / "after_skill.png").string().c_str());
    if (!rollout->success) {
      auto reflector = std::move(reflect::StateReflector::create()).value();  // default options are valid
      if (auto d = reflector->diagnose(def->task, skill, *rollout))
        std::printf("   state reflection: %s in chunk %d, step %d: %s\n", std::string(to_string(d->diagnosis.kind)).c_str(),
                    d->diagnosis.chunk_index + 1, d->diagnosis.step_index + 1, d->diagnosis.explanation.c_str());
    }
  }

  // 6. Skill memory: SQLite with snapshots, and formula-R retrieval.
  const fs::path db = out / "skills.db";
  fs::remove(db);
  auto store = SqliteSkillStore::open({.path = db.string()});
  if (!store) return fail("skill store", store.error());
  int iteration = 1;
  for (const auto& [id, item, container] : {std::tuple{"object/red_block_in_basket", "red block", "basket"},
                                           std::tuple{"object/green_can_in_basket", "green can", "basket"},
                                           std::tuple{"goal/bowl_on_plate", "black bowl", "plate"}}) {
    const Skill s = testing::pick_and_place_skill(
        {id, std::string("pick up the ") + item + " and place it in the " + container, item, container, 10, true});
    if (auto v = (*store)->put(s, iteration++); !v) return fail("put", v.error());
  }
  auto embedder = LexicalEmbedder::create();
  if (!embedder) return fail("embedder", embedder.error());
  auto retriever = Retriever::create(**store, **embedder);
  if (!retriever) return fail("retriever", retriever.error());
  RetrievalQuery q;
  q.task_id = "object/yellow_bottle_in_basket";
  q.task_description = "pick up the yellow bottle and place it in the basket";
  q.failed_plan.steps = {{"grasp the yellow bottle"}, {"move to 10cm on top of the basket"}, {"open gripper"}};
  auto hits = (*retriever)->retrieve(q);
  if (!hits) return fail("retrieve", hits.error());
  std::printf("\n6. Skill memory (%s): 3 skills stored; retrieval for \"%s\":\n", db.string().c_str(),
              q.task_description.c_str());
  for (const auto& h : *hits)
    std::printf("   %-28s by %-15s score %.2f\n", h.skill->task_id.c_str(),
                h.rule == RetrievalRule::task_similarity ? "task similarity" : "plan lines", h.score);

  std::printf("\nNot in this tour yet: planning from language (the offline and LLM planners), and so\n"
              "reflection-driven training and its report on this world — see docs/status.md.\n");
  return 0;
}
