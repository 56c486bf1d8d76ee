#pragma once
// Private: what the camera showed during one rollout, for every reflector
// that must not read privileged state (PerceptionReflector, and the LLM
// reflectors' scene descriptions and object properties). Frames are
// perceived lazily, once each; the heuristic "grasped object" comes from the
// gripper's own sensors (its pose and opening) and the perceived boxes.
// Never include from include/vireskill/.

#include <algorithm>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "reflect/reflect_support.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/reflect/perception.hpp"
#include "vireskill/reflect/perception_reflector.hpp"

namespace vireskill::reflect::detail {

inline std::string describe(const PerceivedObject& o) {
  const Eigen::Vector3d e = o.box.extent();
  return o.label + " (seen " + cm(e.x()) + " x " + cm(e.y()) + " x " + cm(e.z()) + ", centre " + point(o.box.center()) + ")";
}

/// What the camera showed during one diagnosis: frames perceived lazily, once each.
class Sight {
 public:
  Sight(const Rollout& rollout, const PerceptionNoise& noise) : rollout_(rollout), noise_(noise) {}

  /// The perceived frame, or null when it carries no depth / masks.
  const PerceivedScene* at(int frame) {
    if (frame < 0 || frame >= static_cast<int>(rollout_.frames.size())) return nullptr;
    auto it = cache_.find(frame);
    if (it == cache_.end()) {
      std::optional<PerceivedScene> seen;
      const Frame& f = rollout_.frames[static_cast<std::size_t>(frame)];
      if (f.has_perception()) {
        auto p = perceive(f, noise_, rollout_.seed * 0x100000001b3ULL + static_cast<std::uint64_t>(frame));
        if (p) {
          p->frame = frame;
          seen = std::move(*p);
        }
      }
      it = cache_.emplace(frame, std::move(seen)).first;
    }
    return it->second ? &*it->second : nullptr;
  }

  /// The scene at the end of frames [begin, end): the newest detection of
  /// each label among the last `depth` perceived frames. Steps use depth 1:
  /// an earlier frame may show a moving object elsewhere, so an object missed
  /// at a step's end is unseen (the checks then draw no conclusion from it);
  /// the final scene, at rest, fills misses from the frames before.
  PerceivedScene ending(int begin, int end, int depth = 1) {
    return merged(std::min(end, static_cast<int>(rollout_.frames.size())) - 1, std::max(begin, 0) - 1, -1, depth);
  }
  /// The scene when the video starts (the first three perceived frames).
  PerceivedScene starting() { return merged(0, static_cast<int>(rollout_.frames.size()), +1, 3); }
  /// Whether a lamp is lit at the end of frames [begin, end), judged from the
  /// newest frame in which it is well in view (at least 60 % of the most
  /// pixels it has anywhere in the video: a gripper in front of the shade
  /// would otherwise look like the light going out). nullopt if never in view.
  std::optional<bool> lit(const std::string& label, int begin, int end) {
    int most = 0;
    for (int f = 0; f < static_cast<int>(rollout_.frames.size()); ++f)
      if (const PerceivedScene* s = at(f))
        if (const auto* o = s->find(label)) most = std::max(most, o->pixels);
    if (most == 0) return std::nullopt;
    for (int f = std::min(end, static_cast<int>(rollout_.frames.size())) - 1; f >= std::max(begin, 0); --f)
      if (const PerceivedScene* s = at(f))
        if (const auto* o = s->find(label); o && o->pixels >= 0.6 * most) return o->lit_fraction > 0.2;
    return std::nullopt;
  }
  bool any_perception() const {
    return std::any_of(rollout_.frames.begin(), rollout_.frames.end(), [](const Frame& f) { return f.has_perception(); });
  }
  /// Every label the segmenter was asked for in this video (the scene's names).
  std::vector<std::string> labels() const {
    std::vector<std::string> out;
    for (const auto& f : rollout_.frames)
      for (const auto& l : f.segment_labels)
        if (l != Frame::kRobotSegmentLabel && std::find(out.begin(), out.end(), l) == out.end()) out.push_back(l);
    return out;
  }

 private:
  /// Frames from `first` towards `stop` (exclusive) by `step`: the first
  /// detection of each label among the first `depth` perceived frames.
  PerceivedScene merged(int first, int stop, int step, int depth) {
    PerceivedScene out;
    int used = 0;
    for (int f = first; (step < 0 ? f > stop : f < stop) && used < depth; f += step) {
      const PerceivedScene* s = at(f);
      if (!s) continue;
      if (out.frame < 0) out.frame = f;
      ++used;
      for (const auto& o : s->objects)
        if (!out.find(o.label)) out.objects.push_back(o);
    }
    return out;
  }
  const Rollout& rollout_;
  const PerceptionNoise& noise_;
  std::map<int, std::optional<PerceivedScene>> cache_;
};

/// Between closed fingers: the opening says something is there and the box is at the gripper.
inline bool held(const PerceptionReflectorOptions& o, const PerceivedObject* x, const std::optional<EndEffectorState>& ee) {
  if (!ee || ee->gripper_opening <= o.min_held_opening) return false;
  if (!x) return true;  // hidden by the fingers: the opening is all there is to go on
  const Eigen::Vector3d tcp = ee->pose.position;
  const Eigen::Vector3d c = x->box.center();
  return (c - tcp).head<2>().norm() <= o.hold_distance && x->box.max.z() >= tcp.z() - 0.05 && x->box.min.z() <= tcp.z() + 0.04;
}

/// The perceived properties of the named objects and of their neighbours
/// (centres within `near` horizontally), for the repair.
inline std::vector<ObjectProperty> involved(const PerceivedScene& scene, const std::vector<std::string>& names, double near) {
  std::vector<ObjectProperty> out;
  auto add = [&](const PerceivedObject& o) {
    for (const auto& p : out)
      if (p.name == o.label) return;
    out.push_back({o.label, o.box});
  };
  for (const auto& n : names)
    if (const auto* o = scene.find(n)) add(*o);
  const std::size_t named = out.size();
  for (std::size_t i = 0; i < named; ++i)
    for (const auto& o : scene.objects)
      if ((o.box.center() - out[i].box.center()).head<2>().norm() <= near) add(o);
  return out;
}

/// The perceived scene as a SceneState with the robot's own reading and the
/// heuristic grasped object (held(): the opening says something is between
/// the fingers, and it is the nearest perceived box at the gripper). What a
/// prompt may say about a scene: no privileged state.
inline SceneState perceived_state(const PerceivedScene& scene, const std::optional<EndEffectorState>& ee,
                                  const PerceptionReflectorOptions& o = {}) {
  SceneState st = to_scene_state(scene, ee);
  if (!ee || ee->gripper_opening <= o.min_held_opening) return st;
  const PerceivedObject* best = nullptr;
  double best_d = 1e9;
  for (const auto& x : scene.objects) {
    if (!held(o, &x, ee)) continue;
    const double d = (x.box.center() - ee->pose.position).norm();
    if (d < best_d) best = &x, best_d = d;
  }
  if (best) st.held = best->label;
  return st;
}

}  // namespace vireskill::reflect::detail
