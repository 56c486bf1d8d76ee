// LIBERO's task files imported and built (vireskill/sim/libero.hpp): the 40
// files of the four suites, LIBERO's goal predicates on constructed states,
// the offline planner on every instruction, and clear errors for what the
// importer cannot build.
#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "sim_fixtures.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/sim/executor_config.hpp"
#include "vireskill/sim/libero.hpp"
#include "vireskill/sim/mujoco_environment.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

const std::filesystem::path kLibero = std::filesystem::path(VIRESKILL_TEST_DATA_DIR) / "libero_bddl";

const std::vector<TaskDefinition>& libero_tasks() {
  static const std::vector<TaskDefinition> tasks = [] {
    auto all = load_libero_directory(kLibero.string());
    REQUIRE(all.ok());
    return *all;
  }();
  return tasks;
}

const TaskDefinition& task(const std::string& id) {
  for (const auto& d : libero_tasks())
    if (d.task.id == id) return d;
  FAIL("no task " << id);
  throw std::logic_error("unreachable");
}

std::unique_ptr<MujocoEnvironment> world() {
  MujocoEnvironmentOptions o;
  o.rendering = false;
  o.frame_rate_hz = 0.0;
  auto env = MujocoEnvironment::create(o);
  REQUIRE(env.ok());
  return std::move(*env);
}

/// The definition with its goal replaced (the document is the importer's JSON).
TaskDefinition with_goal(const TaskDefinition& def, const std::string& goal_json) {
  std::string text = def.source_json;
  const auto at = text.find("\"goal\":");
  REQUIRE(at != std::string::npos);
  const auto end = text.find("\n  ]", at);
  REQUIRE(end != std::string::npos);
  text.replace(at, end + 4 - at, "\"goal\": " + goal_json);
  auto parsed = parse_task(text);
  REQUIRE(parsed.ok());
  return *parsed;
}

Pose at(const Eigen::Vector3d& p) {
  Pose pose;
  pose.position = p;
  return pose;
}

Eigen::Vector3d origin_of(MujocoEnvironment& env, const std::string& name) {
  const auto s = env.state();
  const auto* o = s->find(name);
  REQUIRE(o != nullptr);
  return o->pose.position;
}

std::string write_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "vireskill_libero_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

std::string file_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST_CASE("libero: the 40 task files of the four suites import, grouped by suite", "[libero]") {
  const auto& tasks = libero_tasks();
  REQUIRE(tasks.size() == 40);
  std::map<std::string, int> groups;
  for (const auto& d : tasks) {
    ++groups[d.task.group];
    CHECK(d.task.suite == "libero");
    CHECK(d.task.id.rfind(d.task.group + "/", 0) == 0);
    CHECK(d.task.metadata.at("libero_source") == d.task.id + ".bddl");
    CHECK_FALSE(d.task.description.empty());
  }
  CHECK(groups == std::map<std::string, int>{{"libero_10", 10}, {"libero_goal", 10}, {"libero_object", 10}, {"libero_spatial", 10}});
}

TEST_CASE("libero: every task builds, deterministically per seed, and its goal does not hold at the start", "[libero]") {
  auto env = world();
  for (const auto& d : libero_tasks()) {
    INFO(d.task.id);
    REQUIRE(env->reset(d, 3).ok());
    CHECK_FALSE(env->success());
    const std::string xml = env->scene_xml();
    REQUIRE(env->reset(d, 3).ok());
    CHECK(env->scene_xml() == xml);
  }
  // Seeds move objects within their regions.
  const auto& d = task("libero_goal/put_the_bowl_on_the_plate");
  REQUIRE(env->reset(d, 1).ok());
  const auto a = origin_of(*env, "akita black bowl");
  REQUIRE(env->reset(d, 2).ok());
  CHECK((origin_of(*env, "akita black bowl") - a).norm() > 1e-3);
}

TEST_CASE("libero: tasks run on what they say, the Panda when they say nothing; one robot per run", "[libero][arm]") {
  auto env = world();  // robot "auto"
  const auto& libero = task("libero_goal/put_the_bowl_on_the_plate");
  REQUIRE(env->reset(libero, 0).ok());
  const auto arm = env->arm();
  REQUIRE(arm.has_value());
  CHECK(arm->model->dof() == 7);
  CHECK(arm->joints.size() == 7);
  CHECK(arm->base.translation().x() < -0.5);  // behind the table's near edge
  // The built-in suite says nothing: the Panda too.
  const auto builtin = testing::builtin("object/red_block_in_basket");
  CHECK(builtin.robot.empty());
  REQUIRE(env->reset(builtin, 0).ok());
  CHECK(env->arm().has_value());
  CHECK(robot_for(builtin) == "panda");
  // A task that says "floating" gets the floating gripper.
  std::string floating_text = builtin.source_json;
  const auto brace = floating_text.find('{');
  REQUIRE(brace != std::string::npos);
  floating_text.insert(brace + 1, "\"robot\": \"floating\", ");
  auto floating_task = parse_task(floating_text);
  REQUIRE(floating_task.ok());
  CHECK(floating_task->robot == "floating");
  REQUIRE(env->reset(*floating_task, 0).ok());
  CHECK_FALSE(env->arm().has_value());
  // One run plans for one robot: a mix is refused under "auto", naming both tasks.
  CHECK(*robot_for_run({libero, builtin}) == "panda");
  auto mixed = robot_for_run({libero, *floating_task});
  REQUIRE_FALSE(mixed.ok());
  CHECK(mixed.error().code == ErrorCode::invalid_argument);
  CHECK_THAT(mixed.error().message, Catch::Contains(libero.task.id) && Catch::Contains("floating"));
  CHECK(*robot_for_run({libero, *floating_task}, "floating") == "floating");
  // The option overrides what the task says.
  MujocoEnvironmentOptions o;
  o.rendering = false;
  o.robot = "floating";
  auto floating = MujocoEnvironment::create(o);
  REQUIRE(floating.ok());
  REQUIRE((*floating)->reset(task("libero_goal/put_the_bowl_on_the_plate"), 0).ok());
  CHECK_FALSE((*floating)->arm().has_value());
  // A task's "robot" is one of the two.
  std::string text = task("libero_goal/put_the_bowl_on_the_plate").source_json;
  const auto at = text.find("\"robot\": \"panda\"");
  REQUIRE(at != std::string::npos);
  text.replace(at, std::strlen("\"robot\": \"panda\""), "\"robot\": \"tank\"");
  auto bad = parse_task(text);
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().code == ErrorCode::parse_error);
  CHECK_THAT(bad.error().message, Catch::Contains("$.robot"));
}

TEST_CASE("libero: In(x, site) holds with x's origin inside the site's box, no contact asked", "[libero]") {
  auto env = world();
  const auto& d = task("libero_object/pick_up_the_alphabet_soup_and_place_it_in_the_basket");
  REQUIRE(env->reset(d, 0).ok());
  auto box = env->region_box("basket_1_contain_region");
  REQUIRE(box.ok());
  REQUIRE(env->set_object_pose("alphabet soup", at(box->centre + Eigen::Vector3d(0, 0, 0.01))).ok());
  REQUIRE(env->idle(0.6).ok());
  CHECK(env->success());
  // Beside the basket: no.
  REQUIRE(env->set_object_pose("alphabet soup", at(box->centre + Eigen::Vector3d(0.0, 0.2, 0.0))).ok());
  REQUIRE(env->idle(0.6).ok());
  CHECK_FALSE(env->success());
}

TEST_CASE("libero: On(x, object) needs contact, x not below it and origins within 3 cm", "[libero]") {
  auto env = world();
  const auto& d = task("libero_goal/put_the_bowl_on_the_plate");
  REQUIRE(env->reset(d, 0).ok());
  const Eigen::Vector3d plate = origin_of(*env, "plate");
  REQUIRE(env->set_object_pose("akita black bowl", at(plate + Eigen::Vector3d(0.01, 0.0, 0.05))).ok());
  REQUIRE(env->idle(0.8).ok());
  CHECK(env->success());
  // 5 cm off centre still rests on the plate, but LIBERO's 3 cm test fails.
  REQUIRE(env->set_object_pose("akita black bowl", at(plate + Eigen::Vector3d(0.0, 0.05, 0.05))).ok());
  REQUIRE(env->idle(0.8).ok());
  CHECK_FALSE(env->success());
  // Held in the air over the plate's centre: no contact, no On.
  REQUIRE(env->set_object_pose("akita black bowl", at(plate + Eigen::Vector3d(0.0, 0.0, 0.3))).ok());
  CHECK_FALSE(env->success());
}

TEST_CASE("libero: On(x, site) holds within the site's box up to 10 cm above it, touching its owner", "[libero]") {
  auto env = world();
  const auto& d = task("libero_goal/put_the_bowl_on_the_stove");
  REQUIRE(env->reset(d, 0).ok());
  auto cook = env->region_box("flat_stove_1_cook_region");
  REQUIRE(cook.ok());
  REQUIRE(env->set_object_pose("akita black bowl", at(cook->centre + Eigen::Vector3d(0, 0, 0.05))).ok());
  REQUIRE(env->idle(0.8).ok());
  CHECK(env->success());
  REQUIRE(env->set_object_pose("akita black bowl", at(cook->centre + Eigen::Vector3d(0, 0, 0.25))).ok());
  CHECK_FALSE(env->success());
}

TEST_CASE("libero: On(x, table region) uses LIBERO's zone of the region's first range", "[libero]") {
  auto env = world();
  const auto& d = task("libero_goal/push_the_plate_to_the_front_of_the_stove");
  REQUIRE(env->reset(d, 0).ok());
  auto zone = env->region_box("main_table_stove_front_region");
  REQUIRE(zone.ok());
  CHECK(zone->half.z() == Approx(0.007));
  REQUIRE(env->set_object_pose("plate", at({zone->centre.x(), zone->centre.y(), 0.01})).ok());
  REQUIRE(env->idle(0.8).ok());
  CHECK(env->success());
  REQUIRE(env->set_object_pose("plate", at({zone->centre.x() + zone->half.x() + 0.03, zone->centre.y(), 0.01})).ok());
  REQUIRE(env->idle(0.8).ok());
  CHECK_FALSE(env->success());
}

TEST_CASE("libero: Open and Close read the drawer's joint against LIBERO's thresholds", "[libero]") {
  auto env = world();
  const auto& d = task("libero_goal/open_the_middle_drawer_of_the_cabinet");
  REQUIRE(env->reset(d, 0).ok());
  CHECK(env->part_of("wooden_cabinet_1_middle_region") == std::optional<std::string>("middle drawer"));
  REQUIRE(env->set_joint("middle drawer", -0.15).ok());  // open: q < -0.14
  CHECK(env->success());
  REQUIRE(env->set_joint("middle drawer", -0.12).ok());
  CHECK_FALSE(env->success());
  // Close: every joint of the region above 0 (a drawer at exactly 0 is not closed in LIBERO).
  const auto closing = with_goal(d, R"(["And", ["Close", "wooden_cabinet_1_middle_region"]])");
  REQUIRE(env->reset(closing, 0).ok());
  REQUIRE(env->set_joint("middle drawer", 0.004).ok());
  CHECK(env->success());
  REQUIRE(env->set_joint("middle drawer", 0.0).ok());
  CHECK_FALSE(env->success());
}

TEST_CASE("libero: TurnOn and TurnOff read the stove's knob", "[libero]") {
  auto env = world();
  const auto& d = task("libero_goal/turn_on_the_stove");
  REQUIRE(env->reset(d, 0).ok());
  CHECK_FALSE(env->success());
  REQUIRE(env->set_joint("stove knob", 0.6).ok());  // on: q >= 0.5
  CHECK(env->success());
  REQUIRE(env->set_joint("stove knob", 0.4).ok());
  CHECK_FALSE(env->success());
  const auto off = with_goal(d, R"(["And", ["TurnOff", "flat stove"]])");
  REQUIRE(env->reset(off, 0).ok());
  REQUIRE(env->set_joint("stove knob", -0.004).ok());  // off: q < 0
  CHECK(env->success());
  REQUIRE(env->set_joint("stove knob", 0.2).ok());
  CHECK_FALSE(env->success());
}

TEST_CASE("libero: init (Open ...) opens the drawer and what is in it stands on its floor", "[libero]") {
  auto env = world();
  const auto& d = task("libero_spatial/pick_up_the_black_bowl_in_the_top_drawer_of_the_wooden_cabinet_and_place_it_on_the_plate");
  REQUIRE(env->reset(d, 0).ok());
  auto js = env->joint_state("wooden_cabinet_1_top_region");
  REQUIRE(js.ok());
  CHECK(js->value < -0.14);
  auto region = env->region_box("wooden_cabinet_1_top_region");
  REQUIRE(region.ok());
  // The bowl (the one the instruction means) is in the open drawer, not dropped through it.
  const auto s = env->state();
  const auto* bowl = s->find("akita black bowl 1");
  REQUIRE(bowl != nullptr);
  const Eigen::Vector3d half = (region->rotation * region->half).cwiseAbs();
  CHECK(std::abs(bowl->pose.position.x() - region->centre.x()) < half.x());
  CHECK(std::abs(bowl->pose.position.y() - region->centre.y()) < half.y());
  CHECK(bowl->aabb.min.z() > region->centre.z() - half.z() - 0.01);
}

TEST_CASE("libero: the offline planner turns every instruction of the 40 files into a plan", "[libero]") {
  auto env = world();
  auto planner = planning::OfflinePlanner::create();
  REQUIRE(planner.ok());
  for (const auto& d : libero_tasks()) {
    INFO(d.task.id << ": " << d.task.description);
    auto scene = env->reset(d, 0);
    REQUIRE(scene.ok());
    PlanContext ctx;
    ctx.object_names = scene->object_names;
    auto plan = (*planner)->plan(d.task, ctx);
    INFO((plan ? std::string() : plan.error().describe()));
    CHECK(plan.ok());
    if (!plan) continue;
    CHECK_FALSE(plan->plan.steps.empty());
  }
}

TEST_CASE("libero: an executor given the Panda's model checks the arm and refuses a world that does not fit it",
          "[libero][arm]") {
  const auto& d = task("libero_object/pick_up_the_alphabet_soup_and_place_it_in_the_basket");
  auto planner = planning::OfflinePlanner::create();
  REQUIRE(planner.ok());
  auto env = world();  // the Panda (the task's robot)
  auto scene = env->reset(d, 0);
  REQUIRE(scene.ok());
  PlanContext ctx;
  ctx.object_names = scene->object_names;
  auto planned = (*planner)->plan(d.task, ctx);
  REQUIRE(planned.ok());
  const Skill skill = testing::skill_of(d, planned->plan);
  ExecOptions opts;
  opts.code_generator = planner->get();
  opts.reset = false;  // the scenes are built from the definition here
  auto config = sim::executor_config("panda");
  REQUIRE(config.arm);
  CHECK(config.arm->dof() == 7);
  auto executor = lmp::VoxelExecutor::create(config);
  REQUIRE(executor.ok());
  // The world's arm fits: the rollout runs, each motion checked against the arm.
  auto rollout = (*executor)->run(skill, d.task, *env, opts);
  INFO((rollout ? std::string() : rollout.error().describe()));
  REQUIRE(rollout.ok());
  CHECK_FALSE(rollout->steps.empty());
  INFO((rollout->terminal_error() ? rollout->terminal_error()->describe() : std::string()));
  CHECK(rollout->success);  // measured: the arm's checks pass a feasible pick-and-place
  // A world without an arm: refused before anything moves, saying why.
  auto floating = testing::make_env(/*rendering=*/false, 0.0, 256, "floating");
  REQUIRE(floating->reset(d, 0).ok());
  auto refused = (*executor)->run(skill, d.task, *floating, opts);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().code == ErrorCode::invalid_argument);
  CHECK_THAT(refused.error().message, Catch::Contains("arm_reading"));
  // A model with another number of joints than the world's arm reports.
  RobotJoint j;
  j.name = "only";
  j.lower = -1;
  j.upper = 1;
  j.max_velocity = 1;
  j.child_link = "link1";
  auto one = RobotModel::from_chain("one-joint", {j}, {});
  REQUIRE(one.ok());
  auto wrong_config = sim::executor_config("panda");
  wrong_config.arm = std::make_shared<const RobotModel>(*one);
  auto wrong = lmp::VoxelExecutor::create(wrong_config);
  REQUIRE(wrong.ok());
  REQUIRE(env->reset(d, 0).ok());
  auto mismatch = (*wrong)->run(skill, d.task, *env, opts);
  REQUIRE_FALSE(mismatch.ok());
  CHECK(mismatch.error().code == ErrorCode::invalid_argument);
  CHECK_THAT(mismatch.error().message, Catch::Contains("'one-joint' (1 joints)") && Catch::Contains("reports 7 joints"));
}

TEST_CASE("libero: an unknown category, problem class or site is a file:line:column error", "[libero]") {
  const std::string base = file_text(kLibero / "libero_goal" / "put_the_bowl_on_the_plate.bddl");
  SECTION("category") {
    const auto path = write_file("unknown_category.bddl", replaced(base, "plate_1 - plate", "plate_1 - flying_saucer"));
    auto r = import_bddl_file(path);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::parse_error);
    CHECK_THAT(r.error().message, Catch::Contains("unknown_category.bddl:") && Catch::Contains("unknown object category 'flying_saucer'"));
  }
  SECTION("problem class") {
    const auto path = write_file("unknown_problem.bddl", replaced(base, "LIBERO_Tabletop_Manipulation", "LIBERO_Moon_Manipulation"));
    auto r = import_bddl_file(path);
    REQUIRE_FALSE(r.ok());
    CHECK_THAT(r.error().message, Catch::Contains("unknown LIBERO problem class 'libero_moon_manipulation'"));
  }
  SECTION("a site the object does not have, when a predicate uses it") {
    std::string text = replaced(base, "(cook_region\n          (:target flat_stove_1)", "(grill_region\n          (:target flat_stove_1)");
    text = replaced(text, "(On akita_black_bowl_1 plate_1)", "(On akita_black_bowl_1 flat_stove_1_grill_region)");
    auto r = import_bddl_file(write_file("missing_site.bddl", text));
    REQUIRE_FALSE(r.ok());
    CHECK_THAT(r.error().message, Catch::Contains("missing_site.bddl:") && Catch::Contains("has no site 'grill_region'"));
  }
}

TEST_CASE("libero: categories and scenes beyond the four suites import and build", "[libero]") {
  // A LIBERO-90-style study scene with objects none of the 40 files use.
  const std::string text = R"((define (problem LIBERO_Study_Tabletop_Manipulation)
  (:domain robosuite)
  (:language put the red coffee mug on the wooden tray)
  (:regions
    (tray_region (:target study_table) (:ranges ((0.0 -0.2 0.02 -0.18))))
    (mug_region (:target study_table) (:ranges ((0.0 0.1 0.02 0.12))))
    (shelf_region (:target study_table) (:ranges ((0.2 0.3 0.22 0.32))) (:yaw_rotation ((3.14 3.14))))
  )
  (:fixtures study_table - study_table wooden_two_layer_shelf_1 - wooden_two_layer_shelf)
  (:objects red_coffee_mug_1 - red_coffee_mug wooden_tray_1 - wooden_tray)
  (:init (On wooden_tray_1 study_table_tray_region) (On red_coffee_mug_1 study_table_mug_region)
         (On wooden_two_layer_shelf_1 study_table_shelf_region))
  (:goal (And (On red_coffee_mug_1 wooden_tray_1)))
))";
  auto def = import_bddl_file(write_file("study_scene.bddl", text));
  REQUIRE(def.ok());
  auto env = world();
  auto scene = env->reset(*def, 0);
  INFO((scene ? std::string() : scene.error().describe()));
  REQUIRE(scene.ok());
  const std::set<std::string> names(scene->object_names.begin(), scene->object_names.end());
  CHECK(names.count("red coffee mug"));
  CHECK(names.count("wooden tray"));
  CHECK_FALSE(env->success());
}

TEST_CASE("libero: every category's object XML builds", "[libero]") {
  auto categories = libero_categories();
  REQUIRE(categories.ok());
  CHECK(categories->size() >= 40);
  auto problems = check_libero_assets();
  REQUIRE(problems.ok());
  for (const auto& p : *problems) FAIL_CHECK(p.category << ": " << p.error.describe());
}

TEST_CASE("libero: an asset XML the reader does not model fails with its file and line", "[libero]") {
  // An assets folder of our own: the registry names one object whose XML is broken in turn.
  const auto dir = std::filesystem::temp_directory_path() / "vireskill_libero_assets_test";
  std::filesystem::create_directories(dir / "objects");
  std::ofstream(dir / "registry.json") << R"({"categories": {"plate": {"asset": "objects/plate.xml"}},
    "problems": {"libero_tabletop_manipulation": {"surfaces": ["main_table"]}}})";
  const char* old = std::getenv("VIRESKILL_LIBERO_ASSETS");
  const std::string saved = old ? old : "";
  setenv("VIRESKILL_LIBERO_ASSETS", dir.c_str(), 1);
  auto expect = [&](const std::string& xml, ErrorCode code, const std::string& says) {
    if (!xml.empty()) std::ofstream(dir / "objects" / "plate.xml") << xml;  // failures are not cached: each case reads afresh
    auto problems = check_libero_assets();
    REQUIRE(problems.ok());
    REQUIRE(problems->size() == 1);
    CHECK(problems->front().error.code == code);
    CHECK_THAT(problems->front().error.message, Catch::Contains(says));
  };
  expect("<mujoco><worldbody><body><body name=\"object\">\n<geom type=\"mesh\" mesh=\"m\" group=\"0\"/></body></body></worldbody></mujoco>",
         ErrorCode::parse_error, "plate.xml:2: a colliding mesh geom: only primitive collision geoms are modelled");
  expect("<mujoco><worldbody><body><geom type=\"box\"</body></mujoco>", ErrorCode::parse_error, "plate.xml:1: malformed XML");
  expect("<mujoco><worldbody><body><body name=\"object\"><geom type=\"box\" size=\"0.1 x 0.1\"/></body></body></worldbody></mujoco>",
         ErrorCode::parse_error, "is not a list of numbers");
  std::filesystem::remove(dir / "objects" / "plate.xml");
  expect("", ErrorCode::not_found, "the asset of category 'plate' is missing");
  if (saved.empty()) unsetenv("VIRESKILL_LIBERO_ASSETS");
  else setenv("VIRESKILL_LIBERO_ASSETS", saved.c_str(), 1);
}

TEST_CASE("libero: tasks see through LIBERO's agentview camera, the built-in suite through the front one",
          "[libero][camera]") {
  const auto& kitchen = task("libero_goal/turn_on_the_stove");
  REQUIRE(kitchen.source_json.find("\"camera\"") != std::string::npos);
  MujocoEnvironmentOptions o;
  o.rendering = true;
  o.frame_rate_hz = 0.0;
  o.image_width = o.image_height = 64;
  auto env = MujocoEnvironment::create(o);
  REQUIRE(env.ok());
  REQUIRE((*env)->reset(kitchen, 0).ok());
  auto cam = (*env)->camera("front");
  REQUIRE(cam.ok());
  // LIBERO's kitchen agentview: 0.6586 m in front of the table's centre, 0.7104 m above its top,
  // looking back and down at the table (robosuite's quaternion 0.638 0.305 0.305 0.638).
  CHECK((cam->position - Eigen::Vector3d(0.6586, 0.0, 0.7104)).norm() < 1e-3);
  const Eigen::Vector3d forward = -cam->rotation.col(2);
  CHECK(forward.x() < -0.5);
  CHECK(forward.z() < -0.5);
  CHECK(cam->fovy_degrees == Approx(45.0));
  // A malformed camera in a task file is a named error.
  std::string text = kitchen.source_json;
  const auto at = text.find("\"quaternion\"");
  REQUIRE(at != std::string::npos);
  text.insert(at, "\"roll\": 1, ");
  auto bad = parse_task(text);
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("$.camera.roll"));
}
