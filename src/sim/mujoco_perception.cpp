// MujocoEnvironment::Impl: cameras, renders and the perception views shared until the world changes.
#include "sim/mujoco_world.hpp"

namespace vireskill::sim {

auto MujocoEnvironment::Impl::camera_model(std::string_view name) const -> Result<CameraModel> {
  const int id = mj_name2id(model, mjOBJ_CAMERA, std::string(name).c_str());
  if (id < 0) return make_error(ErrorCode::not_found, "sim: no camera '" + std::string(name) + "'");
  CameraModel cm;
  cm.name = std::string(name);
  cm.position = to_vec(data->cam_xpos + 3 * id);
  cm.rotation = to_mat(data->cam_xmat + 9 * id);
  cm.fovy_degrees = model->cam_fovy[id];
  cm.width = options.image_width;
  cm.height = options.image_height;
  return cm;
}

auto MujocoEnvironment::Impl::render_raw(std::string_view camera, bool with_segmentation) -> Result<RawView> {
  if (!render_ready) return make_error(ErrorCode::unsupported, "sim: rendering is off for this environment");
  const int id = mj_name2id(model, mjOBJ_CAMERA, std::string(camera).c_str());
  if (id < 0) return make_error(ErrorCode::not_found, "sim: no camera '" + std::string(camera) + "'");
  detail::CurrentGl current(gl.get());
  if (!current.ok()) return make_error(ErrorCode::environment_error, "sim: cannot make the GL context current");
  const int w = options.image_width, h = options.image_height;
  mjvCamera cam;
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FIXED;
  cam.fixedcamid = id;
  mjrRect viewport{0, 0, w, h};
  std::vector<unsigned char> rgb(static_cast<std::size_t>(w) * h * 3);
  std::vector<float> depth(static_cast<std::size_t>(w) * h);
  unsigned char* rgb_out = rgb.data();
  float* depth_out = depth.data();
  checked(data, [&] {
    mjv_updateScene(model, data, &vis_option, nullptr, &cam, mjCAT_ALL, &scene);
    mjr_setBuffer(mjFB_OFFSCREEN, &render_context);
    mjr_render(viewport, &scene, &render_context);
    mjr_readPixels(rgb_out, depth_out, viewport, &render_context);
  });
  RawView out;
  out.color.width = w;
  out.color.height = h;
  out.color.timestamp = data->time;
  out.color.step_index = current_step;
  out.color.rgb.resize(rgb.size());
  out.depth.resize(depth.size());
  // GL rows are bottom-up; depth is the nonlinear buffer value.
  const double extent = model->stat.extent;
  const double znear = model->vis.map.znear * extent, zfar = model->vis.map.zfar * extent;
  for (int r = 0; r < h; ++r) {
    const int src = h - 1 - r;
    std::memcpy(&out.color.rgb[static_cast<std::size_t>(r) * w * 3], &rgb[static_cast<std::size_t>(src) * w * 3],
                static_cast<std::size_t>(w) * 3);
    for (int c = 0; c < w; ++c) {
      const float d = depth[static_cast<std::size_t>(src) * w + c];
      out.depth[static_cast<std::size_t>(r) * w + c] =
          d >= 1.0f ? std::numeric_limits<float>::infinity()
                    : static_cast<float>(znear * zfar / (zfar - d * (zfar - znear)));
    }
  }
  if (with_segmentation) {
    scene.flags[mjRND_SEGMENT] = 1;
    scene.flags[mjRND_IDCOLOR] = 1;
    checked(data, [&] {
      mjr_render(viewport, &scene, &render_context);
      mjr_readPixels(rgb_out, nullptr, viewport, &render_context);
    });
    scene.flags[mjRND_SEGMENT] = 0;
    scene.flags[mjRND_IDCOLOR] = 0;
    out.geom.assign(static_cast<std::size_t>(w) * h, -1);
    for (int r = 0; r < h; ++r) {
      const int src = h - 1 - r;
      for (int c = 0; c < w; ++c) {
        const unsigned char* px = &rgb[(static_cast<std::size_t>(src) * w + c) * 3];
        const int seg = (px[0] | (px[1] << 8) | (px[2] << 16)) - 1;
        if (seg < 0 || seg >= scene.ngeom) continue;
        const mjvGeom& g = scene.geoms[seg];
        if (g.objtype == mjOBJ_GEOM) out.geom[static_cast<std::size_t>(r) * w + c] = g.objid;
      }
    }
  }
  return out;
}

auto MujocoEnvironment::Impl::perception_view(std::size_t camera) -> Result<const RawView*> {
  if (perception_version != world_version) {
    for (auto& v : perception_views) v.reset();
    perception_version = world_version;
  }
  auto& slot = perception_views[camera];
  if (!slot) {
    auto raw = render_raw(kPerceptionCameras[camera], true);
    if (!raw) return raw.error();
    slot = std::move(raw).value();
  }
  return &*slot;
}

auto MujocoEnvironment::Impl::render_view(std::string_view camera, bool with_segmentation) -> Result<RenderedView> {
  auto raw = render_raw(camera, with_segmentation);
  if (!raw) return raw.error();
  RenderedView v;
  v.color = std::move(raw->color);
  v.depth = std::move(raw->depth);
  v.item.assign(raw->geom.size(), -1);
  for (std::size_t i = 0; i < raw->geom.size(); ++i) {
    const int it = geom_item(raw->geom[i]);
    v.item[i] = it >= 0 ? it : -1;
  }
  return v;
}

auto MujocoEnvironment::Impl::recorded_frame(std::string_view camera, bool perception) -> Result<Frame> {
  auto raw = render_raw(camera, perception);
  if (!raw) return raw.error();
  Frame f = std::move(raw->color);
  if (!perception) return f;
  auto cam = camera_model(camera);
  if (!cam) return cam.error();
  f.camera = FrameCamera{cam->position, cam->rotation, cam->fovy_degrees};
  f.depth_mm.resize(raw->depth.size());
  for (std::size_t i = 0; i < raw->depth.size(); ++i) {
    const float d = raw->depth[i];
    f.depth_mm[i] = std::isfinite(d) && d > 0 ? static_cast<std::uint16_t>(std::min(65535.0f, std::round(d * 1000.0f))) : 0;
  }
  // Segment labels are the names a detector is asked for: the scene's
  // objects and their named parts (drawers, a switch's ends share its name),
  // and the robot itself (Frame::kRobotSegmentLabel).
  std::vector<int> segment_of_name(names.size(), 0);
  int robot_segment = 0;
  f.segments.assign(raw->geom.size(), 0);
  for (std::size_t i = 0; i < raw->geom.size(); ++i) {
    const int idx = geom_item(raw->geom[i]);
    if (idx == kGripperItem) {
      if (robot_segment == 0 && f.segment_labels.size() < 255) {
        f.segment_labels.emplace_back(Frame::kRobotSegmentLabel);
        robot_segment = static_cast<int>(f.segment_labels.size());
      }
      f.segments[i] = static_cast<std::uint8_t>(robot_segment);
      continue;
    }
    if (idx < 0 || idx >= static_cast<int>(names.size())) continue;
    int& seg = segment_of_name[static_cast<std::size_t>(idx)];
    if (seg == 0) {
      const auto same = std::find(f.segment_labels.begin(), f.segment_labels.end(), names[static_cast<std::size_t>(idx)]);
      if (same != f.segment_labels.end()) {
        seg = static_cast<int>(same - f.segment_labels.begin()) + 1;
      } else {
        if (f.segment_labels.size() >= 255) continue;
        f.segment_labels.push_back(names[static_cast<std::size_t>(idx)]);
        seg = static_cast<int>(f.segment_labels.size());
      }
    }
    f.segments[i] = static_cast<std::uint8_t>(seg);
  }
  return f;
}

}  // namespace vireskill::sim
