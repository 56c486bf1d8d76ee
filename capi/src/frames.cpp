// vsk_frame <-> Frame: the one place a host's camera frame crosses the ABI
// (the environment's `frame` callback, vsk_rollout_add_frame, vsk_rollout_frame).
#include <cmath>

#include "capi/src/internal.hpp"

namespace vireskill::capi {

namespace {
Error bad(const std::string& what, const std::string& why) {
  return make_error(ErrorCode::invalid_argument, what + ": " + why);
}
}  // namespace

Result<Frame> frame_from_c(const vsk_frame& c, const std::string& what) {
  if (c.struct_size != sizeof(vsk_frame))
    return make_error(ErrorCode::version_mismatch, what + ": vsk_frame.struct_size " + std::to_string(c.struct_size) +
                                                        " (this library's is " + std::to_string(sizeof(vsk_frame)) +
                                                        "; initialise frames with VSK_FRAME_INIT)");
  if (c.width <= 0 || c.height <= 0 || c.width > 8192 || c.height > 8192)
    return bad(what, "size " + std::to_string(c.width) + "x" + std::to_string(c.height) + " (expected 1..8192 each)");
  if (!c.rgb) return bad(what, "no rgb pixels");
  if (!std::isfinite(c.timestamp)) return bad(what, "timestamp is not finite");
  Frame f;
  f.width = c.width;
  f.height = c.height;
  f.step_index = c.step_index;
  f.timestamp = c.timestamp;
  const std::size_t n = f.pixels();
  f.rgb.assign(c.rgb, c.rgb + n * 3);
  if (c.depth_mm) f.depth_mm.assign(c.depth_mm, c.depth_mm + n);
  if (c.label_count > 255) return bad(what, std::to_string(c.label_count) + " labels (at most 255)");
  if (c.label_count > 0 && !c.labels) return bad(what, "label_count is " + std::to_string(c.label_count) + " but labels is NULL");
  for (std::uint32_t i = 0; i < c.label_count; ++i) {
    if (!c.labels[i]) return bad(what, "labels[" + std::to_string(i) + "] is NULL");
    f.segment_labels.emplace_back(c.labels[i]);
  }
  if (c.segments) {
    f.segments.assign(c.segments, c.segments + n);
    for (std::size_t i = 0; i < n; ++i)
      if (f.segments[i] > c.label_count)
        return bad(what, "segments[" + std::to_string(i) + "] = " + std::to_string(f.segments[i]) + " but there are " +
                             std::to_string(c.label_count) + " labels");
  }
  if (c.has_camera) {
    FrameCamera cam;
    for (int a = 0; a < 3; ++a) cam.position[a] = c.camera_position[a];
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) cam.rotation(r, k) = c.camera_rotation[3 * r + k];
    cam.fovy_degrees = c.camera_fovy_degrees;
    if (!cam.position.allFinite() || !cam.rotation.allFinite())
      return bad(what, "the camera's position and rotation must be finite");
    if (!(cam.fovy_degrees > 0.0 && cam.fovy_degrees < 180.0))
      return bad(what, "camera_fovy_degrees " + std::to_string(cam.fovy_degrees) + " (expected 0 < fovy < 180)");
    if ((cam.rotation.transpose() * cam.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3)
      return bad(what, "camera_rotation is not a rotation (its columns must be unit and orthogonal)");
    f.camera = cam;
  }
  return f;
}

Result<void> frame_to_c(const Frame& f, vsk_frame& out, std::vector<const char*>& labels) {
  if (out.struct_size != sizeof(vsk_frame))
    return make_error(ErrorCode::version_mismatch, "vsk_frame.struct_size " + std::to_string(out.struct_size) +
                                                       " (this library's is " + std::to_string(sizeof(vsk_frame)) +
                                                       "; initialise frames with VSK_FRAME_INIT)");
  labels.clear();
  for (const auto& l : f.segment_labels) labels.push_back(l.c_str());
  vsk_frame c = VSK_FRAME_INIT;
  c.width = f.width;
  c.height = f.height;
  c.step_index = f.step_index;
  c.timestamp = f.timestamp;
  c.rgb = f.rgb.empty() ? nullptr : f.rgb.data();
  c.depth_mm = f.depth_mm.empty() ? nullptr : f.depth_mm.data();
  c.segments = f.segments.empty() ? nullptr : f.segments.data();
  c.labels = labels.empty() ? nullptr : labels.data();
  c.label_count = static_cast<std::uint32_t>(labels.size());
  if (f.camera) {
    c.has_camera = 1;
    for (int a = 0; a < 3; ++a) c.camera_position[a] = f.camera->position[a];
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) c.camera_rotation[3 * r + k] = f.camera->rotation(r, k);
    c.camera_fovy_degrees = f.camera->fovy_degrees;
  }
  out = c;
  return ok();
}

}  // namespace vireskill::capi
