// Motion: the collision world, the OMPL motion planner, time
// parametrisation and the safety envelope, for a Python host's own stack.
// Planners and envelopes borrow their world: keep_alive ties the objects.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"
#include "vireskill/motion/arm_planner.hpp"
#include "vireskill/motion/collision_world.hpp"
#include "vireskill/motion/motion_planner.hpp"
#include "vireskill/motion/robot_model.hpp"
#include "vireskill/motion/safety_envelope.hpp"
#include "vireskill/motion/time_parametrisation.hpp"

namespace vireskill::python {

void define_motion(py::module_& m) {
  py::class_<MotionLimits>(m, "MotionLimits", "Speed and acceleration limits of the tool centre point.")
      .def(py::init<>())
      .def_readwrite("max_linear_speed", &MotionLimits::max_linear_speed,
                     "The tool centre point's speed limit in m/s, finite and > 0 (default 0.5).")
      .def_readwrite("max_angular_speed", &MotionLimits::max_angular_speed,
                     "The angular speed limit in rad/s, finite and > 0 (default 1.5).")
      .def_readwrite("max_linear_acceleration", &MotionLimits::max_linear_acceleration,
                     "The linear acceleration limit in m/s^2, finite and > 0 (default 1.0).")
      .def_readwrite("max_angular_acceleration", &MotionLimits::max_angular_acceleration,
                     "The angular acceleration limit in rad/s^2, finite and > 0 (default 3.0).");

  py::class_<CollisionWorld, std::shared_ptr<CollisionWorld>>(m, "CollisionWorld",
                                                             "Obstacles for planning (FCL). Not thread-safe while changed.")
      .def(py::init([](const Aabb& workspace, std::optional<double> table_height, double safety_margin, double voxel_size) {
             CollisionWorldOptions o;
             o.workspace = workspace;
             o.table_height = table_height;
             o.safety_margin = safety_margin;
             o.voxel_size = voxel_size;
             return std::make_shared<CollisionWorld>(unwrap(CollisionWorld::create(o)));
           }),
           py::arg("workspace"), py::arg("table_height") = std::nullopt, py::arg("safety_margin") = 0.005,
           py::arg("voxel_size") = 0.01)
      .def("add_box", [](CollisionWorld& w, const std::string& name, const Aabb& box) { unwrap(w.add_box(name, box)); },
           py::arg("name"), py::arg("box"),
           "Adds a named box obstacle (an Aabb in metres). InvalidArgumentError for an empty name, an invalid box or\n"
           "a name already used.")
      .def("add_object", [](CollisionWorld& w, const ObjectObservation& o) { unwrap(w.add_object(o)); }, py::arg("object"),
           "Adds an observed object as its AABB, under its name. InvalidArgumentError as add_box.")
      .def("remove", [](CollisionWorld& w, const std::string& name) { unwrap(w.remove(name)); }, py::arg("name"),
           "Removes the named entity. NotFoundError when no entity has that name.")
      .def("allow_contact", [](CollisionWorld& w, const std::string& name) { unwrap(w.allow_contact(name)); }, py::arg("name"),
           "Contacts with the named entity are ignored by every query from now on (e.g. the object to grasp). "
           "NotFoundError for an unknown name.")
      .def("__contains__", [](const CollisionWorld& w, const std::string& name) { return w.contains(name); })
      .def_property_readonly("entity_names", &CollisionWorld::entity_names,
                             "The scene entities' names (the table and the held object included), in insertion "
                             "order.")
      .def("first_collision",
           [](const CollisionWorld& w, const Pose& tcp, double opening) { return w.first_collision(tcp, opening); },
           py::arg("tcp"), py::arg("opening") = 1.0, "The first entity the gripper touches at `tcp`, or None.");

  py::class_<MotionPlanner, std::shared_ptr<MotionPlanner>>(m, "MotionPlanner",
                                                           "Collision-free paths through waypoints (OMPL over FCL).")
      .def(py::init([](const CollisionWorld& world, const std::string& planner, double time_budget, std::uint64_t seed,
                       bool simplify) {
             MotionPlannerOptions o;
             o.planner = planner;
             o.time_budget = time_budget;
             o.seed = seed;
             o.simplify = simplify;
             return std::make_shared<MotionPlanner>(unwrap(MotionPlanner::create(world, o)));
           }),
           py::arg("world"), py::arg("planner") = "RRTConnect", py::arg("time_budget") = 1.0, py::arg("seed") = 1,
           py::arg("simplify") = true, py::keep_alive<1, 2>())
      .def("plan",
           [](const MotionPlanner& p, const Trajectory& waypoints, const Cancel* cancel) {
             return unwrap(interruptible(cancel, [&](std::stop_token stop) {
               CallControl c;
               c.stop = stop;
               return p.plan(waypoints, c);
             }));
           },
           py::arg("waypoints"), py::arg("cancel") = nullptr,
           "Detours inserted around obstacles; every waypoint kept (the first is the current pose). Untimed.");

  m.def("time_parametrise",
        [](const Trajectory& path, const MotionLimits& limits, double limit_fraction) {
          TimeParametrisationOptions o;
          o.limits = limits;
          o.limit_fraction = limit_fraction;
          return unwrap(time_parametrise(path, o));
        },
        py::arg("path"), py::arg("limits") = MotionLimits{}, py::arg("limit_fraction") = 0.95,
        "Samples and times a path under the limits (time_from_start set; first sample at t = 0).");

  py::class_<EnvelopeViolation>(m, "EnvelopeViolation", "Why a trajectory was refused: the waypoint, the rule, the numbers.")
      .def_readonly("waypoint", &EnvelopeViolation::waypoint, "The index (0-based) of the first offending waypoint.")
      .def_readonly("rule", &EnvelopeViolation::rule,
                    "The rule it breaks: 'non_finite', 'time', 'orientation', 'gripper', 'speed_scale', 'workspace', "
                    "'table', 'jump', 'linear_speed', 'angular_speed', 'collision', 'linear_acceleration' or "
                    "'angular_acceleration'.")
      .def_readonly("detail", &EnvelopeViolation::detail, "The numbers that break it, human-readable.")
      .def("__repr__", [](const EnvelopeViolation& v) {
        return "EnvelopeViolation(waypoint " + std::to_string(v.waypoint) + ", " + v.rule + ": " + v.detail + ")";
      });
  py::class_<SafetyEnvelope, std::shared_ptr<SafetyEnvelope>>(m, "SafetyEnvelope",
                                                             "The last check before a trajectory reaches the robot.")
      .def(py::init([](const Aabb& workspace, std::optional<double> table_height, const MotionLimits& limits,
                       double max_step_distance, const CollisionWorld* world) {
             SafetyEnvelopeConfig c;
             c.workspace = workspace;
             c.table_height = table_height;
             c.limits = limits;
             c.max_step_distance = max_step_distance;
             return std::make_shared<SafetyEnvelope>(unwrap(SafetyEnvelope::create(c, world)));
           }),
           py::arg("workspace"), py::arg("table_height") = std::nullopt, py::arg("limits") = MotionLimits{},
           py::arg("max_step_distance") = 0.05, py::arg("world") = nullptr, py::keep_alive<1, 6>())
      .def("first_violation", &SafetyEnvelope::first_violation, py::arg("trajectory"),
           "None when the trajectory passes, else the first EnvelopeViolation.")
      .def("validate", [](const SafetyEnvelope& e, const Trajectory& t) { unwrap(e.validate(t)); }, py::arg("trajectory"),
           "Raises PlanningError (envelope_violation) naming the waypoint and rule.");
  py::class_<RobotModel, std::shared_ptr<RobotModel>>(
      m, "RobotModel",
      "An arm as a serial chain: joints with limits, capsule links, a tool centre point (TCP). Poses are in\n"
      "the chain's base frame; metres and radians. Immutable and thread-safe. RobotModel.panda() is the\n"
      "built-in Franka Panda; RobotModel.from_urdf(path, base_link, tip_link) loads any arm.")
      .def_static("panda", [] { return std::make_shared<RobotModel>(RobotModel::panda()); },
                  "The Franka Emika Panda with its hand (published kinematics and limits; home = robosuite's "
                  "start pose, LIBERO's).")
      .def_static(
          "from_urdf",
          [](const std::string& path, const std::string& base_link, const std::string& tip_link, const Pose& tool) {
            return std::make_shared<RobotModel>(unwrap(RobotModel::from_urdf_file(path, base_link, tip_link, tool)));
          },
          py::arg("path"), py::arg("base_link"), py::arg("tip_link"), py::arg("tool") = Pose{},
          "The chain from base_link to tip_link of a URDF file; `tool` is the TCP in the tip link's frame.\n"
          "Raises DataError (does not parse), NotFoundError (no such file, link or chain) or\n"
          "InvalidArgumentError (a revolute or prismatic joint without limits), naming the file and element.")
      .def_static(
          "from_urdf_string",
          [](const std::string& urdf, const std::string& base_link, const std::string& tip_link, const Pose& tool) {
            return std::make_shared<RobotModel>(unwrap(RobotModel::from_urdf_string(urdf, base_link, tip_link, tool)));
          },
          py::arg("urdf"), py::arg("base_link"), py::arg("tip_link"), py::arg("tool") = Pose{},
          "As from_urdf, from the URDF's text.")
      .def_property_readonly("name", &RobotModel::name, "The robot's name (the URDF's <robot name>).")
      .def_property_readonly("dof", &RobotModel::dof, "The number of moving joints.")
      .def_property_readonly("joint_names", &RobotModel::joint_names, "The moving joints' names, base to tip.")
      .def_property_readonly("lower_limits", &RobotModel::lower_limits, "Each joint's lower limit (rad or m; -inf: continuous).")
      .def_property_readonly("upper_limits", &RobotModel::upper_limits, "Each joint's upper limit (rad or m; +inf: continuous).")
      .def_property_readonly("velocity_limits", &RobotModel::velocity_limits, "Each joint's speed limit (rad/s or m/s).")
      .def_property_readonly("home", [](const RobotModel& r) { return Eigen::VectorXd(r.home()); },
                             "The configuration a world starts the arm in.")
      .def_property_readonly("notes", &RobotModel::notes, "What loading left out (mesh collision elements).")
      .def("forward", [](const RobotModel& r, const Eigen::VectorXd& q) {
             unwrap(r.check(q));
             return r.forward(q);
           },
           py::arg("q"), "The TCP's Pose in the base frame at configuration q (dof values within the limits).")
      .def("jacobian", [](const RobotModel& r, const Eigen::VectorXd& q) {
             unwrap(r.check(q));
             return Eigen::MatrixXd(r.jacobian(q));
           },
           py::arg("q"), "The TCP's geometric Jacobian in the base frame: a (6, dof) array, linear rows first.")
      .def(
          "inverse",
          [](const RobotModel& r, const Pose& target, std::optional<Eigen::VectorXd> seed, double position_tolerance,
             double orientation_tolerance, bool orientation, int restarts, std::uint64_t random_seed) {
            IkOptions o;
            o.position_tolerance = position_tolerance;
            o.orientation_tolerance = orientation_tolerance;
            o.orientation = orientation;
            o.restarts = restarts;
            o.seed = random_seed;
            return unwrap(r.inverse(target, seed ? *seed : r.home(), o));
          },
          py::arg("target"), py::arg("seed") = std::nullopt, py::arg("position_tolerance") = 1e-3,
          py::arg("orientation_tolerance") = 1e-2, py::arg("orientation") = true, py::arg("restarts") = 20,
          py::arg("random_seed") = 0,
          "A configuration within the limits putting the TCP at `target` (base frame), from `seed` (default:\n"
          "home). Tolerances in m and rad; orientation=False solves the position only. Raises PlanningError\n"
          "('unreachable: ...', code out_of_workspace) when no attempt converges.")
      .def("check", [](const RobotModel& r, const Eigen::VectorXd& q) { unwrap(r.check(q)); }, py::arg("q"),
           "Raises InvalidArgumentError (wrong size, not finite) or InvalidArgumentError with code\n"
           "out_of_range naming the joint outside its limits.")
      .def("self_collision", &RobotModel::self_collision, py::arg("q"),
           "The first pair of link names whose shapes overlap at q (neighbours excepted), or None.");
  py::class_<ArmPlanner, std::shared_ptr<ArmPlanner>>(
      m, "ArmPlanner",
      "Arm-aware motion: joint-space plans (OMPL RRTConnect) with every link of a RobotModel, the gripper and\n"
      "self-collision checked against a CollisionWorld; Cartesian segments through IK. Tool poses are world\n"
      "poses in the waypoint convention (identity = fingers down); `mount` places the base. Keeps the robot\n"
      "and the world alive. One thread at a time.")
      .def(py::init([](std::shared_ptr<RobotModel> robot, std::shared_ptr<CollisionWorld> world, const Pose& mount,
                       double timeout_seconds, double gripper_opening, std::uint64_t seed) {
             ArmPlannerOptions o;
             o.mount = Eigen::Translation3d(mount.position) * mount.orientation.normalized();
             o.timeout_seconds = timeout_seconds;
             o.gripper_opening = gripper_opening;
             o.seed = seed;
             auto planner = unwrap(ArmPlanner::create(*robot, *world, o));
             // The planner borrows both: its deleter keeps them alive.
             return std::shared_ptr<ArmPlanner>(new ArmPlanner(std::move(planner)),
                                                [robot, world](ArmPlanner* p) { delete p; });
           }),
           py::arg("robot"), py::arg("world"), py::arg("mount") = Pose{}, py::arg("timeout_seconds") = 1.0,
           py::arg("gripper_opening") = 1.0, py::arg("seed") = 0,
           "timeout_seconds per plan (> 0); gripper_opening in [0, 1]; seed: the same seed gives the same path.")
      .def("collision", &ArmPlanner::collision, py::arg("q"),
           "What is wrong at configuration q ('link3 touches 'shelf'', 'link5 touches link7', a joint outside its\n"
           "limits), or None when it is free.")
      .def("tool_pose", &ArmPlanner::tool_pose, py::arg("q"), "The tool's world pose (waypoint convention) at q.")
      .def(
          "plan",
          [](const ArmPlanner& p, const Eigen::VectorXd& start, const Eigen::VectorXd& goal) {
            auto path = unwrap(without_gil([&] { return p.plan(start, goal); }));
            return py::make_tuple(path.joints, path.tool);
          },
          py::arg("start"), py::arg("goal"),
          "(joints, tool poses): a collision-free joint path from start to goal. InvalidArgumentError naming what\n"
          "the start or goal touches; PlanningError (no_path) when none is found in time.")
      .def(
          "plan_to_pose",
          [](const ArmPlanner& p, const Eigen::VectorXd& start, const Pose& tool) {
            auto path = unwrap(without_gil([&] { return p.plan_to_pose(start, tool); }));
            return py::make_tuple(path.joints, path.tool);
          },
          py::arg("start"), py::arg("tool"), "(joints, tool poses) to a tool pose (its free IK solution nearest start).")
      .def(
          "cartesian",
          [](const ArmPlanner& p, const Eigen::VectorXd& start, const Pose& tool) {
            auto path = unwrap(without_gil([&] { return p.cartesian(start, tool); }));
            return py::make_tuple(path.joints, path.tool);
          },
          py::arg("start"), py::arg("tool"),
          "(joints, tool poses) along the straight tool line to `tool`, through IK every 5 mm. PlanningError naming\n"
          "the sample when the arm would jump or collide, or a sample is unreachable.");
}

}  // namespace vireskill::python
