// Robot models through the C ABI: the Panda, URDF arms, FK, Jacobian, IK on
// caller buffers.
#include <cmath>

#include "capi/src/json_forms.hpp"
#include "vireskill/motion/arm_planner.hpp"
#include "vireskill/motion/robot_model.hpp"

using namespace vireskill;
using namespace vireskill::capi;

namespace {

/// A caller's configuration of `count` values as the model's vector.
Result<Eigen::VectorXd> configuration(const RobotModel& m, const double* q, std::size_t count, const char* what) {
  if (!q) return make_error(ErrorCode::invalid_argument, std::string(what) + " is NULL");
  if (count != static_cast<std::size_t>(m.dof()))
    return make_error(ErrorCode::invalid_argument, std::string(what) + " has " + std::to_string(count) +
                                                       " values; the robot '" + m.name() + "' has " +
                                                       std::to_string(m.dof()) + " joints");
  Eigen::VectorXd v(m.dof());
  for (int i = 0; i < m.dof(); ++i) v[i] = q[i];
  return v;
}

Pose pose_from(const double position[3], const double wxyz[4]) {
  Pose p;
  if (position) p.position = Eigen::Vector3d(position[0], position[1], position[2]);
  if (wxyz) p.orientation = Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  return p;
}

json limit_value(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

extern "C" {

int vsk_robot_model_create_panda(vsk_robot_model** out) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = new vsk_robot_model{RobotModel::panda()};
    return VSK_OK;
  });
}

int vsk_robot_model_create_urdf(vsk_robot_model** out, const char* path, const char* base_link, const char* tip_link,
                                const double tool_position[3], const double tool_orientation_wxyz[4]) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(path);
    VSK_REQUIRE(base_link);
    VSK_REQUIRE(tip_link);
    const Pose tool = pose_from(tool_position, tool_orientation_wxyz);
    if (!tool.is_finite() || tool.orientation.norm() < 1e-9)
      return set_error(ErrorCode::invalid_argument, "the tool pose is not finite (or its quaternion is zero)");
    auto m = RobotModel::from_urdf_file(path, base_link, tip_link, tool);
    if (!m) return set_error(m.error());
    *out = new vsk_robot_model{std::move(*m)};
    return VSK_OK;
  });
}

void vsk_robot_model_destroy(vsk_robot_model* model) { delete model; }

int vsk_robot_model_describe(char** out_json, const vsk_robot_model* model) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_json);
    *out_json = nullptr;
    VSK_REQUIRE(model);
    const RobotModel& m = model->model;
    json joints = json::array();
    for (const auto& j : m.joints())
      joints.push_back({{"name", j.name},
                        {"type", j.type == JointType::prismatic    ? "prismatic"
                                 : j.type == JointType::continuous ? "continuous"
                                                                   : "revolute"},
                        {"lower", limit_value(j.lower)},
                        {"upper", limit_value(j.upper)},
                        {"max_velocity", j.max_velocity},
                        {"link", j.child_link}});
    std::vector<double> home(m.home().data(), m.home().data() + m.home().size());
    *out_json = duplicate(dump({{"name", m.name()}, {"dof", m.dof()}, {"joints", joints}, {"home", home}, {"notes", m.notes()}}));
    return VSK_OK;
  });
}

int vsk_robot_model_forward(const vsk_robot_model* model, const double* q, size_t q_count, double out_position[3],
                            double out_orientation_wxyz[4]) {
  return guarded([&]() -> int {
    VSK_REQUIRE(model);
    VSK_REQUIRE(out_position);
    VSK_REQUIRE(out_orientation_wxyz);
    auto v = configuration(model->model, q, q_count, "q");
    if (!v) return set_error(v.error());
    if (auto c = model->model.check(*v); !c) return set_error(c.error());
    const Pose p = model->model.forward(*v);
    for (int i = 0; i < 3; ++i) out_position[i] = p.position[i];
    out_orientation_wxyz[0] = p.orientation.w();
    out_orientation_wxyz[1] = p.orientation.x();
    out_orientation_wxyz[2] = p.orientation.y();
    out_orientation_wxyz[3] = p.orientation.z();
    return VSK_OK;
  });
}

int vsk_robot_model_jacobian(const vsk_robot_model* model, const double* q, size_t q_count, double* out_jacobian,
                             size_t out_count) {
  return guarded([&]() -> int {
    VSK_REQUIRE(model);
    VSK_REQUIRE(out_jacobian);
    const RobotModel& m = model->model;
    if (out_count != static_cast<std::size_t>(6 * m.dof()))
      return set_error(ErrorCode::invalid_argument, "out_count is " + std::to_string(out_count) + "; the Jacobian of '" +
                                                        m.name() + "' has 6 x " + std::to_string(m.dof()) + " values");
    auto v = configuration(m, q, q_count, "q");
    if (!v) return set_error(v.error());
    if (auto c = m.check(*v); !c) return set_error(c.error());
    const auto j = m.jacobian(*v);
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < m.dof(); ++c) out_jacobian[r * m.dof() + c] = j(r, c);
    return VSK_OK;
  });
}

int vsk_robot_model_inverse(const vsk_robot_model* model, const double position[3], const double orientation_wxyz[4],
                            const double* seed, size_t seed_count, const char* options_json, double* out_q,
                            size_t out_count) {
  return guarded([&]() -> int {
    VSK_REQUIRE(model);
    VSK_REQUIRE(position);
    VSK_REQUIRE(orientation_wxyz);
    VSK_REQUIRE(out_q);
    const RobotModel& m = model->model;
    if (out_count != static_cast<std::size_t>(m.dof()))
      return set_error(ErrorCode::invalid_argument, "out_count is " + std::to_string(out_count) + "; the robot '" +
                                                        m.name() + "' has " + std::to_string(m.dof()) + " joints");
    Eigen::VectorXd start = m.home();
    if (seed) {
      auto v = configuration(m, seed, seed_count, "seed");
      if (!v) return set_error(v.error());
      start = *v;
    }
    IkOptions o;
    auto read = parse_optional(options_json);
    if (!read) return set_error(read.error());
    if (*read) {
      auto r = jd::read([&]() -> Result<void> {
        read_members(**read, "$", "position_tolerance, orientation_tolerance, orientation, restarts, max_iterations, seed",
                     [&](const std::string& key, const json& v, const std::string& p) {
                       if (key == "position_tolerance") o.position_tolerance = jd::num_in(v, p, 1e-9, 1.0, "m");
                       else if (key == "orientation_tolerance") o.orientation_tolerance = jd::num_in(v, p, 1e-9, 3.2, "rad");
                       else if (key == "orientation") o.orientation = jd::boolean(v, p);
                       else if (key == "restarts") o.restarts = static_cast<int>(jd::num_in(v, p, 0, 1000));
                       else if (key == "max_iterations") o.max_iterations = static_cast<int>(jd::num_in(v, p, 1, 100000));
                       else if (key == "seed") o.seed = static_cast<std::uint64_t>(jd::num_in(v, p, 0, 9.0e15));
                       else return false;
                       return true;
                     });
        return ok();
      }, "IK options");
      if (!r) return set_error(r.error());
    }
    auto q = m.inverse(pose_from(position, orientation_wxyz), start, o);
    if (!q) return set_error(q.error());
    for (int i = 0; i < m.dof(); ++i) out_q[i] = (*q)[i];
    return VSK_OK;
  });
}

int vsk_arm_plan(char** out_path_json, const vsk_robot_model* model, const vsk_collision_world* world,
                 const char* request_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_path_json);
    *out_path_json = nullptr;
    VSK_REQUIRE(model);
    VSK_REQUIRE(world);
    VSK_REQUIRE(request_json);
    auto doc = jd::parse(request_json);
    if (!doc) return set_error(doc.error());
    const RobotModel& m = model->model;
    ArmPlannerOptions o;
    Eigen::VectorXd start = m.home();
    std::optional<Eigen::VectorXd> goal;
    std::optional<Pose> goal_pose;
    bool cartesian = false;
    auto configuration = [&](const json& v, const std::string& p) {
      const json& a = jd::array(v, p);
      if (a.size() != static_cast<std::size_t>(m.dof()))
        jd::fail(p, "expected " + std::to_string(m.dof()) + " joint values, got " + std::to_string(a.size()));
      Eigen::VectorXd q(m.dof());
      for (int i = 0; i < m.dof(); ++i) q[i] = jd::num(a[static_cast<std::size_t>(i)], jd::element_path(p, static_cast<std::size_t>(i)));
      return q;
    };
    auto read = jd::read([&]() -> Result<void> {
      read_members(*doc, "$", "start, goal, goal_pose, cartesian, mount, timeout_seconds, seed, gripper_opening",
                   [&](const std::string& key, const json& v, const std::string& p) {
                     if (key == "start") start = configuration(v, p);
                     else if (key == "goal") goal = configuration(v, p);
                     else if (key == "goal_pose") goal_pose = jd::pose_from(v, p);
                     else if (key == "cartesian") cartesian = jd::boolean(v, p);
                     else if (key == "mount") {
                       const Pose mount = jd::pose_from(v, p);
                       o.mount = Eigen::Translation3d(mount.position) * mount.orientation.normalized();
                     }
                     else if (key == "timeout_seconds") o.timeout_seconds = jd::num_in(v, p, 1e-3, 600.0, "s");
                     else if (key == "seed") o.seed = static_cast<std::uint64_t>(jd::num_in(v, p, 0, 9.0e15));
                     else if (key == "gripper_opening") o.gripper_opening = jd::num_in(v, p, 0.0, 1.0);
                     else return false;
                     return true;
                   });
      if (goal.has_value() == goal_pose.has_value()) jd::fail("$", "give exactly one of \"goal\" (joints) and \"goal_pose\"");
      if (cartesian && !goal_pose) jd::fail("$.cartesian", "a Cartesian segment needs \"goal_pose\"");
      return ok();
    }, "arm plan request");
    if (!read) return set_error(read.error());
    auto planner = ArmPlanner::create(m, *world->world, o);
    if (!planner) return set_error(planner.error());
    auto path = cartesian ? planner->cartesian(start, *goal_pose)
                : goal_pose ? planner->plan_to_pose(start, *goal_pose)
                            : planner->plan(start, *goal);
    if (!path) return set_error(path.error());
    json joints = json::array(), tool = json::array();
    for (const auto& q : path->joints) joints.push_back(std::vector<double>(q.data(), q.data() + q.size()));
    for (const auto& p : path->tool) tool.push_back(jd::pose_to_value(p));
    *out_path_json = duplicate(dump({{"joints", joints}, {"tool", tool}}));
    return VSK_OK;
  });
}

}  // extern "C"
