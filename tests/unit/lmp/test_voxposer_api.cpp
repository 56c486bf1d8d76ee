// The VoxPoser API corpus: VoxPoser-style programs written for this project,
// run on FakeEnvironment with a recording motion backend; each states the
// maps / observations / execute() arguments it must produce. Expected voxel
// numbers are worked out by hand from the mapping rule
// v = round((p - min) / (max - min) * 99) on the (-0.5,-0.5,0)..(0.5,0.5,0.6) workspace:
// red block centre (0.1, -0.2, 0.02) -> (59, 30, 3), box (57, 28, 0)..(61, 32, 7);
// blue block centre (0.1, 0.2, 0.02) -> (59, 69, 3); end effector (0, 0, 0.4) -> (50, 50, 66).

#include <catch2/catch.hpp>

#include <cmath>
#include <functional>

#include "vireskill/testing/spies.hpp"
#include "voxposer_test_support.hpp"

using namespace voxposer_test;
using namespace vireskill::lmp;

namespace {

class RecordingBackend final : public MotionBackend {
 public:
  std::vector<ExecuteRequest> executes;
  int resets = 0;
  Result<void> execute(const ExecuteRequest& r, const CallControl&) override {
    executes.push_back(r);
    return ok();
  }
  Result<void> reset_to_default_pose(const CallControl&) override {
    ++resets;
    return ok();
  }
  /// Poses asked about (hand_fits): anything at x > 0 is blocked.
  std::vector<std::pair<Pose, double>> probes;
  std::vector<std::string> touching;  ///< of the last probe
  Result<std::optional<std::string>> pose_blocker(const Pose& tcp, double gripper,
                                                  const std::vector<std::string>& touching_now) override {
    probes.emplace_back(tcp, gripper);
    touching = touching_now;
    if (tcp.position.x() > 0) return std::optional<std::string>{"collision: gripper touches 'wall'"};
    return std::optional<std::string>{};
  }
};

VoxPoserApiConfig table_at_zero() {
  VoxPoserApiConfig cfg;
  cfg.table_height = 0.0;
  return cfg;
}

struct Fixture {
  FakeEnvironment env;
  Skill skill = red_on_blue_skill();
  LmpProvider provider{skill, nullptr};
  ProgramCache cache;
  RecordingBackend backend;
  std::unique_ptr<VoxPoserApi> api;
  explicit Fixture(FakeSceneConfig scene = blocks_scene(), const VoxPoserApiConfig& cfg = table_at_zero())
      : env(std::move(scene)) {
    REQUIRE(env.reset(blocks_task(), 0));
    api = make(cfg);
  }
  /// Another API over the same world (a new rollout's).
  std::unique_ptr<VoxPoserApi> make(const VoxPoserApiConfig& cfg) {
    auto a = VoxPoserApi::create(env, provider, cache, &backend, cfg);
    REQUIRE(a);
    return std::move(a).value();
  }
};

double map_sum(const ScalarMap& m) {
  double s = 0;
  for (double v : m.data()) s += v;
  return s;
}

std::vector<double> nums(const Value& v) {
  if (v.kind() == ValueKind::array) return v.array_values();
  std::vector<double> out;
  for (const auto& i : v.items()) out.push_back(i.as_double());
  return out;
}

using Check = std::function<void(const RunResult&, Fixture&)>;
struct ApiCase {
  const char* name;
  const char* source;
  Check check;
};

const ScalarMap& ret_map(const RunResult& r) {
  const ScalarMap* m = as_scalar_map(r.result);
  REQUIRE(m != nullptr);
  return *m;
}

const ApiCase kCases[] = {
    {"detect position of an object", "ret_val = detect('red block').position",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result) == std::vector<double>{59, 30, 3}); }},
    {"detect aabb unpacks into min and max", "(a, b, c), (d, e, f) = detect('red block').aabb\nret_val = [a, b, c, d, e, f]",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result) == std::vector<double>{57, 28, 0, 61, 32, 7}); }},
    {"detect normal is the observed unit normal", "ret_val = detect('blue block').normal",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result) == std::vector<double>{0, 0, 1}); }},
    {"detect name", "ret_val = detect('blue block').name", [](const RunResult& r, Fixture&) { CHECK(r.result == Value("blue block")); }},
    {"gripper special case is the end-effector voxel", "ret_val = detect('gripper').position",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result) == std::vector<double>{50, 50, 66}); }},
    {"ee alias", "ret_val = detect('ee').position == detect('gripper').position",
     [](const RunResult& r, Fixture&) { CHECK(r.result == Value(true)); }},
    {"table special case: xy inset 10 percent, z at the table",
     "(a, b, c), (d, e, f) = detect('table').aabb\nret_val = [a, b, c, d, e, f]",
     // 0.1 * extent inset: x 0.1 -> round(9.9) = 10, 0.9 -> round(89.1) = 89; z = 0.
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result) == std::vector<double>{10, 10, 0, 89, 89, 0}); }},
    {"occupancy map of an object holds its voxels",
     "occ = detect('red block').occupancy_map\nret_val = occ",
     [](const RunResult& r, Fixture&) {
       const auto& m = ret_map(r);
       CHECK(m(57, 28, 0) == 1.0);
       CHECK(m(61, 32, 7) == 1.0);
       CHECK(m(59, 30, 3) == 1.0);
       CHECK(m(50, 50, 50) == 0.0);
       CHECK(map_sum(m) == 27.0);  // the fake's 3x3x3 point lattice, one voxel each
     }},
    {"parse_query_obj runs the cached program lazily", "ret_val = parse_query_obj('red block').position",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result) == std::vector<double>{59, 30, 3}); }},
    {"objects lists the scene", "ret_val = objects",
     [](const RunResult& r, Fixture&) { CHECK(r.result.repr() == "['red block', 'blue block']"); }},
    {"empty affordance map is zeros of the map size", "m = get_empty_affordance_map()\nret_val = m",
     [](const RunResult& r, Fixture&) {
       const auto& m = ret_map(r);
       CHECK(m.shape() == GridShape::cube(100));
       CHECK(map_sum(m) == 0.0);
     }},
    {"empty velocity map is ones", "ret_val = get_empty_velocity_map()",
     [](const RunResult& r, Fixture&) { CHECK(map_sum(ret_map(r)) == 1e6); }},
    {"empty gripper map is the last gripper action (open)", "ret_val = get_empty_gripper_map()",
     [](const RunResult& r, Fixture&) { CHECK(map_sum(ret_map(r)) == 1e6); }},
    {"empty avoidance map is zeros", "ret_val = get_empty_avoidance_map()",
     [](const RunResult& r, Fixture&) { CHECK(map_sum(ret_map(r)) == 0.0); }},
    {"empty rotation map holds the current EE quaternion", "ret_val = get_empty_rotation_map()[3, 4, 5]",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result) == std::vector<double>{1, 0, 0, 0}); }},
    {"map shape attribute", "ret_val = get_empty_affordance_map().shape",
     [](const RunResult& r, Fixture&) { CHECK(r.result.repr() == "(100, 100, 100)"); }},
    {"single voxel write and read", "m = get_empty_affordance_map()\nm[1, 2, 3] = 1\nret_val = (m[1, 2, 3], m[1, 2, 4])",
     [](const RunResult& r, Fixture&) { CHECK(r.result.repr() == "(1.0, 0.0)"); }},
    {"float indices round half to even", "m = get_empty_affordance_map()\nm[2.5, 3.5, 0.4] = 1\nret_val = m",
     [](const RunResult& r, Fixture&) {
       CHECK(ret_map(r)(2, 4, 0) == 1.0);
       CHECK(map_sum(ret_map(r)) == 1.0);
     }},
    {"out-of-grid indices clamp like VoxPoser", "m = get_empty_affordance_map()\nm[-5, 120, 50] = 1\nret_val = m",
     [](const RunResult& r, Fixture&) {
       CHECK(ret_map(r)(0, 99, 50) == 1.0);
       CHECK(map_sum(ret_map(r)) == 1.0);
     }},
    {"whole-map slice assignment", "m = get_empty_avoidance_map()\nm[:, :, :] = 1\nret_val = m",
     [](const RunResult& r, Fixture&) { CHECK(map_sum(ret_map(r)) == 1e6); }},
    {"block slice assignment with a fixed z", "m = get_empty_affordance_map()\nm[10:20, :, 5] = 1\nret_val = m",
     [](const RunResult& r, Fixture&) {
       CHECK(map_sum(ret_map(r)) == 1000.0);
       CHECK(ret_map(r)(10, 0, 5) == 1.0);
       CHECK(ret_map(r)(19, 99, 5) == 1.0);
       CHECK(ret_map(r)(20, 0, 5) == 0.0);
     }},
    {"stepped slices", "m = get_empty_affordance_map()\nm[0:10:5, 0:4:2, 7] = 0.5\nret_val = m",
     [](const RunResult& r, Fixture&) {
       CHECK(map_sum(ret_map(r)) == 2.0);
       CHECK(ret_map(r)(5, 2, 7) == 0.5);
     }},
    {"affordance above an object (the VoxPoser example)",
     "affordance_map = get_empty_affordance_map()\n"
     "cup = parse_query_obj('blue block')\n"
     "(min_x, min_y, min_z), (max_x, max_y, max_z) = cup.aabb\n"
     "center_x, center_y, center_z = cup.position\n"
     "z = max_z + cm2index(5, 'z')\n"
     "affordance_map[center_x, center_y, z] = 1\n"
     "ret_val = affordance_map",
     // blue top z voxel 7, cm2index(5, 'z') = int(5 / 0.6) = 8.
     [](const RunResult& r, Fixture&) {
       CHECK(ret_map(r)(59, 69, 15) == 1.0);
       CHECK(map_sum(ret_map(r)) == 1.0);
     }},
    {"set_voxel_by_radius sets a box of cm2index half size",
     "m = get_empty_avoidance_map()\nset_voxel_by_radius(m, [50, 50, 50], radius_cm=2, value=1)\nret_val = m",
     // half sizes: x, y int(2 / 1) = 2, z int(2 / 0.6) = 3 -> 5 * 5 * 7.
     [](const RunResult& r, Fixture&) {
       CHECK(map_sum(ret_map(r)) == 175.0);
       CHECK(ret_map(r)(48, 52, 53) == 1.0);
       CHECK(ret_map(r)(47, 50, 50) == 0.0);
     }},
    {"set_voxel_by_radius positional arguments and clipping at the edge",
     "m = get_empty_avoidance_map()\nset_voxel_by_radius(m, (0, 0, 0), 1, 0.5)\nret_val = m",
     [](const RunResult& r, Fixture&) { CHECK(map_sum(ret_map(r)) == 0.5 * 2 * 2 * 2); }},
    {"cm2index per axis", "ret_val = [cm2index(10, 'x'), cm2index(10, 'y'), cm2index(10, 'z'), cm2index(-3, 'x')]",
     [](const RunResult& r, Fixture&) { CHECK(r.result.repr() == "[10, 10, 16, -3]"); }},
    {"index2cm per axis", "ret_val = [index2cm(10, 'x'), index2cm(10, 'z')]",
     [](const RunResult& r, Fixture&) {
       const auto v = nums(r.result);
       CHECK(v[0] == Approx(10.0));
       CHECK(v[1] == Approx(6.0));
     }},
    {"euler2quat and quat2euler round trip", "ret_val = quat2euler(euler2quat(0.1, -0.2, 0.3))",
     [](const RunResult& r, Fixture&) {
       const auto v = nums(r.result);
       CHECK(v[0] == Approx(0.1));
       CHECK(v[1] == Approx(-0.2));
       CHECK(v[2] == Approx(0.3));
     }},
    {"euler2quat about z (transforms3d sxyz, w first)", "ret_val = euler2quat(0, 0, 3.141592653589793 / 2)",
     [](const RunResult& r, Fixture&) {
       const auto v = nums(r.result);
       CHECK(v[0] == Approx(std::sqrt(0.5)));
       CHECK(v[3] == Approx(std::sqrt(0.5)));
     }},
    {"qmult with qinverse is the identity", "q = euler2quat(0.3, 0.2, 0.1)\nret_val = qmult(q, qinverse(q))",
     [](const RunResult& r, Fixture&) {
       const auto v = nums(r.result);
       CHECK(v[0] == Approx(1.0));
       CHECK(std::abs(v[1]) + std::abs(v[2]) + std::abs(v[3]) == Approx(0.0).margin(1e-12));
     }},
    {"pointat2quat straight down is the top-down identity", "ret_val = pointat2quat([0, 0, -1])",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result)[0] == Approx(1.0)); }},
    {"vec2quat (used by VoxPoser's rotation prompt) points the approach axis along x",
     "q = vec2quat([1, 0, 0])\nret_val = q",
     // rotating -z onto +x is a quarter turn about y: (cos 45, 0, -sin 45, 0)
     [](const RunResult& r, Fixture&) {
       const auto v = nums(r.result);
       CHECK(v[0] == Approx(std::sqrt(0.5)));
       CHECK(v[2] == Approx(-std::sqrt(0.5)));
     }},
    {"rotation map voxels take a quaternion",
     "rotation_map = get_empty_rotation_map()\nrotation_map[:, :, 0:10] = vec2quat([0, 1, 0])\nret_val = rotation_map[5, 5, 9]",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result)[0] == Approx(std::sqrt(0.5))); }},
    {"get_ee_pos is the end-effector voxel", "ret_val = get_ee_pos()",
     [](const RunResult& r, Fixture&) { CHECK(nums(r.result) == std::vector<double>{50, 50, 66}); }},
    {"velocity map slowed near an object",
     "velocity_map = get_empty_velocity_map()\nblock = parse_query_obj('red block')\n"
     "set_voxel_by_radius(velocity_map, block.position, radius_cm=1, value=0.5)\nret_val = velocity_map",
     [](const RunResult& r, Fixture&) {
       CHECK(ret_map(r)(59, 30, 3) == 0.5);
       CHECK(map_sum(ret_map(r)) == 1e6 - 0.5 * 3 * 3 * 3);
     }},
    {"for loop over objects builds an avoidance map",
     "m = get_empty_avoidance_map()\nfor name in objects:\n    o = detect(name)\n    x, y, z = o.position\n"
     "    m[x, y, z] = 1\nret_val = m",
     [](const RunResult& r, Fixture&) {
       CHECK(ret_map(r)(59, 30, 3) == 1.0);
       CHECK(ret_map(r)(59, 69, 3) == 1.0);
       CHECK(map_sum(ret_map(r)) == 2.0);
     }},
    {"f-string with voxel numbers", "p = detect('red block').position\nret_val = f'red at {int(p[0])}, {int(p[2])}'",
     [](const RunResult& r, Fixture&) { CHECK(r.result == Value("red at 59, 3")); }},
    {"np helpers over observations",
     "a = detect('red block').position\nb = detect('blue block').position\nret_val = np.linalg.norm(b - a)",
     [](const RunResult& r, Fixture&) { CHECK(r.result.as_double() == Approx(39.0)); }},
    {"execute receives the evaluated movable and maps",
     "movable = parse_query_obj('gripper')\naffordance_map = get_affordance_map('a point at the center of the red block')\n"
     "gripper_map = get_gripper_map('open everywhere except 1cm around the red block')\n"
     "execute(movable, affordance_map=affordance_map, gripper_map=gripper_map)",
     [](const RunResult&, Fixture& f) {
       REQUIRE(f.backend.executes.size() == 1);
       const auto& e = f.backend.executes[0];
       CHECK(e.movable.end_effector);
       CHECK(e.movable.voxel == VoxelIndex(50, 50, 66));
       REQUIRE(e.affordance);
       CHECK((*e.affordance)(59, 30, 3) == 1.0);
       CHECK(map_sum(*e.affordance) == 1.0);
       REQUIRE(e.gripper);
       CHECK((*e.gripper)(59, 30, 3) == 0.0);
       CHECK(map_sum(*e.gripper) == 1e6 - 27);
       CHECK(!e.avoidance);
       CHECK(!e.rotation);
       CHECK(!e.velocity);
     }},
    {"execute with an object movable (pushing) passes its occupancy",
     "movable = parse_query_obj('red block')\nm = get_empty_affordance_map()\nm[59, 50, 3] = 1\nexecute(movable, m)",
     [](const RunResult&, Fixture& f) {
       REQUIRE(f.backend.executes.size() == 1);
       const auto& e = f.backend.executes[0];
       CHECK_FALSE(e.movable.end_effector);
       CHECK(e.movable.name == "red block");
       REQUIRE(e.movable.occupancy);
       CHECK((*e.movable.occupancy)(59, 30, 3) == 1);
       CHECK((*e.affordance)(59, 50, 3) == 1.0);
     }},
    {"reset_to_default_pose reaches the backend", "reset_to_default_pose()\nreset_to_default_pose()",
     [](const RunResult&, Fixture& f) { CHECK(f.backend.resets == 2); }},
};

}  // namespace

TEST_CASE("voxposer api corpus", "[lmp][voxposer]") {
  STATIC_REQUIRE(sizeof(kCases) / sizeof(kCases[0]) >= 30);
  for (const auto& c : kCases) {
    DYNAMIC_SECTION(c.name) {
      Fixture f;
      auto r = f.api->run_program(c.source);
      if (!r) FAIL("program failed: " << r.error().describe() << "\n--- source:\n" << c.source);
      c.check(*r, f);
    }
  }
}

TEST_CASE("voxposer api: lazy low-level values see fresh observations", "[lmp][voxposer]") {
  Fixture f;
  // The composer holds a lazy value; the world changes (a motion) before it is used.
  auto r = f.api->run_program(
      "a = parse_query_obj('gripper')\np0 = a.position\nreset_to_default_pose()\np1 = a.position\nret_val = (p0, p1)");
  REQUIRE(r);
  // Without motion in the fake backend both are the same voxel, but the program ran twice (re-evaluated after the motion).
  CHECK(r->result.items()[0] == r->result.items()[1]);
  Trajectory t;
  Waypoint w;
  w.pose.position = Eigen::Vector3d(0.2, 0.1, 0.3);
  t.waypoints.push_back(w);
  REQUIRE(f.env.follow(t, 0));
  auto r2 = f.api->run_program("a = parse_query_obj('gripper')\nret_val = a.position");
  REQUIRE(r2);
  // x: 0.7 * 99 = 69.3 -> 69, y: 0.6 * 99 = 59.4 -> 59, z: 0.5 * 99 = 49.5 -> 50 (half to even)
  CHECK(nums(r2->result) == std::vector<double>{69, 59, 50});
}

TEST_CASE("voxposer api: low-level programs cannot move the robot", "[lmp][voxposer]") {
  Fixture f;
  auto r = f.api->run_low_level("execute(detect('gripper'))");
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::code_error);
  CHECK(r.error().message.find("only available in composer programs") != std::string::npos);
  CHECK(f.backend.executes.empty());
}

TEST_CASE("voxposer api: hostile programs are clean code_errors", "[lmp][voxposer][hostile]") {
  const char* hostile[] = {
      "m = get_empty_avoidance_map()\nset_voxel_by_radius(m, [50, 50, 50], radius_cm=1e300, value=1)",
      "m = get_empty_avoidance_map()\nset_voxel_by_radius(m, [50, 50, 50], radius_cm=-1, value=1)",
      "m = get_empty_avoidance_map()\nset_voxel_by_radius(m, [float('nan'), 0, 0], radius_cm=1, value=1)",
      "m = get_empty_avoidance_map()\nset_voxel_by_radius(m, [1, 2], 1, 1)",
      "m = get_empty_avoidance_map()\nset_voxel_by_radius(m, [1, 2, 3], 1, float('inf'))",
      "m = get_empty_affordance_map()\nm[float('nan'), 0, 0] = 1",
      "m = get_empty_affordance_map()\nm[0, 0, float('inf')] = 1",
      "m = get_empty_affordance_map()\nm[0, 0, 0] = float('nan')",
      "m = get_empty_affordance_map()\nm[1, 2] = 1",
      "m = get_empty_affordance_map()\nm[1, 2, 3, 4] = 1",
      "m = get_empty_affordance_map()\nm[::-1, :, :] = 1",
      "m = get_empty_affordance_map()\nm[0:10:0, :, :] = 1",
      "m = get_empty_affordance_map()\nm[0, 0, 0] = [1, 2]",
      "m = get_empty_affordance_map()\nret_val = m[0:2, 0, 0]",
      "m = get_empty_rotation_map()\nm[0, 0, 0] = [0, 0, 0, 0]",
      "m = get_empty_rotation_map()\nm[0, 0, 0] = [1, 0, 0]",
      "m = get_empty_rotation_map()\nm['a', 0, 0] = [1, 0, 0, 0]",
      "for i in range(100):\n    m = get_empty_rotation_map()",
      "ret_val = detect('purple elephant')",
      "ret_val = detect(3)",
      "ret_val = cm2index(float('nan'), 'x')",
      "ret_val = cm2index(5, 'w')",
      "ret_val = cm2index(1e300, 'x')",
      "ret_val = pointat2quat([0, 0, 0])",
      "ret_val = qmult([1, 0, 0, 0], 'q')",
      "ret_val = euler2quat(float('nan'), 0, 0)",
      "execute(get_empty_affordance_map())",
      "execute(detect('gripper'), affordance_map=get_empty_rotation_map())",
      "execute(detect('gripper'), affordance_map=get_empty_affordance_map())",
      "execute(detect('gripper'), rotation_map=get_empty_velocity_map())",
      "execute(detect('table'), affordance_map=get_empty_affordance_map())",
      "execute(detect('gripper'), banana_map=1)",
      "ret_val = get_affordance_map('')",
      "ret_val = get_empty_affordance_map(100)",
      "ret_val = detect('red block').__class__",
      "ret_val = detect('red block').secret",
  };
  for (const char* src : hostile) {
    DYNAMIC_SECTION(src) {
      Fixture f;
      auto r = f.api->run_program(src);
      REQUIRE_FALSE(r);
      CHECK(r.error().code == ErrorCode::code_error);
      CHECK_FALSE(r.error().message.empty());
      CHECK(f.backend.executes.empty());
    }
  }
}

TEST_CASE("voxposer api: a low-level program that calls itself is stopped", "[lmp][voxposer][hostile]") {
  Fixture f;
  f.skill.code[{LmpKind::affordance, "loop"}] = "ret_val = get_affordance_map('loop')\nret_val[0, 0, 0] = 1";
  auto r = f.api->run_program("m = get_affordance_map('loop')\nm[1, 1, 1] = 1");
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::code_error);
  CHECK(r.error().message.find("nested deeper") != std::string::npos);
}

TEST_CASE("voxposer api: a low-level program must return the right kind of value", "[lmp][voxposer]") {
  Fixture f;
  f.skill.code[{LmpKind::rotation, "wrong"}] = "ret_val = get_empty_velocity_map()";
  f.skill.code[{LmpKind::parse_query_obj, "nothing"}] = "ret_val = 3";
  for (const char* src : {"m = get_rotation_map('wrong')\nret_val = m[0, 0, 0]", "ret_val = parse_query_obj('nothing').position"}) {
    auto r = f.api->run_program(src);
    REQUIRE_FALSE(r);
    CHECK(r.error().code == ErrorCode::code_error);
    CHECK(r.error().message.find("must set ret_val") != std::string::npos);
    CHECK(r.error().message.find("get_empty_get") == std::string::npos);
  }
}

TEST_CASE("voxposer api: replay cache miss names the kind and query", "[lmp][voxposer]") {
  Fixture f;
  auto r = f.api->run_program("m = get_avoidance_map('10cm from the mug')\nm[0, 0, 0] = 1");
  REQUIRE_FALSE(r);
  CHECK(r.error().code == ErrorCode::cache_miss);
  CHECK(r.error().message.find("avoidance") != std::string::npos);
  CHECK(r.error().message.find("10cm from the mug") != std::string::npos);
}

TEST_CASE("voxposer api: LmpProvider generates once per (kind, query)", "[lmp][voxposer]") {
  vireskill::testing::RecordingPlanner planner;
  planner.script_lmp(LmpKind::affordance, "q", "m = get_empty_affordance_map()\nm[1, 1, 1] = 1\nret_val = m");
  Skill empty;
  LmpProvider provider(empty, &planner);
  for (int i = 0; i < 3; ++i) {
    auto c = provider.code(LmpKind::affordance, "q", "parent");
    REQUIRE(c);
    CHECK(c->find("m[1, 1, 1] = 1") != std::string::npos);
  }
  CHECK(planner.count(vireskill::testing::RecordingPlanner::Call::What::generate_lmp) == 1);
  CHECK(provider.generator_calls() == 1);
  CHECK(provider.generated().count({LmpKind::affordance, "q"}) == 1);
  CHECK(provider.usage().at(std::string(to_string(LmpKind::affordance))).calls == 1);
}

TEST_CASE("voxposer api: an object's footprint and the hand's facts", "[lmp][voxposer]") {
  FakeSceneConfig scene;
  // A bar along y (4 x 10 x 3 cm) and a bar along x.
  scene.objects = {FakeObject{"y bar", Aabb{{0.08, -0.25, 0.0}, {0.12, -0.15, 0.03}}, true},
                   FakeObject{"x bar", Aabb{{0.05, 0.18, 0.0}, {0.15, 0.22, 0.03}}, true}};
  FakeEnvironment env(scene);
  REQUIRE(env.reset(blocks_task(), 0));
  Skill skill = red_on_blue_skill();
  LmpProvider provider{skill, nullptr};
  ProgramCache cache;
  RecordingBackend backend;
  VoxPoserApiConfig cfg;
  cfg.table_height = 0.0;
  cfg.gripper.max_opening = 0.08;
  cfg.gripper.tip_depth = 0.02;
  cfg.gripper.finger_length = 0.067;
  cfg.gripper.palm_half_extents = Eigen::Vector3d(0.03, 0.1, 0.028);
  auto api = VoxPoserApi::create(env, provider, cache, &backend, cfg);
  REQUIRE(api);
  auto run = [&](const char* src) {
    auto r = (*api)->run_program(src);
    INFO(src << (r ? "" : r.error().describe()));
    REQUIRE(r);
    return r->result;
  };
  const Value y = run("o = detect('y bar')\nret_val = [o.narrow_yaw, o.narrow_cm, o.long_cm, o.height_cm]");
  CHECK(nums(y)[0] == Approx(0.0).margin(1e-9));
  CHECK(nums(y)[1] == Approx(4.0));
  CHECK(nums(y)[2] == Approx(10.0));
  CHECK(nums(y)[3] == Approx(3.0));
  CHECK(run("ret_val = detect('x bar').narrow_yaw").as_double() == Approx(1.5707963));
  // The top's footprint (points within 1 cm of the highest): a box's is its own.
  const Value top = run("o = detect('x bar')\nret_val = [o.top_narrow_cm, o.top_long_cm, o.top_narrow_yaw]");
  CHECK(nums(top)[0] == Approx(4.0).margin(0.5));
  CHECK(nums(top)[1] == Approx(10.0).margin(0.5));
  CHECK(nums(top)[2] == Approx(1.5707963).margin(1e-3));
  const Value hand = run("g = detect('gripper')\nret_val = [g.max_opening_cm, g.tip_depth_cm, g.palm_height_cm, g.yaw]");
  CHECK(nums(hand)[0] == Approx(8.0));
  CHECK(nums(hand)[1] == Approx(2.0));
  CHECK(nums(hand)[2] == Approx(4.7));
  CHECK(nums(hand)[3] == Approx(0.0).margin(1e-9));  // the fake's hand points down, unturned
  const Value palm = run("g = detect('gripper')\nret_val = [g.palm_length_cm, g.palm_width_cm]");
  CHECK(nums(palm)[0] == Approx(20.0));  // across the jaws
  CHECK(nums(palm)[1] == Approx(6.0));
  // An object the cameras cannot see: a code_error saying so, or None when asked.
  env.set_hidden({"x bar"});
  auto hidden = (*api)->run_program("ret_val = detect('x bar')");
  REQUIRE_FALSE(hidden);
  CHECK(hidden.error().message.find("cannot see it now") != std::string::npos);
  CHECK(run("ret_val = detect('x bar', missing_ok=True) is None") == Value(true));
  CHECK(run("ret_val = detect('y bar', missing_ok=True).name") == Value("y bar"));
  auto unknown = (*api)->run_program("ret_val = detect('unicorn', missing_ok=True)");  // not the scene's: still an error
  REQUIRE_FALSE(unknown);
  CHECK(unknown.error().message.find("no such object") != std::string::npos);
  CHECK_FALSE((*api)->run_program("ret_val = detect('y bar', missing_ok=1)"));
  env.set_hidden({});
  // Hand facts are the hand's: an object has none, and the hand no footprint.
  CHECK_FALSE((*api)->run_program("ret_val = detect('y bar').max_opening_cm"));
  CHECK_FALSE((*api)->run_program("ret_val = detect('gripper').narrow_cm"));
}

TEST_CASE("voxposer api: an opening is seen as a rim around a lower floor", "[lmp][voxposer]") {
  FakeSceneConfig scene;
  // A bowl (a floor and four walls, 12 x 12 x 5 cm), a closed box as wide,
  // and a pot whose highest points (a handle along one side) span one side only.
  const Aabb floor{{-0.06, -0.06, 0.0}, {0.06, 0.06, 0.01}};
  FakeObject bowl{"bowl", floor, true};
  bowl.parts = {Aabb{{-0.06, -0.06, 0.0}, {-0.055, 0.06, 0.05}}, Aabb{{0.055, -0.06, 0.0}, {0.06, 0.06, 0.05}},
                Aabb{{-0.06, -0.06, 0.0}, {0.06, -0.055, 0.05}}, Aabb{{-0.06, 0.055, 0.0}, {0.06, 0.06, 0.05}}};
  FakeObject box{"box", Aabb{{0.15, -0.06, 0.0}, {0.27, 0.06, 0.05}}, true};
  FakeObject pot{"pot", Aabb{{-0.3, -0.06, 0.0}, {-0.22, 0.06, 0.12}}, true};
  pot.parts = {Aabb{{-0.265, -0.06, 0.12}, {-0.255, 0.06, 0.15}}};
  scene.objects = {bowl, box, pot};
  Fixture f(scene);
  auto open = [&](const std::string& name) {
    auto r = f.api->run_program("ret_val = detect('" + name + "').open_top");
    INFO(name << (r ? "" : r.error().describe()));
    REQUIRE(r);
    return r->result == Value(true);
  };
  CHECK(open("bowl"));
  CHECK_FALSE(open("box"));
  CHECK_FALSE(open("pot"));
}

TEST_CASE("voxposer api: top_within is how high an object's points reach over a patch", "[lmp][voxposer]") {
  FakeSceneConfig scene;
  // A cabinet: a low shelf and, over its back half (y > 0.05), a top at 0.2 m.
  FakeObject cabinet{"cabinet", Aabb{{-0.1, -0.1, 0.0}, {0.1, 0.1, 0.02}}, false};
  cabinet.parts = {Aabb{{-0.1, 0.05, 0.18}, {0.1, 0.1, 0.2}}};
  scene.objects = {cabinet};
  Fixture f(scene);
  auto run = [&](const std::string& code) {
    auto r = f.api->run_program(code);
    INFO(code << (r ? "" : ": " + r.error().describe()));
    REQUIRE(r);
    return r->result;
  };
  run("c = detect('cabinet')\n(x0, y0, z0), (x1, y1, z1) = c.aabb\nret_val = 0");
  // The whole box: its top. The front half: only the shelf. Beside it: nothing.
  const Value whole = run("c = detect('cabinet')\n(x0, y0, z0), (x1, y1, z1) = c.aabb\nret_val = top_within(c, x0, y0, x1, y1) == z1");
  CHECK(whole == Value(true));
  const Value front = run("c = detect('cabinet')\n(x0, y0, z0), (x1, y1, z1) = c.aabb\n"
                          "t = top_within(c, x0, y0, x1, (y0 + y1) / 2 - 1)\nret_val = t is not None and t < z0 + 5");
  CHECK(front == Value(true));
  CHECK(run("c = detect('cabinet')\n(x0, y0, z0), (x1, y1, z1) = c.aabb\nret_val = top_within(c, x1 + 2, y0, x1 + 9, y1)") == Value());
  // A lazy observation is forced (here: no program cached for it); anything
  // else is refused with its type.
  auto lazy = f.api->run_program("c = parse_query_obj('cabinet')\nret_val = top_within(c, 0, 0, 99, 99)");
  REQUIRE_FALSE(lazy);
  CHECK(lazy.error().code == ErrorCode::cache_miss);
  auto wrong = f.api->run_program("ret_val = top_within(3, 0, 0, 1, 1)");
  REQUIRE_FALSE(wrong);
  CHECK(wrong.error().message.find("object observation") != std::string::npos);
  CHECK_FALSE(f.api->run_program("ret_val = top_within(detect('cabinet'), 0, 0, 1)"));
  CHECK_FALSE(f.api->run_program("ret_val = top_within(detect('cabinet'), 0, 'a', 1, 1)"));
}

TEST_CASE("voxposer api: what the cameras saw of an unmoved object stays seen when hidden", "[lmp][voxposer]") {
  FakeSceneConfig scene;
  scene.objects = {FakeObject{"crate", Aabb{{0.0, 0.0, 0.0}, {0.1, 0.1, 0.05}}, true}};
  Fixture f(scene);
  auto width = [&](bool remember) {
    VoxPoserApiConfig cfg;
    cfg.remember_hidden_parts = remember;
    auto api = f.make(cfg);
    f.env.set_visible_fraction("crate", 1.0);
    auto whole = api->run_program("ret_val = detect('crate').narrow_cm");
    REQUIRE(whole);
    f.env.set_visible_fraction("crate", 0.5);  // the hand over it hides half
    auto half = api->run_program("ret_val = detect('crate').narrow_cm");
    REQUIRE(half);
    f.env.set_visible_fraction("crate", 1.0);
    return std::pair{whole->result.as_double(), half->result.as_double()};
  };
  const auto [whole, remembered] = width(true);
  CHECK(whole == Approx(10.0).margin(0.5));
  CHECK(remembered == Approx(whole));
  const auto [whole_again, seen_now] = width(false);
  CHECK(seen_now < whole_again - 3.0);  // without the memory the half seen now is all there is
}

TEST_CASE("voxposer api: an object pushed in small steps is seen afresh once it has moved 1 cm", "[lmp][voxposer]") {
  FakeSceneConfig scene;
  scene.objects = {FakeObject{"crate", Aabb{{0.0, 0.0, 0.0}, {0.1, 0.2, 0.05}}, true}};  // narrow along x
  Fixture f(scene);
  auto narrow = [&] {
    auto r = f.api->run_program("ret_val = detect('crate').narrow_cm");
    REQUIRE(r);
    return r->result.as_double();
  };
  CHECK(narrow() == Approx(10.0).margin(0.3));
  f.env.move_object("crate", {0.006, 0.0, 0.0});
  CHECK(narrow() == Approx(10.6).margin(0.3));  // within 1 cm: the same object, both views kept
  f.env.move_object("crate", {0.006, 0.0, 0.0});
  // 1.2 cm from where it was first seen: moved, seen afresh (compared with
  // the views kept, 11.2 cm wide, it would smear on).
  CHECK(narrow() == Approx(10.0).margin(0.3));
}

TEST_CASE("voxposer api: hand_fits asks the motion backend about the hand at a voxel and heading or rotation", "[lmp][voxposer]") {
  Fixture f;
  auto run = [&](const std::string& code) {
    auto r = f.api->run_program(code);
    INFO(code << (r ? "" : ": " + r.error().describe()));
    REQUIRE(r);
    return r->result;
  };
  // The workspace's middle in x splits free (x < 0) from blocked (x > 0).
  const Value free_side = run("ret_val = hand_fits(10, 50, 50, 0)");
  CHECK(free_side == Value(true));
  REQUIRE(f.backend.probes.size() == 1);
  const auto& [pose, opening] = f.backend.probes.back();
  CHECK(pose.position.isApprox(f.api->mapping().voxel_to_world(Eigen::Vector3d(10, 50, 50))));
  CHECK(pose.orientation.isApprox(Eigen::Quaterniond::Identity()));
  CHECK(opening == 1.0);  // nothing commanded yet: open
  CHECK(run("ret_val = hand_fits(90, 50, 50, np.pi / 2, 0.25)") == Value(false));
  const auto& turned = f.backend.probes.back();
  CHECK(turned.first.orientation.isApprox(Eigen::Quaterniond(Eigen::AngleAxisd(EIGEN_PI / 2, Eigen::Vector3d::UnitZ()))));
  CHECK(turned.second == 0.25);
  CHECK(run("ret_val = hand_blocker(90, 50, 50, 0, opening=0)") == Value("collision: gripper touches 'wall'"));
  CHECK(run("ret_val = hand_blocker(10, 50, 50, 0)") == Value());
  // Any rotation, as the rotation map takes it: a level hand pointing along +y.
  CHECK(run("ret_val = hand_fits(10, 50, 50, euler2quat(np.pi / 2, 0, 0))") == Value(true));
  const Eigen::Quaterniond level(Eigen::AngleAxisd(EIGEN_PI / 2, Eigen::Vector3d::UnitX()));
  CHECK(f.backend.probes.back().first.orientation.isApprox(level));
  CHECK(f.backend.touching.empty());
  // What the hand is about to take may be touched there: one name or a list.
  CHECK(run("ret_val = hand_fits(10, 50, 50, 0, touching='blue block')") == Value(true));
  CHECK(f.backend.touching == std::vector<std::string>{"blue block"});
  CHECK(run("ret_val = hand_fits(10, 50, 50, 0, None, ['a', 'b'])") == Value(true));
  CHECK(f.backend.touching == std::vector<std::string>{"a", "b"});
  // Bad arguments are code_errors, and the backend is not asked.
  const auto asked = f.backend.probes.size();
  for (const char* bad : {"ret_val = hand_fits(1, 2, 3)", "ret_val = hand_fits(1, 2, 'a', 0)",
                          "ret_val = hand_fits(1, 2, 3, 1e308 * 10)", "ret_val = hand_fits(1, 2, 3, 0, 2)",
                          "ret_val = hand_fits(1, 2, 3, [0, 0, 0, 0])", "ret_val = hand_fits(1, 2, 3, [1, 0, 0])",
                          "ret_val = hand_fits(1, 2, 3, 0, touching=3)", "ret_val = hand_fits(1, 2, 3, 0, 1, ['a', 2])",
                          "ret_val = hand_blocker(1, 2, 3, 0, gap=1)"}) {
    auto r = f.api->run_program(bad);
    INFO(bad);
    REQUIRE_FALSE(r);
    CHECK(r.error().code == ErrorCode::code_error);
  }
  CHECK(f.backend.probes.size() == asked);
}
