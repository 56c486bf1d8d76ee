// Small out-of-line pieces of the core value types.
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <cinttypes>
#include <cstdio>
#include <limits>

#include "vireskill/core/encoding.hpp"
#include "vireskill/core/geometry.hpp"
#include "vireskill/core/plan.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/trajectory.hpp"

namespace vireskill {
namespace {
constexpr std::array<std::pair<LmpKind, std::string_view>, 8> kLmpNames{{
    {LmpKind::planner, "planner"},
    {LmpKind::composer, "composer"},
    {LmpKind::parse_query_obj, "parse_query_obj"},
    {LmpKind::affordance, "get_affordance_map"},
    {LmpKind::avoidance, "get_avoidance_map"},
    {LmpKind::rotation, "get_rotation_map"},
    {LmpKind::velocity, "get_velocity_map"},
    {LmpKind::gripper, "get_gripper_map"},
}};

// FNV-1a, 64 bit: stable across platforms and runs (std::hash is not).
struct Fnv1a {
  std::uint64_t h = kFnv1a64Offset;
  void add(std::string_view s) {
    h = fnv1a64(s, h);
    h ^= 0xff;  // field separator, so ("ab","c") != ("a","bc")
    h *= kFnv1a64Prime;
  }
};
}  // namespace

std::string_view to_string(LmpKind kind) noexcept {
  for (const auto& [k, n] : kLmpNames)
    if (k == kind) return n;
  return "unknown";
}

std::optional<LmpKind> lmp_kind_from_string(std::string_view name) noexcept {
  for (const auto& [k, n] : kLmpNames)
    if (n == name) return k;
  return std::nullopt;
}

std::string Skill::content_hash() const {
  Fnv1a f;
  for (const auto& s : plan.steps) f.add(s.instruction);
  f.add("\x01code");
  for (const auto& [key, text] : code) {
    f.add(to_string(key.kind));
    f.add(key.query);
    f.add(text);
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, f.h);
  return buf;
}

Aabb Aabb::of(const std::vector<Eigen::Vector3d>& points) {
  Aabb box;
  box.min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  box.max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  for (const auto& p : points) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  return box;
}

std::string_view to_string(GripperAction a) noexcept {
  switch (a) {
    case GripperAction::none: return "none";
    case GripperAction::open: return "open";
    case GripperAction::close: return "close";
  }
  return "none";
}

std::string_view to_string(DiagnosisKind k) noexcept {
  switch (k) {
    case DiagnosisKind::execution_failure: return "execution_failure";
    case DiagnosisKind::logic_error: return "logic_error";
    case DiagnosisKind::code_error: return "code_error";
  }
  return "execution_failure";
}

namespace {
constexpr std::pair<FailureCause, std::string_view> kCauses[] = {
    {FailureCause::unknown, "unknown"},
    {FailureCause::grasp_missed, "grasp_missed"},
    {FailureCause::slipped, "slipped"},
    {FailureCause::placed_off_target, "placed_off_target"},
    {FailureCause::not_released, "not_released"},
    {FailureCause::collision, "collision"},
    {FailureCause::unreachable, "unreachable"},
    {FailureCause::articulation, "articulation"},
    {FailureCause::goal_unmet, "goal_unmet"},
    {FailureCause::code, "code"},
};
}  // namespace

std::string_view to_string(FailureCause c) noexcept {
  for (const auto& [v, n] : kCauses)
    if (v == c) return n;
  return "unknown";
}

std::optional<FailureCause> failure_cause_from_string(std::string_view name) noexcept {
  for (const auto& [v, n] : kCauses)
    if (n == name) return v;
  return std::nullopt;
}

Result<void> check_waypoints(const Trajectory& trajectory, const Aabb& workspace, std::string_view who) {
  for (std::size_t i = 0; i < trajectory.waypoints.size(); ++i) {
    const auto& w = trajectory.waypoints[i];
    const std::string at = std::string(who) + ": waypoint " + std::to_string(i) + ": ";
    if (!w.pose.is_finite() || !std::isfinite(w.gripper) || !std::isfinite(w.speed_scale))
      return make_error(ErrorCode::invalid_argument, at + "non-finite value");
    if (w.pose.orientation.norm() < 0.5) return make_error(ErrorCode::invalid_argument, at + "orientation is not a unit quaternion");
    if (w.gripper < 0.0 || w.gripper > 1.0) return make_error(ErrorCode::invalid_argument, at + "gripper must lie in [0, 1]");
    if (!(w.speed_scale > 0.0) || w.speed_scale > 1.0) return make_error(ErrorCode::invalid_argument, at + "speed_scale must lie in (0, 1]");
    if (!workspace.contains(w.pose.position)) return make_error(ErrorCode::out_of_workspace, at + "outside the workspace");
  }
  return {};
}

}  // namespace vireskill
