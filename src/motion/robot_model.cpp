// RobotModel: chain kinematics, damped-least-squares IK, self-collision
// (FCL primitives), and the built-in Panda. URDF loading is in
// robot_model_urdf.cpp.
#include "vireskill/motion/robot_model.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <set>

#include "motion/pose_math.hpp"

namespace vireskill {
namespace {

using motion_detail::rotation_vector;
using motion_detail::to_isometry;

constexpr double kPi = 3.14159265358979323846;

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string describe_pose(const Pose& p) {
  return "(" + fmt(p.position.x()) + ", " + fmt(p.position.y()) + ", " + fmt(p.position.z()) + ") m, quaternion (" +
         fmt(p.orientation.w()) + ", " + fmt(p.orientation.x()) + ", " + fmt(p.orientation.y()) + ", " +
         fmt(p.orientation.z()) + ")";
}

Eigen::Isometry3d joint_motion(const RobotJoint& j, double q) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  if (j.type == JointType::prismatic) m.translation() = j.axis * q;
  else m.linear() = Eigen::AngleAxisd(q, j.axis).toRotationMatrix();
  return m;
}

/// An FCL shape and its pose in the link frame.
struct FclShape {
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  Eigen::Isometry3d in_link = Eigen::Isometry3d::Identity();
};

FclShape to_fcl(const CollisionShape& s) {
  FclShape out;
  switch (s.kind) {
    case CollisionShape::Kind::sphere:
      out.geometry = std::make_shared<fcl::Sphered>(s.radius);
      out.in_link.translation() = s.a;
      break;
    case CollisionShape::Kind::box:
      out.geometry = std::make_shared<fcl::Boxd>(2.0 * s.half_extents);
      out.in_link.linear() = s.orientation.normalized().toRotationMatrix();
      out.in_link.translation() = s.a;
      break;
    case CollisionShape::Kind::capsule: {
      const Eigen::Vector3d d = s.b - s.a;
      const double length = d.norm();
      out.geometry = std::make_shared<fcl::Capsuled>(s.radius, length);
      out.in_link.translation() = 0.5 * (s.a + s.b);
      if (length > 1e-12)  // FCL's capsule lies along its z axis
        out.in_link.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d / length).toRotationMatrix();
      break;
    }
  }
  return out;
}

bool overlap(const std::vector<FclShape>& a, const Eigen::Isometry3d& ta, const std::vector<FclShape>& b,
             const Eigen::Isometry3d& tb) {
  for (const auto& x : a)
    for (const auto& y : b) {
      // The geometry-level query: it writes nothing into the shared shapes
      // (a CollisionObject would recompute their local boxes), so one model
      // serves threads at once.
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      if (fcl::collide(x.geometry.get(), Eigen::Isometry3d(ta * x.in_link), y.geometry.get(),
                       Eigen::Isometry3d(tb * y.in_link), request, result) > 0)
        return true;
    }
  return false;
}

std::vector<std::vector<FclShape>> fcl_shapes(const std::vector<CollisionShape>& base, const std::vector<RobotJoint>& joints) {
  std::vector<std::vector<FclShape>> out(joints.size() + 1);
  for (const auto& s : base) out[0].push_back(to_fcl(s));
  for (std::size_t i = 0; i < joints.size(); ++i)
    for (const auto& s : joints[i].shapes) out[i + 1].push_back(to_fcl(s));
  return out;
}

double random_in(std::mt19937_64& rng, double lo, double hi) {
  if (!std::isfinite(lo)) lo = -kPi;
  if (!std::isfinite(hi)) hi = kPi;
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

Result<void> check_shape(const CollisionShape& s, const std::string& where) {
  const bool finite = s.a.allFinite() && s.b.allFinite() && std::isfinite(s.radius) &&
                      s.orientation.coeffs().allFinite() && s.half_extents.allFinite();
  if (!finite) return make_error(ErrorCode::invalid_argument, where + ": a collision shape with a non-finite value");
  if (s.kind != CollisionShape::Kind::box && s.radius <= 0)
    return make_error(ErrorCode::invalid_argument, where + ": a collision shape's radius must be > 0");
  if (s.kind == CollisionShape::Kind::box && (s.half_extents.array() <= 0).any())
    return make_error(ErrorCode::invalid_argument, where + ": a collision box's half extents must be > 0");
  return ok();
}

}  // namespace

struct RobotModel::CollisionGeometry {
  std::vector<std::vector<FclShape>> shapes;  // index 0: the base, i + 1: joint i's link
};

Result<RobotModel> RobotModel::from_chain(std::string name, std::vector<RobotJoint> joints, Pose tool,
                                          std::vector<CollisionShape> base_shapes) {
  if (joints.empty()) return make_error(ErrorCode::invalid_argument, "robot '" + name + "': the chain has no moving joint");
  std::set<std::string> names;
  for (auto& j : joints) {
    const std::string where = "robot '" + name + "', joint '" + j.name + "'";
    if (j.name.empty()) return make_error(ErrorCode::invalid_argument, "robot '" + name + "': a joint without a name");
    if (!names.insert(j.name).second) return make_error(ErrorCode::invalid_argument, where + ": given twice");
    if (!j.origin.is_finite() || j.origin.orientation.norm() < 1e-9)
      return make_error(ErrorCode::invalid_argument, where + ": its origin is not a finite pose");
    j.origin.orientation.normalize();
    if (!j.axis.allFinite() || j.axis.norm() < 1e-9) return make_error(ErrorCode::invalid_argument, where + ": a zero axis");
    j.axis.normalize();
    if (j.type == JointType::continuous) {
      j.lower = -std::numeric_limits<double>::infinity();
      j.upper = std::numeric_limits<double>::infinity();
    } else if (!std::isfinite(j.lower) || !std::isfinite(j.upper) || j.lower > j.upper) {
      return make_error(ErrorCode::invalid_argument, where + ": limits [" + fmt(j.lower) + ", " + fmt(j.upper) +
                                                         "] are not a finite range with lower <= upper");
    }
    if (!(j.max_velocity > 0) || !std::isfinite(j.max_velocity))
      return make_error(ErrorCode::invalid_argument, where + ": its velocity limit must be > 0");
    if (j.child_link.empty()) j.child_link = j.name + "_link";
    for (const auto& s : j.shapes)
      if (auto c = check_shape(s, where); !c) return c.error();
  }
  for (const auto& s : base_shapes)
    if (auto c = check_shape(s, "robot '" + name + "', base"); !c) return c.error();
  if (!tool.is_finite() || tool.orientation.norm() < 1e-9)
    return make_error(ErrorCode::invalid_argument, "robot '" + name + "': the tool pose is not finite");
  tool.orientation.normalize();
  RobotModel m;
  m.name_ = std::move(name);
  m.joints_ = std::move(joints);
  m.tool_ = tool;
  m.base_shapes_ = std::move(base_shapes);
  m.finish();
  return m;
}

void RobotModel::finish() {
  const int n = dof();
  home_.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& j = joints_[static_cast<std::size_t>(i)];
    home_[i] = j.type == JointType::continuous ? 0.0 : 0.5 * (j.lower + j.upper);
  }
  // Self-collision skips neighbours and the pairs whose shapes overlap at
  // every sampled configuration (links that meet at a joint): checking them
  // would report a collision everywhere.
  auto geometry = std::make_shared<CollisionGeometry>();
  geometry->shapes = fcl_shapes(base_shapes_, joints_);
  geometry_ = geometry;
  const auto& shapes = geometry->shapes;
  std::mt19937_64 rng(0x5e1f);
  std::vector<Eigen::VectorXd> samples{home_};
  for (int k = 0; k < 64; ++k) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) q[i] = random_in(rng, joints_[static_cast<std::size_t>(i)].lower, joints_[static_cast<std::size_t>(i)].upper);
    samples.push_back(q);
  }
  std::vector<std::vector<Eigen::Isometry3d>> frames;
  for (const auto& q : samples) {
    auto f = link_frames(q);
    f.pop_back();  // the TCP
    f.insert(f.begin(), Eigen::Isometry3d::Identity());  // the base
    frames.push_back(std::move(f));
  }
  checked_pairs_.clear();
  for (int a = 0; a <= n; ++a)
    for (int b = a + 2; b <= n; ++b) {
      if (shapes[static_cast<std::size_t>(a)].empty() || shapes[static_cast<std::size_t>(b)].empty()) continue;
      bool always = true;
      for (const auto& f : frames)
        if (!overlap(shapes[static_cast<std::size_t>(a)], f[static_cast<std::size_t>(a)], shapes[static_cast<std::size_t>(b)],
                     f[static_cast<std::size_t>(b)])) {
          always = false;
          break;
        }
      if (!always) checked_pairs_.emplace_back(a - 1, b - 1);
    }
}

std::vector<std::string> RobotModel::joint_names() const {
  std::vector<std::string> out;
  for (const auto& j : joints_) out.push_back(j.name);
  return out;
}

Eigen::VectorXd RobotModel::lower_limits() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = joints_[static_cast<std::size_t>(i)].lower;
  return v;
}

Eigen::VectorXd RobotModel::upper_limits() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = joints_[static_cast<std::size_t>(i)].upper;
  return v;
}

Eigen::VectorXd RobotModel::velocity_limits() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = joints_[static_cast<std::size_t>(i)].max_velocity;
  return v;
}

Result<void> RobotModel::set_home(const Eigen::VectorXd& q) {
  if (auto c = check(q); !c) return c;
  home_ = q;
  return ok();
}

Result<void> RobotModel::check(const Eigen::VectorXd& q) const {
  if (q.size() != dof())
    return make_error(ErrorCode::invalid_argument, "robot '" + name_ + "' has " + std::to_string(dof()) +
                                                       " joints; got a configuration of " + std::to_string(q.size()));
  if (!q.allFinite()) return make_error(ErrorCode::invalid_argument, "robot '" + name_ + "': a non-finite joint value");
  for (int i = 0; i < dof(); ++i) {
    const auto& j = joints_[static_cast<std::size_t>(i)];
    if (q[i] < j.lower - 1e-9 || q[i] > j.upper + 1e-9)
      return make_error(ErrorCode::out_of_range, "robot '" + name_ + "', joint '" + j.name + "': " + fmt(q[i]) +
                                                     " is outside [" + fmt(j.lower) + ", " + fmt(j.upper) + "]");
  }
  return ok();
}

bool RobotModel::within_limits(const Eigen::VectorXd& q, double tolerance) const {
  if (q.size() != dof() || !q.allFinite()) return false;
  for (int i = 0; i < dof(); ++i) {
    const auto& j = joints_[static_cast<std::size_t>(i)];
    if (q[i] < j.lower - tolerance || q[i] > j.upper + tolerance) return false;
  }
  return true;
}

Eigen::VectorXd RobotModel::clamp(const Eigen::VectorXd& q) const {
  Eigen::VectorXd out = q;
  for (int i = 0; i < dof() && i < q.size(); ++i)
    out[i] = std::clamp(q[i], joints_[static_cast<std::size_t>(i)].lower, joints_[static_cast<std::size_t>(i)].upper);
  return out;
}

std::vector<Eigen::Isometry3d> RobotModel::link_frames(const Eigen::VectorXd& q) const {
  std::vector<Eigen::Isometry3d> out;
  out.reserve(joints_.size() + 1);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    t = t * to_isometry(joints_[i].origin) * joint_motion(joints_[i], q[static_cast<Eigen::Index>(i)]);
    out.push_back(t);
  }
  out.push_back(t * to_isometry(tool_));
  return out;
}

Pose RobotModel::forward(const Eigen::VectorXd& q) const {
  const Eigen::Isometry3d t = link_frames(q).back();
  Pose p;
  p.position = t.translation();
  p.orientation = Eigen::Quaterniond(t.linear()).normalized();
  return p;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> RobotModel::jacobian(const Eigen::VectorXd& q) const {
  Eigen::Matrix<double, 6, Eigen::Dynamic> j(6, dof());
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> axes, origins;
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    t = t * to_isometry(joints_[i].origin);  // the joint frame: its axis does not move with its own motion
    axes.push_back(t.linear() * joints_[i].axis);
    origins.push_back(t.translation());
    t = t * joint_motion(joints_[i], q[static_cast<Eigen::Index>(i)]);
  }
  const Eigen::Vector3d tcp = (t * to_isometry(tool_)).translation();
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    if (joints_[i].type == JointType::prismatic) {
      j.block<3, 1>(0, c) = axes[i];
      j.block<3, 1>(3, c).setZero();
    } else {
      j.block<3, 1>(0, c) = axes[i].cross(tcp - origins[i]);
      j.block<3, 1>(3, c) = axes[i];
    }
  }
  return j;
}

Result<Eigen::VectorXd> RobotModel::inverse(const Pose& target, const Eigen::VectorXd& seed, const IkOptions& o) const {
  if (!target.is_finite() || target.orientation.norm() < 1e-9)
    return make_error(ErrorCode::invalid_argument, "robot '" + name_ + "': an IK target with a non-finite value");
  if (seed.size() != dof() || !seed.allFinite())
    return make_error(ErrorCode::invalid_argument, "robot '" + name_ + "': the IK seed must have " +
                                                       std::to_string(dof()) + " finite values");
  if (!(o.position_tolerance > 0) || !(o.orientation_tolerance > 0) || o.max_iterations < 1 || o.restarts < 0 ||
      !(o.damping >= 0))
    return make_error(ErrorCode::invalid_argument, "IkOptions: tolerances must be > 0, max_iterations >= 1, restarts >= 0");
  const Eigen::Quaterniond goal = target.orientation.normalized();
  const int rows = o.orientation ? 6 : 3;
  const double lambda2 = o.damping * o.damping;
  std::mt19937_64 rng(o.seed ^ 0x9e3779b97f4a7c15ULL);
  double best_p = std::numeric_limits<double>::infinity(), best_r = best_p;
  Eigen::VectorXd q = clamp(seed);
  Eigen::Matrix<double, 6, 1> e;
  for (int attempt = 0; attempt <= o.restarts; ++attempt) {
    if (attempt > 0)
      for (int i = 0; i < dof(); ++i)
        q[i] = random_in(rng, joints_[static_cast<std::size_t>(i)].lower, joints_[static_cast<std::size_t>(i)].upper);
    double attempt_best = std::numeric_limits<double>::infinity();
    int stalled = 0;
    for (int it = 0; it < o.max_iterations; ++it) {
      const Pose at = forward(q);
      e.head<3>() = target.position - at.position;
      e.tail<3>() = o.orientation ? rotation_vector(at.orientation, goal) : Eigen::Vector3d::Zero();
      const double ep = e.head<3>().norm(), er = e.tail<3>().norm();
      if (ep < best_p || (ep <= o.position_tolerance && er < best_r)) best_p = ep, best_r = er;
      if (ep <= o.position_tolerance && er <= o.orientation_tolerance) return q;
      // A start stuck against a joint limit (or in a local minimum) is given up
      // early: a fresh random start is cheaper than more steps that do not help.
      const double total = ep + 0.1 * er;
      if (total < 0.99 * attempt_best) attempt_best = total, stalled = 0;
      else if (++stalled >= 12) break;
      const Eigen::MatrixXd jac = jacobian(q).topRows(rows);
      // Damped least squares: dq = J^T (J J^T + lambda^2 I)^-1 e.
      Eigen::MatrixXd a = jac * jac.transpose();
      a.diagonal().array() += lambda2;
      Eigen::VectorXd dq = jac.transpose() * a.ldlt().solve(e.head(rows));
      const double largest = dq.cwiseAbs().maxCoeff();
      if (largest > 0.4) dq *= 0.4 / largest;  // small steps: the linearisation holds
      q = clamp(q + dq);
    }
  }
  return make_error(ErrorCode::out_of_workspace,
                    "unreachable: robot '" + name_ + "' cannot put its tool at " + describe_pose(target) +
                        " within its joint limits (closest: " + fmt(1000 * best_p) + " mm" +
                        (o.orientation ? ", " + fmt(best_r) + " rad" : std::string()) + " off, after " +
                        std::to_string(o.restarts + 1) + " attempts)");
}

std::optional<std::pair<std::string, std::string>> RobotModel::self_collision(const Eigen::VectorXd& q) const {
  if (q.size() != dof() || checked_pairs_.empty()) return std::nullopt;
  const auto& shapes = geometry_->shapes;
  auto frames = link_frames(q);
  frames.pop_back();
  frames.insert(frames.begin(), Eigen::Isometry3d::Identity());
  auto link_name = [&](int i) { return i < 0 ? std::string("base") : joints_[static_cast<std::size_t>(i)].child_link; };
  for (const auto& [a, b] : checked_pairs_)
    if (overlap(shapes[static_cast<std::size_t>(a + 1)], frames[static_cast<std::size_t>(a + 1)],
                shapes[static_cast<std::size_t>(b + 1)], frames[static_cast<std::size_t>(b + 1)]))
      return std::pair{link_name(a), link_name(b)};
  return std::nullopt;
}

RobotModel RobotModel::panda() {
  // docs/motion.md "The Panda", from the published chain (shared/robots/panda.md).
  auto quat = [](double w, double x, double y, double z) { return Eigen::Quaterniond(w, x, y, z).normalized(); };
  struct Row {
    const char* name;
    Eigen::Vector3d position;
    Eigen::Quaterniond orientation;
    double lower, upper, velocity;
  };
  const Row rows[] = {
      {"joint1", {0, 0, 0.333}, quat(1, 0, 0, 0), -2.8973, 2.8973, 2.175},
      {"joint2", {0, 0, 0}, quat(1, -1, 0, 0), -1.7628, 1.7628, 2.175},
      {"joint3", {0, -0.316, 0}, quat(1, 1, 0, 0), -2.8973, 2.8973, 2.175},
      {"joint4", {0.0825, 0, 0}, quat(1, 1, 0, 0), -3.0718, -0.0698, 2.175},
      {"joint5", {-0.0825, 0.384, 0}, quat(1, -1, 0, 0), -2.8973, 2.8973, 2.61},
      {"joint6", {0, 0, 0}, quat(1, 1, 0, 0), -0.0175, 3.7525, 2.61},
      {"joint7", {0.088, 0, 0}, quat(1, 1, 0, 0), -2.8973, 2.8973, 2.61},
  };
  std::vector<RobotJoint> joints;
  for (std::size_t i = 0; i < std::size(rows); ++i) {
    RobotJoint j;
    j.name = rows[i].name;
    j.origin.position = rows[i].position;
    j.origin.orientation = rows[i].orientation;
    j.lower = rows[i].lower;
    j.upper = rows[i].upper;
    j.max_velocity = rows[i].velocity;
    j.child_link = "link" + std::to_string(i + 1);
    joints.push_back(j);
  }
  auto capsule = [](Eigen::Vector3d a, Eigen::Vector3d b, double r) {
    CollisionShape s;
    s.kind = CollisionShape::Kind::capsule;
    s.a = a;
    s.b = b;
    s.radius = r;
    return s;
  };
  // Capsules around the arm's segments, in each link's frame (sized to enclose
  // the links; the self-collision test checks they only meet where links do).
  joints[0].shapes = {capsule({0, 0, -0.19}, {0, 0, -0.03}, 0.06)};    // the shoulder column
  joints[1].shapes = {capsule({0, 0, -0.05}, {0, -0.12, 0}, 0.06)};    // the shoulder
  joints[2].shapes = {capsule({0, 0, -0.19}, {0, 0, -0.06}, 0.055)};   // the upper arm
  joints[3].shapes = {capsule({0, 0, 0}, {-0.08, 0.08, 0}, 0.06)};     // the elbow
  joints[4].shapes = {capsule({0, 0, -0.30}, {0, 0, -0.12}, 0.05)};    // the forearm, thinner towards the wrist
  joints[5].shapes = {capsule({0, 0, -0.02}, {0.088, 0, 0}, 0.05)};    // the wrist
  // link7 carries the flange and the hand (0.107 along z, turned -45 degrees):
  // the hand as a capsule across the fingers' travel, the fingers below it.
  // The hand's capsule ends 4.6 cm above the TCP, where the hand's palm box
  // starts (MujocoEnvironment::gripper_model("panda")): 1 cm lower, it met a
  // basket's rim 7 cm beside a block the jaws were closing on.
  const Eigen::Quaterniond hand(Eigen::AngleAxisd(-kPi / 4, Eigen::Vector3d::UnitZ()));
  joints[6].shapes = {capsule({0, 0, 0.0}, {0, 0, 0.06}, 0.04),
                      capsule(hand * Eigen::Vector3d(0, -0.07, 0) + Eigen::Vector3d(0, 0, 0.13),
                              hand * Eigen::Vector3d(0, 0.07, 0) + Eigen::Vector3d(0, 0, 0.13), 0.035),
                      capsule({0, 0, 0.16}, {0, 0, 0.2}, 0.02)};
  std::vector<CollisionShape> base{capsule({-0.04, 0, 0.03}, {0, 0, 0.12}, 0.09)};
  Pose tool;  // the TCP: 0.107 flange + 0.1034 to the pads' centre, turned with the hand
  tool.position = {0, 0, 0.107 + 0.1034};
  tool.orientation = hand;
  auto m = from_chain("panda", std::move(joints), tool, std::move(base));
  RobotModel model = std::move(m).value();
  Eigen::VectorXd home(7);
  // LIBERO's MountedPanda start (its episodes' first state): the hand points
  // down 0.25 m above the base, clear of the bottles LIBERO stands near it.
  // (robosuite's own Panda starts at (0, pi/16, 0, -5 pi/6, 0, pi - 0.2, pi/4),
  // 0.09 m above the base: on LIBERO's tables, among the objects.)
  home << 0, -0.161037389, 0, -2.44459747, 0, 2.22675220, kPi / 4;
  (void)model.set_home(home);
  return model;
}

}  // namespace vireskill
