#pragma once
// A tiny ray caster for perception tests: labelled axis-aligned boxes seen by
// a pinhole camera become a Frame with depth (mm), instance masks and the
// camera, exactly the channels an RGB-D camera with a segmenter gives.

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "vireskill/core/frame.hpp"
#include "vireskill/core/observation.hpp"

namespace reflect_test {

using namespace vireskill;

struct LabelledBox {
  std::string label;
  Aabb box;
  std::array<std::uint8_t, 3> rgb{200, 40, 40};
  bool segmented = true;  ///< false: part of the background (the table), never labelled
};

/// The box of `size` centred at `centre`.
inline Aabb box_at(const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
  return {centre - 0.5 * size, centre + 0.5 * size};
}

/// What the gripper's own sensors read: its pose and measured opening.
inline EndEffectorState gripper_at(const Eigen::Vector3d& tcp, double opening) {
  EndEffectorState e;
  e.pose.position = tcp;
  e.gripper_opening = opening;
  return e;
}

/// A camera in front of and above the table, looking at `target` (x grows to the front).
inline FrameCamera front_camera(const Eigen::Vector3d& target = {0.0, 0.0, 0.05}) {
  FrameCamera c;
  c.position = Eigen::Vector3d(0.9, 0.0, 0.6);
  const Eigen::Vector3d back = (c.position - target).normalized();  // camera z points away from the scene
  const Eigen::Vector3d right = Eigen::Vector3d::UnitZ().cross(back).normalized();
  const Eigen::Vector3d up = back.cross(right);
  c.rotation.col(0) = right;
  c.rotation.col(1) = up;
  c.rotation.col(2) = back;
  c.fovy_degrees = 45.0;
  return c;
}

/// Ray-casts the boxes (slab method); the nearest hit owns the pixel.
inline Frame render(const std::vector<LabelledBox>& boxes, int width = 160, int height = 120, int step = -1,
                    const FrameCamera& cam = front_camera()) {
  Frame f;
  f.width = width;
  f.height = height;
  f.step_index = step;
  f.rgb.assign(f.pixels() * 3, 90);
  f.depth_mm.assign(f.pixels(), 0);
  f.segments.assign(f.pixels(), 0);
  for (const auto& b : boxes)
    if (b.segmented) f.segment_labels.push_back(b.label);
  f.camera = cam;
  const double fpx = 0.5 * height / std::tan(0.5 * cam.fovy_degrees * std::numbers::pi / 180.0);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) {
      const Eigen::Vector3d d_cam((c + 0.5 - 0.5 * width) / fpx, (0.5 * height - (r + 0.5)) / fpx, -1.0);
      const Eigen::Vector3d dir = cam.rotation * d_cam;  // t along dir = depth along the optical axis
      double best = std::numeric_limits<double>::infinity();
      int owner = -1;
      for (std::size_t i = 0; i < boxes.size(); ++i) {
        double t0 = 0, t1 = best;
        bool hit = true;
        for (int a = 0; a < 3 && hit; ++a) {
          const double o = cam.position[a], v = dir[a];
          if (std::abs(v) < 1e-12) {
            hit = o >= boxes[i].box.min[a] && o <= boxes[i].box.max[a];
            continue;
          }
          double ta = (boxes[i].box.min[a] - o) / v, tb = (boxes[i].box.max[a] - o) / v;
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
          hit = t0 <= t1;
        }
        if (hit && t0 < best) {
          best = t0;
          owner = static_cast<int>(i);
        }
      }
      if (owner < 0) continue;
      const std::size_t px = static_cast<std::size_t>(r) * width + c;
      f.depth_mm[px] = static_cast<std::uint16_t>(std::lround(best * 1000.0));
      for (int k = 0; k < 3; ++k) f.rgb[3 * px + k] = boxes[static_cast<std::size_t>(owner)].rgb[static_cast<std::size_t>(k)];
      if (!boxes[static_cast<std::size_t>(owner)].segmented) continue;
      int label = 0;
      for (std::size_t i = 0, k = 0; i < boxes.size(); ++i) {
        if (!boxes[i].segmented) continue;
        ++k;
        if (static_cast<int>(i) == owner) label = static_cast<int>(k);
      }
      f.segments[px] = static_cast<std::uint8_t>(label);
    }
  return f;
}

}  // namespace reflect_test
