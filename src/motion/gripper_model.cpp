#include "vireskill/motion/gripper_model.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "motion/pose_math.hpp"

namespace vireskill {

bool OrientedBox::valid() const {
  return pose.is_finite() && motion_detail::is_unit(pose.orientation) && half_extents.allFinite() &&
         (half_extents.array() > 0.0).all();
}

Aabb OrientedBox::bounds() const {
  // Half extent of a rotated box along world axes: |R| * h.
  const Eigen::Matrix3d r = pose.orientation.normalized().toRotationMatrix();
  const Eigen::Vector3d world_half = r.cwiseAbs() * half_extents;
  return {pose.position - world_half, pose.position + world_half};
}

Result<void> GripperModel::validate() const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!palm_half_extents.allFinite() || !(palm_half_extents.array() > 0.0).all())
    return make_error(ErrorCode::invalid_argument, "gripper palm_half_extents must be finite and > 0");
  if (!positive(finger_length)) return make_error(ErrorCode::invalid_argument, "gripper finger_length must be > 0");
  if (!positive(finger_thickness))
    return make_error(ErrorCode::invalid_argument, "gripper finger_thickness must be > 0");
  if (!positive(finger_depth)) return make_error(ErrorCode::invalid_argument, "gripper finger_depth must be > 0");
  if (!std::isfinite(tip_depth) || tip_depth < 0.0 || tip_depth >= finger_length)
    return make_error(ErrorCode::invalid_argument, "gripper tip_depth must be in [0, finger_length)");
  if (!std::isfinite(max_opening) || max_opening < 0.0)
    return make_error(ErrorCode::invalid_argument, "gripper max_opening must be finite and >= 0");
  return ok();
}

std::vector<OrientedBox> GripperModel::boxes(const Pose& tcp, double opening_min, double opening_max) const {
  double lo = std::clamp(std::min(opening_min, opening_max), 0.0, 1.0);
  double hi = std::clamp(std::max(opening_min, opening_max), 0.0, 1.0);
  if (!std::isfinite(lo)) lo = 0.0;  // clamp keeps NaN; a NaN opening is treated as the full sweep
  if (!std::isfinite(hi)) hi = 1.0;
  const double gap_lo = lo * max_opening;
  const double gap_hi = hi * max_opening;

  const Eigen::Isometry3d t = motion_detail::to_isometry(tcp);
  const auto place = [&](const Eigen::Vector3d& local_centre, const Eigen::Vector3d& half) {
    OrientedBox b;
    b.pose.position = t * local_centre;
    b.pose.orientation = tcp.orientation.normalized();
    b.half_extents = half;
    return b;
  };

  std::vector<OrientedBox> out;
  out.reserve(3);
  out.push_back(place({0.0, 0.0, finger_length - tip_depth + palm_half_extents.z()}, palm_half_extents));
  // One finger box covers every position of the finger's inner face between
  // gap_lo/2 and gap_hi/2, plus its thickness.
  const double inner_lo = gap_lo / 2.0;
  const double outer_hi = gap_hi / 2.0 + finger_thickness;
  const double centre_y = (inner_lo + outer_hi) / 2.0;
  const Eigen::Vector3d finger_half{finger_depth / 2.0, (outer_hi - inner_lo) / 2.0, finger_length / 2.0};
  const double finger_z = finger_length / 2.0 - tip_depth;
  out.push_back(place({0.0, -centre_y, finger_z}, finger_half));
  out.push_back(place({0.0, centre_y, finger_z}, finger_half));
  return out;
}

double GripperModel::reach_radius() const {
  const double finger_y = max_opening / 2.0 + finger_thickness;
  const Eigen::Vector3d palm_corner{palm_half_extents.x(), palm_half_extents.y(),
                                    finger_length - tip_depth + 2.0 * palm_half_extents.z()};
  const Eigen::Vector3d finger_corner{finger_depth / 2.0, finger_y, std::max(finger_length - tip_depth, tip_depth)};
  return std::max(palm_corner.norm(), finger_corner.norm());
}

}  // namespace vireskill
