#pragma once
// Camera frames recorded during execution: colour, and what an RGB-D camera
// with an open-vocabulary detector + segmenter adds to it (depth, instance
// masks, the camera's pose and field of view). Perception-grounded
// reflection (reflect::PerceptionReflector) reads only these.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/geometry.hpp"

namespace vireskill {

/// A pinhole camera when a frame was taken: its pose in the world and its
/// vertical field of view (square pixels, principal point at the centre).
struct FrameCamera {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  /// Columns: the camera's x (right in the image), y (up in the image) and z
  /// axes in the world; the camera looks along -z (OpenGL's convention).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double fovy_degrees = 45.0;
};

/// An RGB image (row-major, top row first, 3 bytes per pixel) with the plan
/// step that was executing when it was taken (-1 outside any step).
struct Frame {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  double timestamp = 0.0;  ///< seconds since reset
  int step_index = -1;

  /// Depth per pixel in millimetres along the optical axis (0 = no reading),
  /// as RGB-D cameras report it; empty when the camera gives none.
  std::vector<std::uint16_t> depth_mm;
  /// Instance masks as a detector + segmenter outputs them: per pixel 0 for
  /// nothing detected, k for segment_labels[k - 1]; empty when none.
  std::vector<std::uint8_t> segments;
  std::vector<std::string> segment_labels;  ///< at most 255; kRobotSegmentLabel marks the robot's own pixels
  std::optional<FrameCamera> camera;        ///< needed to lift depth into the world

  /// The segment label of the robot itself (arm, hand, fingers): seen in the
  /// frames, never one of the scene's objects.
  static constexpr const char* kRobotSegmentLabel = "robot";

  [[nodiscard]] std::size_t pixels() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
  [[nodiscard]] bool well_formed() const {
    return width > 0 && height > 0 && rgb.size() == pixels() * 3 && (depth_mm.empty() || depth_mm.size() == pixels()) &&
           (segments.empty() || segments.size() == pixels()) && segment_labels.size() <= 255;
  }
  /// Depth, masks and the camera: enough to estimate object boxes in the world.
  [[nodiscard]] bool has_perception() const {
    return camera.has_value() && depth_mm.size() == pixels() && segments.size() == pixels() && pixels() > 0;
  }
};

}  // namespace vireskill
