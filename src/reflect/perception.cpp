#include "vireskill/reflect/perception.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vireskill/core/encoding.hpp"

namespace vireskill::reflect {

namespace {

double uniform(std::uint64_t& state) { return splitmix64_unit(state); }
double gaussian(std::uint64_t& state) {
  const double u1 = std::max(uniform(state), 1e-300), u2 = uniform(state);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

/// Erodes every mask by one pixel: a pixel keeps its label only if its four
/// neighbours share it (image borders count as other labels).
void erode_once(std::vector<std::uint8_t>& seg, int w, int h) {
  std::vector<std::uint8_t> out(seg.size(), 0);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * w + c;
      const std::uint8_t k = seg[i];
      if (k == 0) continue;
      const bool inner = r > 0 && r + 1 < h && c > 0 && c + 1 < w && seg[i - 1] == k && seg[i + 1] == k &&
                         seg[i - static_cast<std::size_t>(w)] == k && seg[i + static_cast<std::size_t>(w)] == k;
      if (inner) out[i] = k;
    }
  seg.swap(out);
}

double percentile(std::vector<double>& v, double p) {
  const auto k = static_cast<std::size_t>(std::lround(p / 100.0 * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

}  // namespace

Result<void> validate(const PerceptionNoise& n) {
  if (n.mask_erosion_px < 0 || !(n.depth_noise_mm >= 0) || !(n.depth_noise_per_m >= 0) || !(n.missed_detection >= 0) ||
      n.missed_detection > 1 || n.min_pixels < 1 || !(n.box_percentile >= 0 && n.box_percentile < 25))
    return make_error(ErrorCode::invalid_argument,
                      "PerceptionNoise: mask_erosion_px, depth noise >= 0, missed_detection in [0, 1], min_pixels >= 1, "
                      "box_percentile in [0, 25)");
  return ok();
}

Result<PerceivedScene> perceive(const Frame& frame, const PerceptionNoise& noise, std::uint64_t seed) {
  if (auto v = validate(noise); !v) return v.error();
  if (!frame.well_formed() || !frame.has_perception())
    return make_error(ErrorCode::unsupported,
                      "perception needs frames with depth, instance masks and the camera pose (an RGB-D camera and a "
                      "segmenter); this frame has " +
                          std::string(frame.camera ? "a camera" : "no camera") + ", " +
                          (frame.depth_mm.empty() ? "no depth" : "depth") + " and " +
                          (frame.segments.empty() ? "no masks" : "masks"));
  const int w = frame.width, h = frame.height;
  std::vector<std::uint8_t> seg = frame.segments;
  for (int e = 0; e < noise.mask_erosion_px; ++e) erode_once(seg, w, h);

  std::uint64_t rng = seed ^ 0x70657263657074ULL;
  const std::size_t labels = frame.segment_labels.size();
  std::vector<bool> missed(labels + 1, false);
  for (std::size_t k = 1; k <= labels; ++k) missed[k] = uniform(rng) < noise.missed_detection;

  const FrameCamera& cam = *frame.camera;
  const double f = 0.5 * h / std::tan(0.5 * cam.fovy_degrees * std::numbers::pi / 180.0);
  struct Points {
    std::vector<double> x, y, z;
    Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
    int lit = 0;
  };
  std::vector<Points> pts(labels + 1);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * w + c;
      const std::uint8_t k = seg[i];
      if (k == 0 || k > labels || missed[k] || frame.depth_mm[i] == 0) continue;
      double d = frame.depth_mm[i] * 1e-3;
      d += 1e-3 * (noise.depth_noise_mm + noise.depth_noise_per_m * d) * gaussian(rng);
      if (!(d > 0)) continue;
      const Eigen::Vector3d p_cam((c + 0.5 - 0.5 * w) / f * d, (0.5 * h - (r + 0.5)) / f * d, -d);
      const Eigen::Vector3d p = cam.position + cam.rotation * p_cam;
      Points& P = pts[k];
      P.x.push_back(p.x());
      P.y.push_back(p.y());
      P.z.push_back(p.z());
      const double R = frame.rgb[3 * i] / 255.0, G = frame.rgb[3 * i + 1] / 255.0, B = frame.rgb[3 * i + 2] / 255.0;
      P.rgb += Eigen::Vector3d(R, G, B);
      if (R > 0.7 && G > 0.6 && B < 0.75 * R) ++P.lit;
    }
  PerceivedScene out;
  for (std::size_t k = 1; k <= labels; ++k) {
    Points& P = pts[k];
    const int n = static_cast<int>(P.x.size());
    if (n < noise.min_pixels) continue;
    if (frame.segment_labels[k - 1] == Frame::kRobotSegmentLabel) continue;  // the robot, not a scene object
    PerceivedObject o;
    o.label = frame.segment_labels[k - 1];
    o.pixels = n;
    const double lo = noise.box_percentile, hi = 100.0 - noise.box_percentile;
    o.box.min = Eigen::Vector3d(percentile(P.x, lo), percentile(P.y, lo), percentile(P.z, lo));
    o.box.max = Eigen::Vector3d(percentile(P.x, hi), percentile(P.y, hi), percentile(P.z, hi));
    o.mean_rgb = P.rgb / n;
    o.lit_fraction = static_cast<double>(P.lit) / n;
    out.objects.push_back(std::move(o));
  }
  return out;
}

SceneState to_scene_state(const PerceivedScene& scene, const std::optional<EndEffectorState>& end_effector) {
  SceneState s;
  for (const auto& o : scene.objects) {
    SceneState::Object so;
    so.name = o.label;
    so.pose.position = o.box.center();
    so.aabb = o.box;
    s.objects.push_back(std::move(so));
  }
  if (end_effector) {
    s.end_effector = *end_effector;
    s.end_effector.holding.reset();
  }
  return s;
}

}  // namespace vireskill::reflect
