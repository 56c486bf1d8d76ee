// Benchmarks for the motion module (docs/benchmarks.md, "## motion").
//   collision checks/s: gripper vs a 50k-point scene and vs a few boxes
//   planning: clear path, one box in the way, a narrow gap (seed varies per
//             iteration; median_ms / p90_ms counters are over iterations)
//   envelope validation and time parametrisation of 1000 waypoints

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include "vireskill/motion/arm_planner.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/robot_model.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"

using namespace vireskill;

namespace {

const Aabb kWorkspace{{0.0, -0.5, 0.0}, {1.0, 0.5, 0.6}};

Pose at(double x, double y, double z) {
  Pose p;
  p.position = {x, y, z};
  return p;
}

CollisionWorld tabletop() {
  CollisionWorldOptions o;
  o.workspace = kWorkspace;
  o.table_height = 0.0;
  return std::move(CollisionWorld::create(o)).value();
}

// 50k points on the surfaces of a few tabletop objects plus the table top.
PointCloud cluttered_cloud(std::size_t n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::vector<Aabb> objects = {{{0.3, -0.3, 0.0}, {0.4, -0.2, 0.15}}, {{0.5, 0.1, 0.0}, {0.58, 0.2, 0.25}},
                                     {{0.7, -0.1, 0.0}, {0.85, 0.05, 0.08}}, {{0.2, 0.25, 0.0}, {0.3, 0.35, 0.3}}};
  PointCloud c;
  c.points.reserve(n);
  while (c.points.size() < n) {
    if (c.points.size() % 3 == 0) {  // table top
      c.points.emplace_back(u(rng), u(rng) - 0.5, 0.0);
      continue;
    }
    const Aabb& b = objects[c.points.size() % objects.size()];
    Eigen::Vector3d p = b.min + (b.max - b.min).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const int face = static_cast<int>(u(rng) * 5);  // snap to one of 5 faces (no bottom)
    if (face < 3) p[face] = b.max[face];
    else p[face - 3] = b.min[face - 3];
    c.points.push_back(p);
  }
  return c;
}

std::vector<Pose> random_poses(std::size_t n) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> x(0.1, 0.9), y(-0.4, 0.4), z(0.02, 0.45), yaw(-M_PI, M_PI);
  std::vector<Pose> poses;
  for (std::size_t i = 0; i < n; ++i) {
    Pose p = at(x(rng), y(rng), z(rng));
    p.orientation = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ());
    poses.push_back(p);
  }
  return poses;
}

void BM_CollisionCheck_Cloud50k(benchmark::State& state) {
  auto world = tabletop();
  auto stats = world.add_point_cloud("scene", cluttered_cloud(50000));
  const auto poses = random_poses(1024);
  std::size_t i = 0, hits = 0;
  for (auto _ : state) {
    const auto hit = world.first_collision(poses[i++ & 1023], 1.0);
    hits += hit.has_value();
    benchmark::DoNotOptimize(hit);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["voxels"] = static_cast<double>(stats->voxels);
  state.counters["boxes"] = static_cast<double>(stats->boxes);
  state.counters["hit_fraction"] = static_cast<double>(hits) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_CollisionCheck_Cloud50k);

void BM_CollisionCheck_FiveBoxes(benchmark::State& state) {
  auto world = tabletop();
  for (int k = 0; k < 5; ++k)
    (void)world.add_box("box " + std::to_string(k),
                        Aabb{{0.15 + 0.15 * k, -0.1, 0.0}, {0.22 + 0.15 * k, 0.1, 0.1 + 0.05 * k}});
  const auto poses = random_poses(1024);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(world.first_collision(poses[i++ & 1023], 1.0));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_CollisionCheck_FiveBoxes);

void BM_VoxeliseCloud50k(benchmark::State& state) {
  const PointCloud cloud = cluttered_cloud(50000);
  for (auto _ : state) {
    auto world = tabletop();
    benchmark::DoNotOptimize(world.add_point_cloud("scene", cloud));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * 50000));
}
BENCHMARK(BM_VoxeliseCloud50k)->Unit(benchmark::kMillisecond);

// Plans `query` once per iteration with a different seed; reports median / p90.
void run_planning(benchmark::State& state, const CollisionWorld& world, const Trajectory& query) {
  std::vector<double> ms;
  std::uint64_t seed = 1;
  std::size_t failures = 0;
  for (auto _ : state) {
    MotionPlannerOptions o;
    o.seed = seed++;
    auto planner = MotionPlanner::create(world, o);
    const auto t0 = std::chrono::steady_clock::now();
    auto path = planner->plan(query);
    const auto t1 = std::chrono::steady_clock::now();
    failures += !path.ok();
    benchmark::DoNotOptimize(path);
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p90_ms"] = ms[std::min(ms.size() - 1, ms.size() * 9 / 10)];
  state.counters["failures"] = static_cast<double>(failures);
}

Trajectory query(const Pose& a, const Pose& b) {
  Trajectory t;
  Waypoint wa, wb;
  wa.pose = a;
  wb.pose = b;
  t.waypoints = {wa, wb};
  return t;
}

void BM_Plan_ClearPath(benchmark::State& state) {
  auto world = tabletop();
  run_planning(state, world, query(at(0.2, -0.2, 0.2), at(0.8, 0.2, 0.3)));
}
BENCHMARK(BM_Plan_ClearPath)->Unit(benchmark::kMillisecond);

void BM_Plan_OneBoxInTheWay(benchmark::State& state) {
  auto world = tabletop();
  (void)world.add_box("box", Aabb{{0.45, -0.15, 0.0}, {0.55, 0.15, 0.35}});
  run_planning(state, world, query(at(0.25, 0.0, 0.15), at(0.75, 0.0, 0.15)));
}
BENCHMARK(BM_Plan_OneBoxInTheWay)->Unit(benchmark::kMillisecond);

void BM_Plan_NarrowGap(benchmark::State& state) {
  // A wall across the whole workspace with a 16 cm x 20 cm window: the 20 cm
  // wide palm has to turn (yaw) to pass through.
  auto world = tabletop();
  (void)world.add_box("wall left", Aabb{{0.45, -0.5, 0.0}, {0.55, -0.08, 0.6}});
  (void)world.add_box("wall right", Aabb{{0.45, 0.08, 0.0}, {0.55, 0.5, 0.6}});
  (void)world.add_box("wall below", Aabb{{0.45, -0.08, 0.0}, {0.55, 0.08, 0.12}});
  (void)world.add_box("wall above", Aabb{{0.45, -0.08, 0.32}, {0.55, 0.08, 0.6}});
  run_planning(state, world, query(at(0.2, 0.0, 0.2), at(0.8, 0.0, 0.2)));
}
BENCHMARK(BM_Plan_NarrowGap)->Unit(benchmark::kMillisecond);

Trajectory timed_1000() {
  Trajectory path;
  for (int i = 0; i < 6; ++i) {
    Waypoint w;
    w.pose = at(0.2 + 0.12 * i, (i % 2) ? 0.25 : -0.25, 0.25);
    path.waypoints.push_back(w);
  }
  TimeParametrisationOptions o;
  o.max_sample_distance = 0.0026;  // ~1000 samples over the ~2.6 m zig-zag
  return std::move(time_parametrise(path, o)).value();
}

void BM_Envelope_1000_Kinematic(benchmark::State& state) {
  const Trajectory t = timed_1000();
  SafetyEnvelopeConfig c;
  c.workspace = kWorkspace;
  c.table_height = 0.0;
  const auto env = std::move(SafetyEnvelope::create(c)).value();
  bool ok = true;
  for (auto _ : state) {
    auto r = env.validate(t);
    ok = ok && r.ok();
    benchmark::DoNotOptimize(r);
  }
  state.counters["waypoints"] = static_cast<double>(t.size());
  state.counters["passed"] = ok;
}
BENCHMARK(BM_Envelope_1000_Kinematic)->Unit(benchmark::kMicrosecond);

void BM_Envelope_1000_WithCollision(benchmark::State& state) {
  const Trajectory t = timed_1000();
  auto world = tabletop();
  (void)world.add_box("box", Aabb{{0.45, -0.1, 0.0}, {0.55, 0.1, 0.15}});
  SafetyEnvelopeConfig c;
  c.workspace = kWorkspace;
  c.table_height = 0.0;
  const auto env = std::move(SafetyEnvelope::create(c, &world)).value();
  bool ok = true;
  for (auto _ : state) {
    auto r = env.validate(t);
    ok = ok && r.ok();
    benchmark::DoNotOptimize(r);
  }
  state.counters["waypoints"] = static_cast<double>(t.size());
  state.counters["passed"] = ok;
}
BENCHMARK(BM_Envelope_1000_WithCollision)->Unit(benchmark::kMicrosecond);

void BM_TimeParametrise_1000(benchmark::State& state) {
  Trajectory path;
  for (int i = 0; i < 6; ++i) {
    Waypoint w;
    w.pose = at(0.2 + 0.12 * i, (i % 2) ? 0.25 : -0.25, 0.25);
    path.waypoints.push_back(w);
  }
  TimeParametrisationOptions o;
  o.max_sample_distance = 0.0026;
  for (auto _ : state) benchmark::DoNotOptimize(time_parametrise(path, o));
}
BENCHMARK(BM_TimeParametrise_1000)->Unit(benchmark::kMicrosecond);

// The arm (issue 35): forward kinematics, the Jacobian, and IK warm (seeded
// from a nearby configuration, as a trajectory's next waypoint is) and cold
// (seeded from the home pose towards a random reachable pose).
std::vector<Eigen::VectorXd> panda_configurations(const RobotModel& m, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Eigen::VectorXd> out;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd q(m.dof());
    for (int i = 0; i < m.dof(); ++i)
      q[i] = std::uniform_real_distribution<double>(m.lower_limits()[i], m.upper_limits()[i])(rng);
    out.push_back(q);
  }
  return out;
}

void BM_Panda_Forward(benchmark::State& state) {
  const RobotModel panda = RobotModel::panda();
  const auto qs = panda_configurations(panda, 256, 1);
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(panda.forward(qs[k++ % qs.size()]));
}
BENCHMARK(BM_Panda_Forward)->Unit(benchmark::kNanosecond);

void BM_Panda_Jacobian(benchmark::State& state) {
  const RobotModel panda = RobotModel::panda();
  const auto qs = panda_configurations(panda, 256, 2);
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(panda.jacobian(qs[k++ % qs.size()]));
}
BENCHMARK(BM_Panda_Jacobian)->Unit(benchmark::kNanosecond);

void BM_Panda_IK_Warm(benchmark::State& state) {
  const RobotModel panda = RobotModel::panda();
  const auto qs = panda_configurations(panda, 256, 3);
  std::mt19937_64 rng(4);
  std::vector<std::pair<Pose, Eigen::VectorXd>> cases;  // a target 1-2 cm and a few degrees from the seed's pose
  for (const auto& q : qs) {
    Eigen::VectorXd near = q;
    for (int i = 0; i < near.size(); ++i) near[i] += std::uniform_real_distribution<double>(-0.03, 0.03)(rng);
    cases.emplace_back(panda.forward(panda.clamp(near)), q);
  }
  std::size_t k = 0, solved = 0, n = 0;
  for (auto _ : state) {
    const auto& [target, seed] = cases[k++ % cases.size()];
    auto r = panda.inverse(target, seed);
    solved += r.ok();
    ++n;
    benchmark::DoNotOptimize(r);
  }
  state.counters["solved"] = static_cast<double>(solved) / static_cast<double>(std::max<std::size_t>(n, 1));
}
BENCHMARK(BM_Panda_IK_Warm)->Unit(benchmark::kMicrosecond);

void BM_Panda_IK_Cold(benchmark::State& state) {
  const RobotModel panda = RobotModel::panda();
  const auto qs = panda_configurations(panda, 256, 5);
  std::size_t k = 0, solved = 0, n = 0;
  for (auto _ : state) {
    auto r = panda.inverse(panda.forward(qs[k++ % qs.size()]), panda.home());
    solved += r.ok();
    ++n;
    benchmark::DoNotOptimize(r);
  }
  state.counters["solved"] = static_cast<double>(solved) / static_cast<double>(std::max<std::size_t>(n, 1));
}
BENCHMARK(BM_Panda_IK_Cold)->Unit(benchmark::kMicrosecond);

// A joint-space plan in a kitchen-like scene (issue 35's "a joint-space plan in
// a LIBERO kitchen scene"): the arm at its home pose reaches over a cabinet
// and around a rack to a tool pose on the far side; table, cabinet, rack,
// a microwave box. Each iteration plans from scratch (seed varies).
void BM_Panda_Plan_Kitchen(benchmark::State& state) {
  const RobotModel panda = RobotModel::panda();
  CollisionWorldOptions o;
  o.workspace = Aabb{{-1.2, -1.2, -0.5}, {1.2, 1.2, 1.5}};
  o.table_height = -0.001;
  auto world = std::move(CollisionWorld::create(o)).value();
  (void)world.add_box("cabinet", Aabb{{0.35, -0.45, 0.0}, {0.6, -0.15, 0.22}});
  (void)world.add_box("rack", Aabb{{0.3, 0.12, 0.0}, {0.5, 0.2, 0.33}});
  (void)world.add_box("microwave", Aabb{{0.55, 0.25, 0.0}, {0.8, 0.55, 0.3}});
  ArmPlannerOptions po;
  po.timeout_seconds = 5.0;
  std::size_t k = 0, solved = 0, n = 0;
  const Eigen::VectorXd start = panda.home();
  Eigen::VectorXd goal = start;
  goal[0] = 1.1;  // the hand low on the robot's left, past the rack
  for (auto _ : state) {
    po.seed = k++;
    auto planner = std::move(ArmPlanner::create(panda, world, po)).value();
    auto path = planner.plan(start, goal);
    solved += path.ok();
    ++n;
    benchmark::DoNotOptimize(path);
  }
  state.counters["solved"] = static_cast<double>(solved) / static_cast<double>(std::max<std::size_t>(n, 1));
}
BENCHMARK(BM_Panda_Plan_Kitchen)->Unit(benchmark::kMillisecond)->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
