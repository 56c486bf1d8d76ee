// OfflinePlanner: instruction grammar, plan lines, programs, repair and transfer.
// (Execution on the MuJoCo world is tested in tests/sim/test_offline_planner.cpp.)

#include <catch2/catch.hpp>
#include <map>
#include <set>
#include <regex>

#include "vireskill/core/instruction.hpp"
#include "vireskill/core/plan_line.hpp"
#include "vireskill/lmp/interpreter.hpp"
#include "vireskill/lmp/voxposer_api.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/testing/fake_environment.hpp"

using namespace vireskill;
using namespace vireskill::planning;

namespace {

const std::vector<std::string> kGoalScene = {"cabinet", "plate", "black bowl", "white cup", "red bottle", "top drawer",
                                             "bottom drawer"};
const std::vector<std::string> kSpatial = {"plate", "black bowl 1", "black bowl 2", "white cup"};

std::unique_ptr<OfflinePlanner> make(OfflinePlannerConfig c = {}) {
  auto p = OfflinePlanner::create(std::move(c));
  REQUIRE(p.ok());
  return std::move(*p);
}

Plan plan_for(OfflinePlanner& p, const std::string& text, const std::vector<std::string>& names, std::uint64_t seed = 1,
              std::vector<RetrievedExample> examples = {}) {
  PlanContext ctx;
  ctx.object_names = names;
  ctx.seed = seed;
  ctx.examples = std::move(examples);
  auto r = p.plan(Task{"t", text, "test", "g", {}}, ctx);
  INFO(text << ": " << (r ? "" : r.error().describe()));
  REQUIRE(r.ok());
  return r->plan;
}

/// Every composer program of the plan, and every low-level query it names,
/// is generated and compiles.
void check_programs(OfflinePlanner& p, const Plan& plan) {
  static const std::regex call("(parse_query_obj|get_affordance_map|get_avoidance_map|get_velocity_map|get_gripper_map|"
                               "get_rotation_map)\\('([^']*)'\\)");
  const std::map<std::string, LmpKind> kinds = {
      {"parse_query_obj", LmpKind::parse_query_obj}, {"get_affordance_map", LmpKind::affordance},
      {"get_avoidance_map", LmpKind::avoidance},     {"get_velocity_map", LmpKind::velocity},
      {"get_gripper_map", LmpKind::gripper},         {"get_rotation_map", LmpKind::rotation}};
  std::vector<std::pair<LmpKind, std::string>> todo;
  for (const auto& s : plan.steps) todo.emplace_back(LmpKind::composer, s.instruction);
  std::set<std::pair<LmpKind, std::string>> seen;
  while (!todo.empty()) {
    auto [kind, query] = todo.back();
    todo.pop_back();
    if (!seen.insert({kind, query}).second) continue;
    auto code = p.generate_lmp(kind, query, LmpContext{});
    INFO(to_string(kind) << " '" << query << "'");
    REQUIRE(code.ok());
    auto compiled = lmp::compile(code->code);
    INFO(code->code << (compiled ? "" : compiled.error().describe()));
    REQUIRE(compiled.ok());
    for (std::sregex_iterator it(code->code.begin(), code->code.end(), call), end; it != end; ++it)
      todo.emplace_back(kinds.at((*it)[1]), (*it)[2]);
  }
}

std::vector<std::string> lines(const Plan& p) {
  std::vector<std::string> out;
  for (const auto& s : p.steps) out.push_back(s.instruction);
  return out;
}

/// An execution failure of `cause` at plan step `step` (in chunk `chunk`).
Diagnosis execution_failure(FailureCause cause, int step, int chunk) {
  Diagnosis d;
  d.kind = DiagnosisKind::execution_failure;
  d.cause = cause;
  d.step_index = step;
  d.chunk_index = chunk;
  return d;
}

}  // namespace

TEST_CASE("OfflinePlanner: every built-in instruction gets a plan whose programs compile", "[planning][offline]") {
  auto p = make();
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"pick up the red block and place it in the basket", {"basket", "red block", "green can"}},
      {"pick up the yellow bottle and place it in the basket", {"basket", "yellow bottle"}},
      {"pick up the black bowl to the left of the plate and place it on the plate", kSpatial},
      {"pick up the black bowl in front of the plate and place it on the plate", kSpatial},
      {"pick up the black bowl next to the white cup and place it on the plate", kSpatial},
      {"open the top drawer of the cabinet", kGoalScene},
      {"put the bowl on the plate", kGoalScene},
      {"push the plate to the front of the table", kGoalScene},
      {"put the cup in the bowl", kGoalScene},
      {"put the bottle on top of the cabinet", kGoalScene},
      {"put both the red cup and the blue cup on the tray", {"tray", "red cup", "blue cup", "green cup"}},
      {"open the top drawer and put the bowl inside", kGoalScene},
      {"take the lid off the saucepan", {"saucepan", "lid"}},
      {"close the drawer", kGoalScene},
      {"push the red button", {"red button", "green block"}},
      {"put the rubbish in the bin", {"bin", "rubbish", "orange can"}},
      {"turn off the lamp", {"lamp", "lamp switch"}},
      // composed from the same verbs and relations
      {"stack the red block on the blue block", {"red block", "blue block"}},
      {"Pick up the green can, then put it in the basket.", {"basket", "green can"}},
      {"push the plate forward", kGoalScene},
      {"press the red button and then turn on the lamp", {"red button", "lamp", "lamp switch"}},
  };
  for (const auto& [text, names] : cases) {
    const Plan plan = plan_for(*p, text, names);
    CHECK(plan.steps.size() >= 2);
    check_programs(*p, plan);
  }
}

TEST_CASE("OfflinePlanner: plan lines are VoxPoser's form and parse with the core vocabulary", "[planning][offline]") {
  auto p = make();
  const Plan plan = plan_for(*p, "put both the red cup and the blue cup on the tray", {"tray", "red cup", "blue cup"});
  int grasps = 0, releases = 0;
  for (const auto& s : plan.steps) {
    const PlanLine l = parse_plan_line(s.instruction);
    CHECK(l.kind != PlanLine::Kind::other);
    grasps += l.kind == PlanLine::Kind::grasp;
    releases += l.kind == PlanLine::Kind::release;
    if (l.kind == PlanLine::Kind::move && !l.object.empty()) {
      CHECK(l.target == "tray");
      CHECK(l.relation == PlanLine::Relation::on);
    }
  }
  CHECK(grasps == 2);
  CHECK(releases == 2);
  // The spatial reference stays a reference for the program to resolve from detections.
  const Plan spatial = plan_for(*p, "pick up the black bowl to the left of the plate and place it on the plate", kSpatial);
  CHECK(spatial.steps[1].instruction.find("black bowl to the left of the plate") != std::string::npos);
  auto program = p->generate_lmp(LmpKind::parse_query_obj, "black bowl to the left of the plate", {});
  REQUIRE(program.ok());
  CHECK(program->code.find("for name in objects") != std::string::npos);
}

TEST_CASE("OfflinePlanner: unknown or ambiguous instructions are unsupported_instruction naming the phrase", "[planning][offline]") {
  auto p = make();
  PlanContext ctx;
  ctx.object_names = kSpatial;
  auto a = p->plan(Task{"t", "juggle the plate", "s", "g", {}}, ctx);
  REQUIRE_FALSE(a.ok());
  CHECK(a.error().code == ErrorCode::unsupported_instruction);
  CHECK(a.error().message.find("juggle the plate") != std::string::npos);
  auto b = p->plan(Task{"t", "pick up the black bowl and place it on the plate", "s", "g", {}}, ctx);
  REQUIRE_FALSE(b.ok());
  CHECK(b.error().code == ErrorCode::unsupported_instruction);
  CHECK(b.error().message.find("black bowl 1") != std::string::npos);
  auto c = p->plan(Task{"t", "put the teapot on the plate", "s", "g", {}}, ctx);
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().message.find("teapot") != std::string::npos);
  auto d = p->generate_lmp(LmpKind::affordance, "somewhere nice", {});
  REQUIRE_FALSE(d.ok());
  CHECK(d.error().code == ErrorCode::unsupported_instruction);
  auto e = p->generate_lmp(LmpKind::composer, "dance the tango", {});
  REQUIRE_FALSE(e.ok());
  CHECK(e.error().message.find("dance the tango") != std::string::npos);
  CHECK_FALSE(OfflinePlanner::create(OfflinePlannerConfig{.priors = {.grasp_height_percent = {80, 20}}}).ok());
}

TEST_CASE("OfflinePlanner: the seed samples the physical choices, reproducibly", "[planning][offline]") {
  auto p = make();
  const std::vector<std::string> names{"basket", "red block"};
  const std::string text = "pick up the red block and place it in the basket";
  CHECK(plan_for(*p, text, names, 7) == plan_for(*p, text, names, 7));
  std::set<std::vector<std::string>> distinct;
  for (std::uint64_t s = 0; s < 10; ++s) distinct.insert(lines(plan_for(*p, text, names, s)));
  CHECK(distinct.size() >= 8);
}

TEST_CASE("OfflinePlanner: a repair changes only the choices the diagnosis points at", "[planning][offline]") {
  auto p = make();
  const std::vector<std::string> names{"tray", "red cup", "blue cup"};
  const Task task{"t", "put both the red cup and the blue cup on the tray", "s", "g", {}};
  PlanContext ctx;
  ctx.object_names = names;
  ctx.seed = 3;
  auto first = p->plan(task, ctx);
  REQUIRE(first.ok());
  const auto before = lines(first->plan);
  // The blue cup (second chunk) slipped during its lift (step index 8).
  REQUIRE(before[8].rfind("move up by", 0) == 0);
  Diagnosis d = execution_failure(FailureCause::slipped, 8, 1);
  ctx.attempt = 1;
  auto repaired = p->replan(task, first->plan, d, ctx);
  REQUIRE(repaired.ok());
  const auto after = lines(repaired->plan);
  REQUIRE(after.size() == before.size());
  for (std::size_t i = 0; i < 6; ++i) CHECK(after[i] == before[i]);  // the red cup's chunk is untouched
  auto percent = [](const std::string& l) { return std::stoi(l.substr(l.find(" at ") + 4)); };
  auto speed = [](const std::string& l) {  // "... at 60% speed"; none = full speed
    std::smatch m;
    return std::regex_search(l, m, std::regex("at (\\d+)% speed")) ? std::stoi(m[1]) : 100;
  };
  // A slip is first met by carrying slower (the grasp stays); once the carry
  // is at its slowest, by grasping lower.
  CHECK(speed(after[9]) < speed(before[9]));
  CHECK(after[7] == before[7]);
  Plan current = repaired->plan;
  bool lowered = false;
  for (int round = 2; round < 8 && !lowered; ++round) {
    ctx.attempt = round;
    auto next = p->replan(task, current, d, ctx);
    REQUIRE(next.ok());
    const auto l = lines(next->plan);
    lowered = percent(l[7]) < percent(before[7]);
    if (lowered) CHECK(speed(l[9]) == 40);  // only at the slowest carry of the priors
    current = next->plan;
  }
  CHECK(lowered);
  ctx.attempt = 1;

  // A placement off target: the offset shrinks and the release gets lower; the grasp stays.
  d.cause = FailureCause::placed_off_target;
  d.step_index = 10;
  auto placed = p->replan(task, first->plan, d, ctx);
  REQUIRE(placed.ok());
  const auto pl = lines(placed->plan);
  CHECK(pl[7] == before[7]);
  CHECK(pl[9] != before[9]);
  const PlanLine was = parse_plan_line(before[9]), now = parse_plan_line(pl[9]);
  CHECK(now.offset_cm <= was.offset_cm);

  // An unreachable grasp point (fingertips in the table) is raised.
  d.cause = FailureCause::unreachable;
  d.step_index = 7;
  auto raised = p->replan(task, first->plan, d, ctx);
  REQUIRE(raised.ok());
  CHECK(percent(lines(raised->plan)[7]) > percent(before[7]));
}

TEST_CASE("OfflinePlanner: a refused placement moves the placement, never the bowl's grasp", "[planning][offline]") {
  auto p = make();
  const Task task{"t", "put the black bowl on the plate", "s", "g", {}};
  int side_changes = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    INFO("seed " << seed);
    PlanContext ctx;
    ctx.object_names = kGoalScene;
    ctx.seed = seed;
    auto first = p->plan(task, ctx);
    REQUIRE(first.ok());
    const auto before = lines(first->plan);
    std::size_t grasp = 0, carry = 0;
    for (std::size_t i = 0; i < before.size(); ++i) {
      if (before[i].rfind("grasp the black bowl", 0) == 0) grasp = i;
      if (before[i].rfind("move the black bowl", 0) == 0) carry = i;
    }
    // A first plan leaves the wall to the grasp's program (perception picks it).
    REQUIRE(before[grasp].find(" rim") == std::string::npos);
    REQUIRE(carry > grasp);
    Diagnosis d;
    d.kind = DiagnosisKind::execution_failure;
    d.cause = FailureCause::unreachable;
    d.step_index = static_cast<int>(carry);
    ctx.attempt = 1;
    auto repaired = p->replan(task, first->plan, d, ctx);
    REQUIRE(repaired.ok());
    const auto after = lines(repaired->plan);
    CHECK(after[grasp] == before[grasp]);
    CHECK(after[carry] != before[carry]);
    auto side = [](const std::string& l) {  // "..., 2cm to the left of its center"
      std::smatch m;
      return std::regex_search(l, m, std::regex("to the (left|right|front|back) of")) ? std::string(m[1]) : std::string();
    };
    side_changes += side(after[carry]) != side(before[carry]);
  }
  CHECK(side_changes > 0);  // the placement's side did move in some seeds: the grasp stayed as it was anyway
}

TEST_CASE("OfflinePlanner: with transfer, a sibling task's successful numbers seed the plan", "[planning][offline]") {
  auto p = make();
  const std::vector<std::string> names{"basket", "blue can"};
  // A sibling task solved with a 33% grasp of a can, carried at 45% speed into a basket.
  Skill sibling;
  sibling.task_id = "sibling";
  sibling.task_description = "pick up the green can and place it in the basket";
  sibling.plan.steps = {{"move to 9cm on top of the green can"},
                        {"grasp the green can at 33% of its height"},
                        {"move up by 11cm at 65% speed"},
                        {"move the green can into the basket, 2cm above its rim at 45% speed"},
                        {"open gripper"},
                        {"back to default pose"}};
  const std::vector<RetrievedExample> ex{{sibling, 0.9, RetrievalRule::task_similarity}};
  const std::string text = "pick up the blue can and place it in the basket";
  const Plan with = plan_for(*p, text, names, 5, ex);
  CHECK(with.steps[1].instruction == "grasp the blue can at 33% of its height");
  CHECK(with.steps[3].instruction == "move the blue can into the basket, 2cm above its rim at 45% speed");
  OfflinePlannerConfig off;
  off.transfer = false;
  auto q = make(off);
  const Plan without = plan_for(*q, text, names, 5, ex);
  CHECK(without == plan_for(*q, text, names, 5));
  CHECK(without.steps[1].instruction != with.steps[1].instruction);
}

TEST_CASE("OfflinePlanner: a replan adopts a sibling's successful numbers, also for a referenced object",
          "[planning][offline]") {
  auto p = make();
  // "the black bowl to the left of the plate" is a bowl: a sibling's bowl numbers apply to it.
  const std::vector<std::string> names{"black bowl 1", "black bowl 2", "plate"};
  const Task task{"spatial", "put the black bowl to the left of the plate on the plate", "test", "spatial", {}};
  Skill sibling;
  sibling.task_id = "goal/bowl_on_plate";
  sibling.task_description = "put the black bowl on the plate";
  sibling.plan.steps = {{"move to 12cm on top of the black bowl"},
                        {"grasp the black bowl at 66% of its height by its right rim"},
                        {"move up by 18cm"},
                        {"move the black bowl onto the plate, 4cm above its top, 4cm to the right of its center at 97% speed"},
                        {"open gripper"},
                        {"back to default pose"}};
  PlanContext ctx;
  ctx.object_names = names;
  ctx.seed = 3;
  auto first = p->plan(task, ctx);
  REQUIRE(first.ok());
  Diagnosis d;
  d.cause = FailureCause::grasp_missed;
  d.step_index = 1;
  d.chunk_index = 0;
  ctx.attempt = 1;
  auto alone = p->replan(task, first->plan, d, ctx);
  ctx.examples = {{sibling, 0.8, RetrievalRule::task_similarity}};
  auto helped = p->replan(task, first->plan, d, ctx);
  REQUIRE(alone.ok());
  REQUIRE(helped.ok());
  // The sibling's successful grasp, its rim included (a named rim is kept).
  CHECK(helped->plan.steps[1].instruction == "grasp the black bowl to the left of the plate at 66% of its height by its right rim");
  CHECK(helped->plan.steps[3].instruction.find("4cm above its top") != std::string::npos);
  CHECK(alone->plan != helped->plan);
}

namespace {

class RecordingBackend final : public lmp::MotionBackend {
 public:
  std::vector<lmp::ExecuteRequest> executes;
  Result<void> execute(const lmp::ExecuteRequest& r, const CallControl&) override {
    executes.push_back(r);
    return ok();
  }
  Result<void> reset_to_default_pose(const CallControl&) override { return ok(); }
};

/// The voxel an affordance map marks (the single 1).
VoxelIndex marked(const ScalarMap& m) {
  const GridShape s = m.shape();
  for (int x = 0; x < s.nx; ++x)
    for (int y = 0; y < s.ny; ++y)
      for (int z = 0; z < s.nz; ++z)
        if (m(x, y, z) == 1.0) return {x, y, z};
  FAIL("no voxel is marked");
  return {};
}

/// A fake world in which the VoxPoser API runs the programs the offline
/// planner writes (grasps, drawers), with a recording motion backend.
struct ProgramWorld {
  vireskill::testing::FakeEnvironment env;
  std::unique_ptr<OfflinePlanner> planner = make();
  Skill skill;
  lmp::LmpProvider provider{skill, planner.get()};
  lmp::ProgramCache cache;
  RecordingBackend backend;
  std::unique_ptr<lmp::VoxPoserApi> api;
  explicit ProgramWorld(vireskill::testing::FakeSceneConfig scene, const GripperModel& hand = {}) : env(std::move(scene)) {
    REQUIRE(env.reset(Task{"t", "programs"}, 0));
    lmp::VoxPoserApiConfig cfg;
    cfg.table_height = 0.0;
    cfg.gripper = hand;
    auto a = lmp::VoxPoserApi::create(env, provider, cache, &backend, cfg);
    REQUIRE(a);
    api = std::move(a).value();
  }
  /// Runs a grasp line (its descent, then its close): the axis the jaws
  /// close along during the descent (the rotation's y), and its target voxel.
  std::pair<Eigen::Vector3d, VoxelIndex> grasp(const std::string& line) {
    backend.executes.clear();
    auto r = api->run_composer(line);
    INFO(line << (r ? "" : ": " + r.error().describe()));
    REQUIRE(r);
    REQUIRE(backend.executes.size() == 2);
    const auto& e = backend.executes.front();
    REQUIRE(e.rotation);
    const Quaternion4 q = (*e.rotation)(0, 0, 0);
    return {Eigen::Quaterniond(q[0], q[1], q[2], q[3]) * Eigen::Vector3d::UnitY(), marked(*e.affordance)};
  }
  VoxelIndex grasp_point(const std::string& line) { return grasp(line).second; }
  /// The voxel the affordance program for `query` marks.
  VoxelIndex affordance_point(const std::string& query) {
    auto code = planner->generate_lmp(LmpKind::affordance, query, LmpContext{});
    REQUIRE(code);
    auto r = api->run_low_level(code->code);
    INFO(query << (r ? "" : ": " + r.error().describe()));
    REQUIRE(r);
    const ScalarMap* m = lmp::as_scalar_map(r->result);
    REQUIRE(m != nullptr);
    return marked(*m);
  }
};

/// A Panda-like hand: 8 cm jaws, fingertips 2 cm below the TCP, a palm 20 cm
/// across the jaws and 6 cm along them.
GripperModel panda_like_hand() {
  GripperModel hand;
  hand.max_opening = 0.08;
  hand.tip_depth = 0.02;
  hand.finger_length = 0.067;
  hand.palm_half_extents = Eigen::Vector3d(0.03, 0.10, 0.028);
  return hand;
}

}  // namespace

TEST_CASE("OfflinePlanner: grasps are chosen from the perceived object and the hand", "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels: v = round((p - min) / extent * 99).
  scene.objects = {FakeObject{"tall bar", Aabb{{0.08, -0.25, 0.0}, {0.12, -0.15, 0.15}}, true},  // 4 x 10 x 15 cm along y
                   FakeObject{"flat box", Aabb{{-0.2, 0.1, 0.0}, {-0.1, 0.14, 0.015}}, true},    // 1.5 cm high
                   FakeObject{"wide pot", Aabb{{0.1, 0.1, 0.0}, {0.22, 0.22, 0.08}}, true},   // wider than the jaws
                   FakeObject{"tall can", Aabb{{0.13, 0.03, 0.0}, {0.19, 0.08, 0.1}}, true}}; // 2 cm beside its left wall
  GripperModel hand;  // a Panda-like hand
  hand.max_opening = 0.08;
  hand.tip_depth = 0.02;
  hand.finger_length = 0.067;
  ProgramWorld world(scene, hand);
  auto& env = world.env;
  auto& backend = world.backend;
  auto grasp = [&](const std::string& line) -> const lmp::ExecuteRequest& {
    backend.executes.clear();
    auto r = world.api->run_composer(line);
    INFO(line << (r ? "" : ": " + r.error().describe()));
    REQUIRE(r);
    REQUIRE(backend.executes.size() == 2);  // the descent, then the close
    return backend.executes.front();
  };
  auto jaw_axis = [](const lmp::ExecuteRequest& e) {
    REQUIRE(e.rotation);
    const Quaternion4 q = (*e.rotation)(0, 0, 0);
    return Eigen::Vector3d(Eigen::Quaterniond(q[0], q[1], q[2], q[3]) * Eigen::Vector3d::UnitY());
  };

  // The tall bar: jaws across its narrow side (along x), the palm above its top.
  const auto& tall = grasp("grasp the tall bar at 20% of its height");
  CHECK(std::abs(jaw_axis(tall).x()) == Approx(1.0).margin(1e-6));
  const VoxelIndex t = marked(*tall.affordance);
  CHECK(t.x() == 59);  // the bar's middle
  CHECK(t.y() == 30);
  // 20% of 15 cm would put the palm (4.7 cm above the TCP) into its top: top - 3.7 cm instead.
  CHECK(t.z() == 25 - 6);  // top voxel 25, 3.7 cm = 6 voxels of 0.6 cm

  // The flat box: jaws across it (along y), the fingertips (2 cm below the TCP) clear of the table.
  const auto& flat = grasp("grasp the flat box at 50% of its height");
  CHECK(std::abs(jaw_axis(flat).y()) == Approx(1.0).margin(1e-6));
  CHECK(marked(*flat.affordance).z() == 0 + 5);  // at least 2.8 cm above its bottom (4.6 voxels, up), not 0.75 cm

  // The pot is wider than the jaws: by its left or right wall, jaws along y
  // across it. The left one is nearer the hand (at y = 0), but the can 2 cm
  // beside it leaves no room for the outer finger and the palm: the right one.
  const auto& pot = grasp("grasp the wide pot at 50% of its height");
  CHECK(std::abs(jaw_axis(pot).y()) == Approx(1.0).margin(1e-6));
  const VoxelIndex w = marked(*pot.affordance);
  CHECK(w.y() == 70);  // y1 = 0.22 -> voxel 71, half a centimetre inside
  CHECK(w.x() == 65);  // in line with its middle
  env.set_hidden({"tall can"});  // unseen, it is not in the way: the nearer, left wall
  CHECK(marked(*grasp("grasp the wide pot at 50% of its height").affordance).y() == 60);
  env.set_hidden({});
  // A rim the plan names is taken as named.
  const auto& right = grasp("grasp the wide pot at 50% of its height by its right rim");
  CHECK(marked(*right.affordance).y() == 70);  // y1 = 0.22 -> voxel 71, half a centimetre (voxel) inside: 70.5, to even
}

TEST_CASE("OfflinePlanner: a wall grasp keeps the heading the approach turned the wrist to", "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // A pot wider than the jaws, alone: the left or right wall (jaws along y)
  // for a hand heading 0; for a hand already turned to jaws along x (as an
  // approach that chose the back or front wall leaves it), the back or front.
  auto jaws_for = [](double hand_yaw) {
    vireskill::testing::FakeSceneConfig scene;
    scene.objects = {FakeObject{"wide pot", Aabb{{0.1, 0.1, 0.0}, {0.22, 0.22, 0.08}}, true}};
    scene.default_pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(hand_yaw, Eigen::Vector3d::UnitZ()));
    GripperModel hand;
    hand.max_opening = 0.08;
    ProgramWorld world(scene, hand);
    return world.grasp("grasp the wide pot at 50% of its height").first;
  };
  CHECK(std::abs(jaws_for(0.0).y()) == Approx(1.0).margin(1e-6));
  CHECK(std::abs(jaws_for(1.5707963).x()) == Approx(1.0).margin(1e-6));
}

TEST_CASE("OfflinePlanner: a grasp slides along a box to clear taller neighbours and keeps the fingertips over its support",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels: v = round((p - min) / extent * 99).
  scene.objects = {
      FakeObject{"flat box", Aabb{{-0.04, -0.02, 0.0}, {0.04, 0.02, 0.018}}, true},      // 8 x 4 cm: jaws along y
      FakeObject{"tall can", Aabb{{0.035, -0.12, 0.0}, {0.095, -0.06, 0.10}}, true},     // under the palm's +x side
      FakeObject{"small box", Aabb{{0.2, 0.2, 0.03}, {0.24, 0.24, 0.07}}, true},         // sunk a centimetre into
      FakeObject{"stand", Aabb{{0.18, 0.18, 0.0}, {0.26, 0.26, 0.04}}, false}};           // the stand it rests on
  ProgramWorld world(scene, panda_like_hand());
  auto& env = world.env;
  auto grasp_point = [&](const std::string& line) { return world.grasp_point(line); };
  // The palm over the box's middle would come down on the can (10 cm tall,
  // above the palm's underside): the grasp slides towards -x along the box.
  const VoxelIndex beside = grasp_point("grasp the flat box at 50% of its height");
  env.set_hidden({"tall can"});
  const VoxelIndex alone = grasp_point("grasp the flat box at 50% of its height");
  env.set_hidden({});
  CHECK(std::abs(alone.x() - 49.5) == 0.5);  // the middle (voxels 46..53)
  CHECK(beside.x() < alone.x());
  CHECK(beside.x() >= alone.x() - 3);  // the fingers stay on the box: at most its half length less 1 cm
  CHECK(beside.y() == alone.y());
  // The small box sits a centimetre into its stand's box: the fingertips
  // (2 cm below the TCP) stay 0.8 cm above the stand's top, not its bottom.
  const VoxelIndex on_stand = grasp_point("grasp the small box at 50% of its height");
  CHECK(on_stand.z() == 7 + 5);  // stand top voxel 7 (6.6), 2.8 cm = 5 voxels up
  env.set_hidden({"stand"});
  CHECK(grasp_point("grasp the small box at 50% of its height").z() == 5 + 5);  // from its own bottom (voxel 5)
}

TEST_CASE("OfflinePlanner: a thing with a knob is turned on and off by turning the knob", "[planning][offline]") {
  auto p = make();
  auto has = [](const Plan& plan, const std::string& line) {
    return std::any_of(plan.steps.begin(), plan.steps.end(), [&](const auto& s) { return s.instruction == line; });
  };
  const std::vector<std::string> stove{"moka pot", "flat stove", "stove knob"};
  CHECK(has(plan_for(*p, "turn on the stove", stove), "turn the stove knob counterclockwise by 90 degrees"));
  CHECK(has(plan_for(*p, "turn off the stove", stove), "turn the stove knob clockwise by 90 degrees"));
  // A knob of something else is not this thing's; without one, a switch is pressed.
  const Plan lamp = plan_for(*p, "turn off the lamp", {"lamp", "radio knob"});
  for (const auto& s : lamp.steps) CHECK(s.instruction.find("knob") == std::string::npos);
  CHECK(std::any_of(lamp.steps.begin(), lamp.steps.end(),
                    [](const auto& s) { return s.instruction.starts_with("press the "); }));

  // The turn's program: down to the knob's top with the jaws across it, close, turn the wrist in place, open.
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  scene.objects = {FakeObject{"flat stove", Aabb{{0.0, 0.0, 0.0}, {0.3, 0.3, 0.02}}, false},
                   FakeObject{"stove knob", Aabb{{0.1, 0.1, 0.02}, {0.12, 0.16, 0.07}}, false}};  // 2 cm across x
  ProgramWorld world(scene);
  auto r = world.api->run_composer("turn the stove knob counterclockwise by 90 degrees");
  INFO((r ? "" : r.error().describe()));
  REQUIRE(r);
  const auto& ex = world.backend.executes;
  REQUIRE(ex.size() == 4);
  REQUIRE(ex[0].affordance);
  REQUIRE(ex[0].rotation);
  const Quaternion4 q0 = (*ex[0].rotation)(0, 0, 0);
  const Eigen::Vector3d jaws = Eigen::Quaterniond(q0[0], q0[1], q0[2], q0[3]) * Eigen::Vector3d::UnitY();
  CHECK(std::abs(jaws.x()) == Approx(1.0).margin(1e-6));  // across the knob's narrow side
  CHECK(marked(*ex[0].affordance).z() == 12);              // its top: 0.07 m -> voxel 11.55, to even
  REQUIRE(ex[1].gripper);
  CHECK((*ex[1].gripper)(0, 0, 0) == 0.0);
  CHECK_FALSE(ex[2].affordance);  // in place
  REQUIRE(ex[2].rotation);
  const Quaternion4 q2 = (*ex[2].rotation)(0, 0, 0);
  const Eigen::Vector3d turned = Eigen::Quaterniond(q2[0], q2[1], q2[2], q2[3]) * Eigen::Vector3d::UnitY();
  CHECK(turned.x() == Approx(-1.0).margin(1e-6));  // the fake hand (yaw 0) turned 90 degrees counterclockwise
  REQUIRE(ex[3].gripper);
  CHECK((*ex[3].gripper)(0, 0, 0) == 1.0);
}

TEST_CASE("OfflinePlanner: drawers slide out the way their fronts face", "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // Two drawers whose fronts face -y (as in some of LIBERO's kitchens), the
  // lower one pulled out (its inside seen: its normal points up and +x).
  vireskill::testing::FakeSceneConfig scene;
  scene.objects = {FakeObject{"top drawer", Aabb{{-0.1, 0.2, 0.1}, {0.1, 0.23, 0.16}}, false, {0.1, -0.9, 0.3}},
                   FakeObject{"bottom drawer", Aabb{{-0.1, 0.05, 0.02}, {0.1, 0.23, 0.08}}, false, {0.4, 0.0, 0.9}},
                   FakeObject{"white cabinet", Aabb{{-0.12, 0.2, 0.0}, {0.12, 0.45, 0.2}}, false}};
  ProgramWorld world(scene);
  auto point = [&](const std::string& query) { return world.affordance_point(query); };
  // Voxels: v = round((p + 0.5) * 99); y per voxel 1.01 cm. The top drawer's
  // front is its y0 = 0.2 (voxel 69): no handle is seen on it, so the front
  // is pinched there, 6 mm behind it (in +y: voxel 69.6).
  const VoxelIndex front = point("the handle of the top drawer");
  CHECK(front.y() == 70);
  CHECK(front.x() == 50);  // the middle of its width (voxels 40..59)
  // Pulled out: towards -y.
  CHECK(point("a point 10cm in front of the handle of the top drawer").y() == 60);
  // The drawer that sticks out furthest the way out is the open one.
  auto open = world.api->run_program("ret_val = parse_query_obj('open drawer').name");
  REQUIRE(open);
  CHECK(open->result == lmp::Value("bottom drawer"));
}

namespace {
/// A drawer front facing -y (face at y = 0.2), 20 cm wide, `z0`..`z0` + 6 cm,
/// seen densely at its face, with an 8 cm bar 1 cm high at mid-height from
/// `bar_front` to `bar_back` (in y; a lattice of thin slices, as a camera
/// sees a bar's depth).
vireskill::testing::FakeObject drawer_with_bar(const std::string& name, double z0, double bar_front, double bar_back) {
  vireskill::testing::FakeObject d{name, Aabb{{-0.1, 0.2, z0}, {0.1, 0.23, z0 + 0.06}}, false, {0.1, -0.9, 0.3}, {}};
  for (int k = 0; k < 3; ++k) d.parts.push_back(Aabb{{-0.1, 0.2, z0}, {0.1, 0.2005, z0 + 0.06}});
  for (double y = bar_front; y < bar_back - 1e-9; y += 0.0025)
    d.parts.push_back(Aabb{{-0.04, y, z0 + 0.025}, {0.04, y + 0.0025, z0 + 0.035}});
  return d;
}
}  // namespace

TEST_CASE("OfflinePlanner: a handle with room behind its bar is hooked from above, one without is pinched level",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // The top drawer's bar stands on 3 cm posts (a finger fits behind it, as
  // on the built-in cabinet); the middle drawer's on 1.5 cm necks (LIBERO's).
  scene.objects = {drawer_with_bar("top drawer", 0.1, 0.16, 0.17), drawer_with_bar("middle drawer", 0.03, 0.17, 0.185)};
  ProgramWorld world(scene, panda_like_hand());
  auto approach = [&](const std::string& drawer) {
    world.backend.executes.clear();
    const std::string line = "move to 10cm from the handle of the " + drawer;
    auto r = world.api->run_composer(line);
    INFO(line << (r ? "" : ": " + r.error().describe()));
    REQUIRE(r);
    REQUIRE(world.backend.executes.size() == 1);
    const auto& e = world.backend.executes.front();
    REQUIRE(e.affordance);
    REQUIRE(e.rotation);
    REQUIRE(e.gripper);
    const Quaternion4 q = (*e.rotation)(0, 0, 0);
    const Eigen::Quaterniond r3(q[0], q[1], q[2], q[3]);
    return std::tuple{marked(*e.affordance), r3, (*e.gripper)(0, 0, 0)};
  };
  auto point = [&](const std::string& query) { return world.affordance_point(query); };
  // Voxels: xy round((p + 0.5) * 99), 1.01 cm; z round(p * 99 / 0.6), 0.61 cm.
  // Hooked: the closed fingers, pointing down, a third of the way out from
  // the face (y 0.2, voxel 69.3) to the bar's back (0.17, voxel 66.3).
  const VoxelIndex hook = point("the handle of the top drawer");
  CHECK(hook.x() == 50);
  CHECK(hook.y() >= 67);
  CHECK(hook.y() <= 69);
  CHECK(hook.z() >= 21);  // the bar's height: 0.125..0.135
  CHECK(hook.z() <= 22);
  const auto [above, down, closed] = approach("top drawer");
  CHECK(above.y() == hook.y());
  CHECK(above.z() >= hook.z() + 16);  // 10 cm above
  CHECK((down * Eigen::Vector3d::UnitZ()).z() == Approx(1.0).margin(1e-6));  // pointing down
  CHECK(closed == 0.0);

  // Pinched: the TCP at the bar's front (0.17, voxel 66.3: the fingertips, 2 cm
  // below it, stay a centimetre short of the face), the hand level.
  const VoxelIndex pinch = point("the handle of the middle drawer");
  CHECK(pinch.y() == 66);
  CHECK(pinch.z() >= 9);  // 0.055..0.065
  CHECK(pinch.z() <= 11);
  const auto [front, level, open] = approach("middle drawer");
  CHECK(front.y() == 56);  // 10 cm out along -y
  CHECK(front.z() == pinch.z());
  CHECK((level * Eigen::Vector3d::UnitZ()).y() == Approx(-1.0).margin(1e-6));  // the palm out, fingers pointing in
  CHECK(std::abs((level * Eigen::Vector3d::UnitY()).z()) == Approx(1.0).margin(1e-6));  // jaws closing up and down
  CHECK(open >= 0.5);  // 3 cm wider than the bar is high
  CHECK(open < 1.0);

  // Letting go: a hand pointing down (hooked) stays closed, and backs off upwards.
  world.backend.executes.clear();
  REQUIRE(world.api->run_composer("release the handle of the top drawer"));
  REQUIRE(world.backend.executes.size() == 1);
  REQUIRE(world.backend.executes.front().gripper);
  CHECK((*world.backend.executes.front().gripper)(0, 0, 0) == 0.0);
  const VoxelIndex ee = point("a point 0cm back from the gripper");
  const VoxelIndex back = point("a point 10cm back from the gripper");
  CHECK(back.x() == ee.x());
  CHECK(back.z() >= ee.z() + 16);
}

TEST_CASE("OfflinePlanner: into an open drawer, between the carcass's face and the inside of the drawer's front",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // Fronts facing -y, with flat handles (1.5 cm deep). The top drawer is
  // shut: its face at y 0.2, its bar's front at 0.185. The bottom one is
  // pulled out 15 cm: its face at 0.05, its bar's front at 0.035, its inside
  // reaching back to 0.23.
  FakeObject open{"bottom drawer", Aabb{{-0.1, 0.05, 0.02}, {0.1, 0.23, 0.08}}, false, {0.1, -0.9, 0.3}, {}};
  for (int k = 0; k < 3; ++k) open.parts.push_back(Aabb{{-0.1, 0.05, 0.02}, {0.1, 0.0505, 0.08}});
  for (double y = 0.035; y < 0.04 - 1e-9; y += 0.0025) open.parts.push_back(Aabb{{-0.04, y, 0.045}, {0.04, y + 0.0025, 0.055}});
  // The bowl, held, under the hand (at 0, 0, 0.4).
  scene.objects = {drawer_with_bar("top drawer", 0.1, 0.185, 0.19), open,
                   FakeObject{"bowl", Aabb{{-0.05, -0.05, 0.3}, {0.05, 0.05, 0.35}}, true}};
  ProgramWorld world(scene, panda_like_hand());
  world.backend.executes.clear();
  const std::string line = "move the bowl into the bottom drawer, 2cm above its rim";
  auto r = world.api->run_composer(line);
  INFO(line << (r ? "" : ": " + r.error().describe()));
  REQUIRE(r);
  REQUIRE(!world.backend.executes.empty());
  const VoxelIndex at = marked(*world.backend.executes.front().affordance);
  // The part out of the cabinet spans y 0.07 (0.05 + a 2 cm panel) to 0.2:
  // its middle 0.135, voxel 62.9; half a voxel more for the hand's offset
  // from the bowl's middle (voxel 50 over a box 45..54). Fixed handle depths
  // of 4 cm and 6.6 cm, one world's, put it at 66.
  CHECK(at.x() == 50);
  CHECK(at.y() >= 63);
  CHECK(at.y() <= 64);
}

TEST_CASE("OfflinePlanner: a placement off the target's centre keeps the held object over the target",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels (1.01 cm each).
  scene.objects = {FakeObject{"plate", Aabb{{0.0, 0.0, 0.0}, {0.12, 0.12, 0.02}}, true},
                   FakeObject{"bowl", Aabb{{-0.3, -0.3, 0.0}, {-0.18, -0.18, 0.05}}, true},  // as wide as the plate
                   FakeObject{"can", Aabb{{-0.3, 0.2, 0.0}, {-0.26, 0.24, 0.1}}, true}};     // 4 cm across
  ProgramWorld world(scene);
  auto place_point = [&](const std::string& line) {
    world.backend.executes.clear();
    auto r = world.api->run_composer(line);
    INFO(line << (r ? "" : ": " + r.error().describe()));
    REQUIRE(r);
    REQUIRE(!world.backend.executes.empty());
    return marked(*world.backend.executes.front().affordance);
  };
  // The bowl on the plate's middle whatever the offset asked: 5 cm off, its
  // rim would rest on the plate's edge.
  const VoxelIndex bowl_centre = place_point("move the bowl onto the plate, 3cm above its top");
  CHECK(place_point("move the bowl onto the plate, 3cm above its top, 5cm to the left of its center") == bowl_centre);
  // A small can may go off the middle, up to 1 cm short of the plate's edge:
  // (12 - 4) / 2 - 1 = 3 cm.
  const VoxelIndex can_centre = place_point("move the can onto the plate, 3cm above its top");
  const VoxelIndex two_left = place_point("move the can onto the plate, 3cm above its top, 2cm to the left of its center");
  const VoxelIndex five_front = place_point("move the can onto the plate, 3cm above its top, 5cm to the front of its center");
  CHECK(two_left.y() == can_centre.y() - 2);
  CHECK(two_left.x() == can_centre.x());
  CHECK(five_front.x() >= can_centre.x() + 2);
  CHECK(five_front.x() <= can_centre.x() + 3);
  CHECK(five_front.y() == can_centre.y());
}

TEST_CASE("OfflinePlanner: a wall whose palm would come down on a taller neighbour is not taken", "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels. A 12 cm bowl, 6 cm tall.
  scene.objects = {FakeObject{"bowl", Aabb{{-0.06, -0.06, 0.0}, {0.06, 0.06, 0.06}}, true},
                   // 8 cm beyond its left (-y) wall, a cabinet far taller than the bowl: room for the
                   // fingers, but the palm (10 cm out past the wall) would meet it.
                   FakeObject{"cabinet", Aabb{{-0.2, -0.4, 0.0}, {0.2, -0.14, 0.3}}, false},
                   // 5 cm beyond the right wall, a low box (under the palm): room for the fingers only.
                   FakeObject{"low box", Aabb{{-0.03, 0.11, 0.0}, {0.03, 0.15, 0.05}}, true},
                   // in front and behind, boxes 2 cm off: no room for the fingers there.
                   FakeObject{"front box", Aabb{{0.08, -0.03, 0.0}, {0.12, 0.03, 0.05}}, true},
                   FakeObject{"back box", Aabb{{-0.12, -0.03, 0.0}, {-0.08, 0.03, 0.05}}, true}};
  ProgramWorld world(scene, panda_like_hand());
  auto grasp_point = [&](const std::string& line) { return world.grasp_point(line); };
  // The left wall has more room (8 cm against 5) but its palm meets the cabinet: the right wall.
  const VoxelIndex p = grasp_point("grasp the bowl at 50% of its height");
  CHECK(p.y() > 50);
  CHECK(std::abs(p.x() - 49.5) == 0.5);  // in line with its middle
  // Without the cabinet (unseen), the room decides: the left wall.
  world.env.set_hidden({"cabinet"});
  CHECK(grasp_point("grasp the bowl at 50% of its height").y() < 50);
}

TEST_CASE("OfflinePlanner: a round object is taken across its other axis when the palm clears only there",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // A can 6.0 cm (x) by 6.4 cm (y), 8 cm tall: its narrow axis is x. A tall
  // carton 3.5 cm beyond it in +x, long in y: the palm across x (10.5 cm out
  // from the middle) meets it however far the grasp slides along y; across y
  // it clears.
  scene.objects = {FakeObject{"can", Aabb{{-0.03, -0.032, 0.0}, {0.03, 0.032, 0.08}}, true},
                   FakeObject{"carton", Aabb{{0.065, -0.15, 0.0}, {0.12, 0.15, 0.2}}, true}};
  ProgramWorld world(scene, panda_like_hand());
  auto grasp = [&]() { return world.grasp("grasp the can at 50% of its height"); };
  const auto [jaws, point] = grasp();
  CHECK(std::abs(jaws.y()) == Approx(1.0).margin(0.05));  // across y, the palm along y
  CHECK(std::abs(point.x() - 49.5) <= 1.0);                // the can's middle
  world.env.set_hidden({"carton"});
  const auto [alone, alone_point] = grasp();
  CHECK(std::abs(alone.x()) == Approx(1.0).margin(0.05));  // unseen carton: across its narrow side
  (void)alone_point;
}

TEST_CASE("OfflinePlanner: the one on top of a thing rests on it, not the highest one around", "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // Two bowls: one on a flat cookie box, one on a cabinet 28 cm away and 25 cm up.
  scene.objects = {FakeObject{"cookie box", Aabb{{0.0, 0.0, 0.0}, {0.08, 0.06, 0.02}}, true},
                   FakeObject{"bowl 1", Aabb{{-0.01, -0.02, 0.02}, {0.09, 0.08, 0.07}}, true},
                   FakeObject{"cabinet", Aabb{{-0.1, -0.4, 0.0}, {0.2, -0.18, 0.25}}, false},
                   FakeObject{"bowl 2", Aabb{{-0.01, -0.3, 0.25}, {0.09, -0.2, 0.30}}, true}};
  ProgramWorld world(scene);
  world.backend.executes.clear();
  auto r = world.api->run_composer("grasp the bowl on top of the cookie box at 50% of its height");
  INFO((r ? "" : r.error().describe()));
  REQUIRE(r);
  REQUIRE(!world.backend.executes.empty());
  const VoxelIndex p = marked(*world.backend.executes.front().affordance);
  // Voxels of 1.01 cm from -0.5 m: bowl 1 spans y 48..57, bowl 2 y 20..30.
  CHECK(p.y() >= 47);
  CHECK(p.z() < 20);
}

TEST_CASE("OfflinePlanner: a mug is taken by a wall of its rim away from its handle", "[planning][offline]") {
  using vireskill::testing::FakeObject;
  vireskill::testing::FakeSceneConfig scene;
  // A 9 cm mug, 10 cm tall, its handle on the +y side below the rim; the hand
  // stands on that side, so the +y wall is the nearer one, but the outer
  // finger would come down on the handle there (LIBERO's white mug was
  // knocked over so): another wall of the rim.
  FakeObject mug{"mug", Aabb{{-0.045, -0.045, 0.0}, {0.045, 0.045, 0.10}}, true};
  mug.parts = {Aabb{{-0.01, 0.045, 0.02}, {0.01, 0.075, 0.08}}};
  scene.objects = {mug};
  scene.default_pose.position = Eigen::Vector3d(0.0, 0.25, 0.4);
  ProgramWorld world(scene, panda_like_hand());
  auto seen = world.env.detect("mug");
  REQUIRE(seen);
  REQUIRE(seen->aabb.max.y() == Approx(0.075));  // the camera sees the handle as part of the mug
  const VoxelIndex p = world.grasp_point("grasp the mug at 50% of its height");
  // Voxels of 1.01 cm from -0.5 m: the rim's walls (4.5 cm off the middle)
  // are voxels 45 and 54, half a centimetre inside them 45-46 and 53-54; the
  // handle's end (7.5 cm) 57. Not the +y wall, nor the handle: a wall of the rim.
  INFO("grasp voxel " << p.transpose());
  CHECK(p.y() <= 50);
  const bool y_wall = p.y() >= 45 && p.y() <= 46 && std::abs(p.x() - 49.5) == 0.5;
  const bool x_wall = (p.x() <= 46 || p.x() >= 53) && std::abs(p.y() - 49.5) <= 1;
  CHECK((y_wall || x_wall));
}

TEST_CASE("OfflinePlanner: a wall grasp that closed on nothing is repaired at the other wall", "[planning][offline]") {
  auto p = make();
  const Task task{"t", "put the bowl on the plate", "test", "g", {}};
  const Plan first = plan_for(*p, task.description, kGoalScene, 3);
  const auto before = lines(first);
  REQUIRE(before[1].rfind("grasp the black bowl", 0) == 0);
  REQUIRE(before[1].find(" rim") == std::string::npos);  // the first plan leaves the wall to the program
  Diagnosis d = execution_failure(FailureCause::grasp_missed, 1, 0);
  PlanContext ctx;
  ctx.object_names = kGoalScene;
  ctx.seed = 3;
  ctx.attempt = 1;
  auto at_side = [&](double offset_y) {
    d.measured = {{"grasp_offset", std::abs(offset_y)}, {"grasp_offset_y", offset_y}, {"grasp_height", 0.03},
                  {"object_height", 0.05}};
    auto r = p->replan(task, first, d, ctx);
    REQUIRE(r.ok());
    return lines(r->plan)[1];
  };
  // Closed at the -y (left) wall: the right one; at +y: the left one.
  CHECK_THAT(at_side(-0.05), Catch::EndsWith("by its right rim"));
  CHECK_THAT(at_side(0.05), Catch::EndsWith("by its left rim"));
  // Near the middle (a narrow object, or a front or back wall): no wall named.
  CHECK(at_side(0.01).find(" rim") == std::string::npos);
}

TEST_CASE("OfflinePlanner: 'push the X to the front of the Y' pushes it beside Y, where its footprint has room",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels: v = round((p - min) / extent * 99).
  vireskill::testing::FakeSceneConfig scene;
  scene.objects = {FakeObject{"plate", Aabb{{0.0, -0.1, 0.0}, {0.14, 0.04, 0.02}}, true},
                   FakeObject{"flat stove", Aabb{{-0.45, 0.1, 0.0}, {-0.2, 0.3, 0.07}}, false},
                   // In front of the stove's +y half: the plate's spot is in front of its -y half.
                   FakeObject{"cream cheese box", Aabb{{-0.1, 0.2, 0.0}, {-0.06, 0.3, 0.02}}, true}};
  auto p = make();
  const Task task{"t", "push the plate to the front of the stove"};
  PlanContext ctx;
  ctx.object_names = {"plate", "flat stove", "cream cheese box"};
  auto plan = p->plan(task, ctx);
  REQUIRE(plan);
  REQUIRE_FALSE(plan->plan.steps.empty());
  // Beside the stove, not at the table's front edge.
  CHECK(plan->plan.steps.front().instruction == "push the plate to 5cm in front of the flat stove");
  ProgramWorld world(scene);
  world.backend.executes.clear();
  auto r = world.api->run_composer(plan->plan.steps.front().instruction);
  INFO((r ? "" : r.error().describe()));
  REQUIRE(r);
  REQUIRE(world.backend.executes.size() == 1);
  const auto& e = world.backend.executes.front();
  REQUIRE(e.affordance);
  const VoxelIndex t = marked(*e.affordance);
  // x: the stove's front (-0.2 m, voxel 30) + half the plate (7) + 5 cm = 42.
  CHECK(t[0] >= 41);
  CHECK(t[0] <= 43);
  // y: along the stove's front, clear of the cream cheese box (it starts at y = 0.2 m,
  // voxel 69; the plate reaches 7 voxels out): at most 62, not the stove's middle (69).
  CHECK(t[1] <= 62);
  CHECK(t[1] >= 59);  // still in front of the stove (from voxel 59)
  // The parse: a push beside an object, on its front side.
  auto goals = parse_instruction(task.description, ctx.object_names);
  REQUIRE(goals);
  REQUIRE(goals->size() == 1);
  CHECK(goals->front().kind == InstructionGoal::Kind::push);
  CHECK(goals->front().target == "flat stove");
  CHECK(goals->front().side == "front");
  // The table's own edge stays an edge.
  auto edge = parse_instruction("push the plate to the front of the table", ctx.object_names);
  REQUIRE(edge);
  CHECK(edge->front().target == "front");
  CHECK(edge->front().side.empty());
}

TEST_CASE("OfflinePlanner: a wall grasp of a bowl in a drawer weighs the neighbours, not the drawer that holds it",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels: v = round((p - min) / extent * 99).
  vireskill::testing::FakeSceneConfig scene;
  scene.objects = {// The drawer's box holds the bowl (and reaches above its top): it is no neighbour.
                   FakeObject{"top drawer", Aabb{{-0.15, -0.15, 0.0}, {0.15, 0.15, 0.09}}, false},
                   FakeObject{"wide bowl", Aabb{{-0.05, -0.05, 0.02}, {0.05, 0.05, 0.07}}, true},
                   // A taller jar beyond the bowl's -y wall, where the palm would reach.
                   FakeObject{"jar", Aabb{{-0.03, -0.25, 0.0}, {0.03, -0.16, 0.2}}, false}};
  ProgramWorld world(scene, panda_like_hand());
  const VoxelIndex at = world.grasp_point("grasp the wide bowl at 50% of its height");
  INFO("grasp point voxel " << at.transpose());
  // The -y wall is at voxel y round(0.455 * 99) = 45; counting the drawer,
  // every wall was blocked and had no room, and that first wall won the tie.
  CHECK(at[1] > 46);
}

TEST_CASE("OfflinePlanner: a wall grasp keeps the outer finger off what holds the object", "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels. A bowl in an
  // open drawer whose front panel stands 2 cm beyond its +y wall (no room
  // for the outer finger, a finger's width or more across); a tall jar
  // beyond its -y wall, under the palm. The drawer's box holds the bowl, so
  // only its points can tell the panel is there.
  vireskill::testing::FakeSceneConfig scene;
  FakeObject drawer{"top drawer", Aabb{{-0.15, -0.15, 0.0}, {0.15, 0.08, 0.02}}, false};
  drawer.parts = {Aabb{{-0.15, 0.07, 0.0}, {0.15, 0.08, 0.09}}};
  scene.objects = {drawer, FakeObject{"wide bowl", Aabb{{-0.05, -0.05, 0.02}, {0.05, 0.05, 0.07}}, true},
                   FakeObject{"jar", Aabb{{-0.03, -0.2, 0.0}, {0.03, -0.12, 0.2}}, false}};
  ProgramWorld world(scene, panda_like_hand());
  const VoxelIndex at = world.grasp_point("grasp the wide bowl at 50% of its height");
  INFO("grasp point voxel " << at.transpose());
  // The +y wall is at voxel y round(0.545 * 99) = 54: taken without the
  // panel. Now an x wall (voxel x 45 or 54), at the bowl's middle in y.
  CHECK(std::abs(at[1] - 49) <= 1);
  CHECK(std::abs(at[0] - 49) >= 4);
}

TEST_CASE("OfflinePlanner: set down beside an object means clear of its side, and clear of what stands there",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels: v = round((p + 0.5) * 99).
  // The pudding stands under the hand (so the hand's offset from it is
  // nothing); the plate's right side is at y 0.20.
  auto point = [](bool jar) {
    vireskill::testing::FakeSceneConfig scene;
    scene.objects = {FakeObject{"pudding", Aabb{{-0.02, -0.03, 0.0}, {0.02, 0.03, 0.03}}, true},
                     FakeObject{"plate", Aabb{{-0.05, 0.10, 0.0}, {0.05, 0.20, 0.02}}, false}};
    // A tall jar on the plate's right edge, under the palm (20 cm long
    // across the jaws, which close along y) at the spot beside the plate.
    if (jar) scene.objects.push_back(FakeObject{"jar", Aabb{{-0.03, 0.15, 0.02}, {0.03, 0.19, 0.35}}, false});
    scene.default_pose.position = {0.0, 0.0, 0.03};  // the hand at the pudding, as when it holds it
    ProgramWorld world(scene, panda_like_hand());
    return world.affordance_point("a point that puts the bottom of the pudding 5cm above the table, 4cm to the right of the plate");
  };
  const VoxelIndex beside = point(false), past_jar = point(true);
  INFO("beside " << beside.transpose() << ", with the jar " << past_jar.transpose());
  // 4 cm clear of the plate's side (y 0.20 + the pudding's 3 cm half + 4 cm
  // = 0.27: voxel 76, within the voxels' rounding); from the plate's middle
  // (0.15 + 0.04) it was voxel 68.
  CHECK(beside[1] >= 74);
  CHECK(beside[1] <= 77);
  // The jar is too tall to release over: further out until the palm clears it.
  CHECK(past_jar[1] > beside[1] + 1);
  CHECK(past_jar[0] == beside[0]);
}

TEST_CASE("OfflinePlanner: the approach stops over the grasp point, so the descent is straight down",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels. A bowl wider
  // than the jaws is taken by a wall, 5 cm off its middle; a box the jaws fit
  // across, beside a taller jar under the palm, by a point slid along it.
  vireskill::testing::FakeSceneConfig scene;
  scene.objects = {FakeObject{"wide bowl", Aabb{{-0.05, -0.05, 0.0}, {0.05, 0.05, 0.05}}, true},
                   FakeObject{"long box", Aabb{{0.2, 0.1, 0.0}, {0.24, 0.26, 0.06}}, true},
                   FakeObject{"tall jar", Aabb{{0.27, 0.1, 0.0}, {0.33, 0.18, 0.25}}, false}};
  ProgramWorld world(scene, panda_like_hand());
  // Middles: the bowl's voxel (49, 49), the box's (71, 67).
  const std::vector<std::pair<std::string, Eigen::Vector2i>> objects = {{"wide bowl", {49, 49}}, {"long box", {71, 67}}};
  for (const auto& [object, middle] : objects) {
    world.backend.executes.clear();
    auto approach = world.api->run_composer("move to 12cm on top of the " + object);
    INFO(object << (approach ? "" : ": " + approach.error().describe()));
    REQUIRE(approach);
    REQUIRE(world.backend.executes.size() == 1);
    const VoxelIndex above = marked(*world.backend.executes.front().affordance);
    const VoxelIndex at = world.grasp_point("grasp the " + object + " at 50% of its height");
    INFO("approach voxel " << above.transpose() << ", grasp voxel " << at.transpose());
    CHECK((at.head<2>() - middle).cwiseAbs().maxCoeff() >= 3);  // off the middle: else this could not fail
    CHECK(above[0] == at[0]);
    CHECK(above[1] == at[1]);
    CHECK(above[2] > at[2] + 15);  // 12 cm above the top
  }
}

TEST_CASE("OfflinePlanner: a closed object a little wider than the jaws is taken across, an open one by its wall",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // Workspace (-0.5, -0.5, 0)..(0.5, 0.5, 0.6), 100 voxels. Both 7.6 cm
  // across x (the jaws open 8 cm): a pot with a closed top, and a bowl of
  // the same box whose walls ring a floor 4 cm lower.
  vireskill::testing::FakeSceneConfig scene;
  FakeObject pot{"pot", Aabb{{-0.038, -0.3, 0.0}, {0.038, -0.18, 0.12}}, true};
  FakeObject bowl{"bowl", Aabb{{-0.038, 0.18, 0.0}, {0.038, 0.3, 0.01}}, true};
  bowl.parts = {Aabb{{-0.038, 0.18, 0.0}, {-0.033, 0.3, 0.05}}, Aabb{{0.033, 0.18, 0.0}, {0.038, 0.3, 0.05}},
                Aabb{{-0.038, 0.18, 0.0}, {0.038, 0.185, 0.05}}, Aabb{{-0.038, 0.295, 0.0}, {0.038, 0.3, 0.05}}};
  scene.objects = {pot, bowl};
  ProgramWorld world(scene, panda_like_hand());
  // The pot: across its narrow side (jaws along x) at its middle.
  const auto [pot_jaws, pot_at] = world.grasp("grasp the pot at 50% of its height");
  INFO("pot grasp voxel " << pot_at.transpose() << ", jaws " << pot_jaws.transpose());
  CHECK(std::abs(pot_jaws.x()) == Approx(1.0).margin(1e-3));
  CHECK(std::abs(pot_at[0] - 49) <= 1);
  CHECK(std::abs(pot_at[1] - 25) <= 1);  // y -0.24: voxel round(0.26 * 99)
  // The bowl: by one of its walls, off its middle.
  const VoxelIndex bowl_at = world.grasp_point("grasp the bowl at 50% of its height");
  INFO("bowl grasp voxel " << bowl_at.transpose());
  CHECK(std::max(std::abs(bowl_at[0] - 49), std::abs(bowl_at[1] - 73)) >= 3);
}

TEST_CASE("OfflinePlanner: the jaws turn up to 20 degrees off a flat box's narrow side to clear a tall neighbour",
          "[planning][offline]") {
  using vireskill::testing::FakeObject;
  // A butter-like box (7.4 x 3.8 cm, long along x) with a tall carton
  // beyond its -y side, where the palm (20 cm across the jaws) reaches
  // straight across it; sliding along the box cannot clear the carton.
  vireskill::testing::FakeSceneConfig scene;
  scene.objects = {FakeObject{"flat box", Aabb{{-0.037, -0.019, 0.0}, {0.037, 0.019, 0.017}}, true},
                   FakeObject{"carton", Aabb{{-0.045, -0.16, 0.0}, {0.01, -0.105, 0.13}}, false}};
  ProgramWorld world(scene, panda_like_hand());
  const auto [jaws, at] = world.grasp("grasp the flat box at 50% of its height");
  const double off = std::acos(std::min(1.0, std::abs(jaws.y())));  // the jaws' angle off the y axis
  INFO("jaws " << jaws.transpose() << ", " << off * 180 / 3.14159265 << " degrees off y; grasp voxel " << at.transpose());
  CHECK(off > 0.15);
  CHECK(off < 0.36);
}
