#pragma once
// Perception from recorded frames: object boxes estimated from what an RGB-D
// camera with an open-vocabulary detector + segmenter gives (depth, instance
// masks, the camera's pose), with configurable noise. This is all that
// PerceptionReflector knows about the world; it never reads
// Environment::state() or goal predicates.
//
// A box is estimated from the visible surface only: each labelled pixel is
// lifted into the world with its depth, and the box spans robust percentiles
// of those points. Faces the camera cannot see are not in it (a box seen
// from the front is shallower than the object), which the checks allow for.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/frame.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/export.hpp"

namespace vireskill::reflect {

/// What makes perception imperfect. The defaults are realistic for a
/// consumer RGB-D camera and an open-vocabulary segmenter at 0.5-1.5 m.
struct PerceptionNoise {
  int mask_erosion_px = 1;          ///< masks lose this many pixels at their borders (segmenters under-segment)
  double depth_noise_mm = 1.5;      ///< standard deviation of each depth reading, at any range ...
  double depth_noise_per_m = 2.0;   ///< ... plus this many mm per metre of range
  double missed_detection = 0.03;   ///< probability that an object is not detected in a frame
  int min_pixels = 12;              ///< fewer visible pixels than this: not detected
  double box_percentile = 2.0;      ///< boxes span the [p, 100 - p] percentiles of the points (outliers)
};

/// One detected object: its label (the name it was asked for) and box.
struct PerceivedObject {
  std::string label;
  Aabb box;
  int pixels = 0;               ///< visible pixels after erosion
  Eigen::Vector3d mean_rgb = Eigen::Vector3d::Zero();  ///< mean colour of its pixels, 0..1
  double lit_fraction = 0.0;    ///< share of its pixels that are bright and warm (a lamp that is on)
};

struct PerceivedScene {
  int frame = -1;               ///< index into Rollout::frames
  std::vector<PerceivedObject> objects;
  [[nodiscard]] const PerceivedObject* find(const std::string& label) const {
    for (const auto& o : objects)
      if (o.label == label) return &o;
    return nullptr;
  }
};

/// invalid_argument for a negative noise parameter or a percentile outside [0, 25).
[[nodiscard]] VIRESKILL_EXPORT Result<void> validate(const PerceptionNoise& noise);

/// Detects the labelled objects of one frame. The same frame, noise and seed
/// give the same scene. unsupported when the frame has no depth, masks or
/// camera (Frame::has_perception()).
[[nodiscard]] VIRESKILL_EXPORT Result<PerceivedScene> perceive(const Frame& frame, const PerceptionNoise& noise,
                                                               std::uint64_t seed);

/// The perceived scene as a SceneState (boxes, no contacts, nothing known
/// held, no joints, no predicates) with the robot's own end-effector reading,
/// so that scene descriptions and reference resolution work on it.
/// `end_effector.holding` is dropped: only pose and opening are proprioception.
[[nodiscard]] VIRESKILL_EXPORT SceneState to_scene_state(const PerceivedScene& scene,
                                                         const std::optional<EndEffectorState>& end_effector);

}  // namespace vireskill::reflect
