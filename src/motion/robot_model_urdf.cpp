// RobotModel from a URDF (urdfdom): the chain from a base link to a tip link.
// urdfdom reports what it refuses through console_bridge; that text is taken
// into our error (naming the file) instead of going to stderr.
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <fstream>
#include <mutex>
#include <sstream>

#include "motion/pose_math.hpp"
#include "vireskill/motion/robot_model.hpp"

namespace vireskill {
namespace {

/// console_bridge's messages while one parse runs (its handler is global: one parse at a time).
class CapturedMessages final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};

Eigen::Isometry3d isometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return t;
}

Pose pose_of(const Eigen::Isometry3d& t) {
  Pose p;
  p.position = t.translation();
  p.orientation = Eigen::Quaterniond(t.linear()).normalized();
  return p;
}

/// The link's box, sphere and cylinder collision elements in the frame `in`
/// (the link's pose in its moving parent's frame); meshes go to `notes`.
void add_shapes(const urdf::Link& link, const Eigen::Isometry3d& in, std::vector<CollisionShape>& out,
                std::vector<std::string>& notes) {
  std::vector<urdf::CollisionSharedPtr> collisions = link.collision_array;
  if (collisions.empty() && link.collision) collisions.push_back(link.collision);
  for (const auto& c : collisions) {
    if (!c || !c->geometry) continue;
    const Eigen::Isometry3d t = in * isometry(c->origin);
    CollisionShape s;
    switch (c->geometry->type) {
      case urdf::Geometry::SPHERE:
        s.kind = CollisionShape::Kind::sphere;
        s.a = t.translation();
        s.radius = static_cast<const urdf::Sphere&>(*c->geometry).radius;
        break;
      case urdf::Geometry::BOX: {
        const auto& d = static_cast<const urdf::Box&>(*c->geometry).dim;
        s.kind = CollisionShape::Kind::box;
        s.a = t.translation();
        s.orientation = Eigen::Quaterniond(t.linear());
        s.half_extents = 0.5 * Eigen::Vector3d(d.x, d.y, d.z);
        break;
      }
      case urdf::Geometry::CYLINDER: {  // checked as the capsule that encloses it
        const auto& cy = static_cast<const urdf::Cylinder&>(*c->geometry);
        s.kind = CollisionShape::Kind::capsule;
        s.radius = cy.radius;
        s.a = t * Eigen::Vector3d(0, 0, -0.5 * cy.length);
        s.b = t * Eigen::Vector3d(0, 0, 0.5 * cy.length);
        break;
      }
      default:
        notes.push_back("link '" + link.name + "': a mesh collision element was skipped (give a box, sphere or cylinder)");
        continue;
    }
    out.push_back(s);
  }
}

}  // namespace

Result<RobotModel> RobotModel::from_urdf_string(const std::string& urdf, const std::string& base_link,
                                                const std::string& tip_link, const Pose& tool, const std::string& source) {
  urdf::ModelInterfaceSharedPtr model;
  std::string messages;
  {
    static std::mutex parse_mutex;
    std::lock_guard lock(parse_mutex);
    CapturedMessages captured;
    console_bridge::useOutputHandler(&captured);
    try {
      model = urdf::parseURDF(urdf);
    } catch (const std::exception& e) {
      captured.messages += (captured.messages.empty() ? "" : "; ") + std::string(e.what());
    }
    console_bridge::restorePreviousOutputHandler();
    messages = captured.messages;
  }
  const std::string where = "URDF '" + source + "'";
  if (!model) {
    // urdfdom refuses a revolute or prismatic joint without <limit>: that is the caller's model, not its syntax.
    const bool limits = messages.find("does not specify limits") != std::string::npos ||
                        messages.find("no limit") != std::string::npos;
    return make_error(limits ? ErrorCode::invalid_argument : ErrorCode::parse_error,
                      where + " does not parse: " + (messages.empty() ? std::string("not a URDF document") : messages));
  }
  const auto base = model->getLink(base_link);
  if (!base) return make_error(ErrorCode::not_found, where + ": no link named '" + base_link + "' (the base)");
  const auto tip = model->getLink(tip_link);
  if (!tip) return make_error(ErrorCode::not_found, where + ": no link named '" + tip_link + "' (the tip)");

  // Walk up from the tip to the base.
  std::vector<urdf::JointConstSharedPtr> path;
  for (auto link = tip; link && link->name != base_link;) {
    if (!link->parent_joint)
      return make_error(ErrorCode::not_found,
                        where + ": no chain from '" + base_link + "' to '" + tip_link + "' (link '" + link->name +
                            "' is a root)");
    path.push_back(link->parent_joint);
    link = model->getLink(link->parent_joint->parent_link_name);
  }
  std::reverse(path.begin(), path.end());

  std::vector<RobotJoint> joints;
  std::vector<std::string> notes;
  std::vector<CollisionShape> base_shapes;
  add_shapes(*base, Eigen::Isometry3d::Identity(), base_shapes, notes);
  // Fixed joints fold into the next moving joint's origin (and the links they
  // carry into the frame of the moving link before them).
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();
  for (const auto& j : path) {
    const std::string element = where + ", joint '" + j->name + "'";
    const Eigen::Isometry3d origin = pending * isometry(j->parent_to_joint_origin_transform);
    const auto child = model->getLink(j->child_link_name);
    if (j->type == urdf::Joint::FIXED) {
      pending = origin;
      if (child) add_shapes(*child, pending, joints.empty() ? base_shapes : joints.back().shapes, notes);
      continue;
    }
    if (j->type == urdf::Joint::FLOATING || j->type == urdf::Joint::PLANAR || j->type == urdf::Joint::UNKNOWN)
      return make_error(ErrorCode::invalid_argument,
                        element + ": a floating, planar or unknown joint cannot be part of an arm's chain");
    RobotJoint rj;
    rj.name = j->name;
    rj.type = j->type == urdf::Joint::PRISMATIC ? JointType::prismatic
              : j->type == urdf::Joint::CONTINUOUS ? JointType::continuous
                                                   : JointType::revolute;
    rj.origin = pose_of(origin);
    rj.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
    if (rj.type != JointType::continuous) {
      if (!j->limits)
        return make_error(ErrorCode::invalid_argument, element + ": a revolute or prismatic joint needs <limit>");
      rj.lower = j->limits->lower;
      rj.upper = j->limits->upper;
    }
    rj.max_velocity = j->limits ? j->limits->velocity : 0.0;
    if (!(rj.max_velocity > 0))
      return make_error(ErrorCode::invalid_argument,
                        element + ": <limit velocity> must be > 0 (the planner times motion by it)");
    rj.child_link = j->child_link_name;
    if (child) add_shapes(*child, Eigen::Isometry3d::Identity(), rj.shapes, notes);
    joints.push_back(std::move(rj));
    pending = Eigen::Isometry3d::Identity();
  }
  if (joints.empty())
    return make_error(ErrorCode::invalid_argument,
                      where + ": the chain from '" + base_link + "' to '" + tip_link + "' has no moving joint");
  // Fixed links after the last moving one: the tool sits beyond them.
  const Pose tcp = pose_of(pending * motion_detail::to_isometry(tool));
  auto m = from_chain(model->getName().empty() ? source : model->getName(), std::move(joints), tcp, std::move(base_shapes));
  if (!m) return make_error(m.error().code, where + ": " + m.error().message);
  m->notes_ = std::move(notes);
  return m;
}

Result<RobotModel> RobotModel::from_urdf_file(const std::filesystem::path& path, const std::string& base_link,
                                              const std::string& tip_link, const Pose& tool) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::not_found, "cannot read the URDF '" + path.string() + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return from_urdf_string(text.str(), base_link, tip_link, tool, path.string());
}

}  // namespace vireskill
