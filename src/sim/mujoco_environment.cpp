// MujocoEnvironment: physics, follow(), predicates, frames and perception.
#include "vireskill/sim/mujoco_environment.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include "sim/gl_context.hpp"
#include "sim/scene.hpp"
#include "sim/mujoco_errors.hpp"
#include "sim/task_spec.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill::sim {

using namespace detail;

namespace {

// A MuJoCo error inside one of our calls comes back from mujoco_call (never
// as an exception through MuJoCo's C frames, sim/mujoco_errors.hpp); it is
// thrown here, in our own code, and every entry point below catches it.
struct MujocoFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Runs MuJoCo calls `f` (see mujoco_call); throws MujocoFailure on a MuJoCo
/// error after releasing the arena stack the aborted call left allocated, so
/// the world stays usable for a reset.
template <class F>
void checked(mjData* data, F&& f) {
  if (auto e = mujoco_call(std::forward<F>(f))) {
    if (data) data->pstack = 0;
    throw MujocoFailure(*e);
  }
}

constexpr int kTableItem = -2;    // contact bookkeeping: the table top
constexpr int kGripperItem = -3;  // palm and fingers
constexpr double kWorkspaceMinZ = 0.0;

Eigen::Vector3d to_vec(const mjtNum* v) { return {v[0], v[1], v[2]}; }
Eigen::Matrix3d to_mat(const mjtNum* m) {
  Eigen::Matrix3d r;
  r << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return r;
}

}  // namespace

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d p = rotation.transpose() * (world - position);
  if (p.z() >= -1e-6) return std::nullopt;  // the camera looks along its -z
  const double f = 0.5 * height / std::tan(0.5 * fovy_degrees * 3.14159265358979323846 / 180.0);
  const double depth = -p.z();
  return Eigen::Vector2d(0.5 * width + f * p.x() / depth, 0.5 * height - f * p.y() / depth);
}

struct MujocoEnvironment::Impl {
  MujocoEnvironmentOptions options;
  std::unique_ptr<GlContext> gl;

  mjModel* model = nullptr;
  mjData* data = nullptr;
  mjvScene scene{};
  mjvOption vis_option{};
  mjrContext render_context{};
  bool render_ready = false;

  std::unique_ptr<const TaskSpec> spec;  // the layout's items point into it
  std::optional<std::vector<TaskDefinition>> suite_cache;
  SceneLayout layout;
  std::vector<std::string> names;          // items, then parts
  std::vector<int> name_owner;             // part -> owning name index; items -> -1
  std::vector<int> body_name;              // body id -> finest name index, or kGripperItem / -1
  std::vector<int> name_joint;             // name index -> joint id (parts) or free joint (items) or -1
  std::vector<double> name_open_value;
  std::vector<bool> pressed_latch;
  std::vector<double> initial_min_z;
  int finger_left_body = -1, finger_right_body = -1, palm_body = -1, mocap_id = -1;
  int act_left = -1, act_right = -1;

  std::vector<int> item_of_geom;           // geom id -> geom_item()
  std::uint64_t world_version = 0;         // see world_changed()

  std::vector<Frame> frames;
  double next_frame_time = 0.0;
  int current_step = -1;
  double gripper_command = 1.0;
  Pose target;
  double max_gripper_force = 0.0;  // during the current waypoint
  std::string collision_with;      // what that force came from
  double filtered_gripper_force = 0.0;

  ~Impl() { free_model(); }

  void free_model() {
    if (render_ready) {
      if (gl) gl->make_current();
      mjr_freeContext(&render_context);
      mjv_freeScene(&scene);
      render_ready = false;
    }
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
    data = nullptr;
    model = nullptr;
  }

  int name_index(std::string_view n) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return static_cast<int>(i);
    return -1;
  }
  bool is_part(int idx) const { return name_owner[static_cast<std::size_t>(idx)] >= 0; }
  bool is_movable(int idx) const {
    return !is_part(idx) && !is_fixture(layout.items[static_cast<std::size_t>(idx)].spec->kind);
  }
  /// Whether geom-level name `fine` belongs to `coarse` (itself or one of its parts).
  bool belongs(int fine, int coarse) const {
    return fine == coarse || (fine >= 0 && name_owner[static_cast<std::size_t>(fine)] == coarse);
  }
  int geom_item(int geom) const {
    return geom < 0 || geom >= static_cast<int>(item_of_geom.size()) ? -1 : item_of_geom[static_cast<std::size_t>(geom)];
  }
  // geom id -> finest name index, kTableItem, kGripperItem or -1 (built once per load:
  // perception looks it up for every pixel).
  void build_geom_items() {
    item_of_geom.assign(static_cast<std::size_t>(model->ngeom), -1);
    for (int g = 0; g < model->ngeom; ++g) {
      int it = -1;
      if (model->geom_bodyid[g] == 0) {
        const char* nm = mj_id2name(model, mjOBJ_GEOM, g);
        it = nm && std::strcmp(nm, "table") == 0 ? kTableItem : -1;
      } else {
        it = body_name[static_cast<std::size_t>(model->geom_bodyid[g])];
      }
      item_of_geom[static_cast<std::size_t>(g)] = it;
    }
  }
  /// Called whenever the world may look different: the perception renders are stale.
  void world_changed() { ++world_version; }

  // ---- loading ----
  Result<SceneInfo> load(const TaskSpec& task_spec, std::uint64_t seed) {
    SceneOptions so{options.image_width, options.image_height, options.timestep};
    // The layout points into the spec: own it first, on the heap, so the pointers stay valid.
    auto owned = std::make_unique<const TaskSpec>(task_spec);
    auto built = build_scene(*owned, seed, so);
    if (!built) return built.error();
    free_model();
    spec = std::move(owned);
    layout = std::move(*built);

    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* file = "vireskill_scene.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(layout.xml.size())) != 0)
      return make_error(ErrorCode::internal, "sim: could not stage the scene in MuJoCo's VFS");
    std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], layout.xml.data(), layout.xml.size());
    char error[1000] = "";
    mjVFS* staged = vfs.get();
    char* error_text = error;
    mjModel* loaded = nullptr;
    auto failed = mujoco_call([&] { loaded = mj_loadXML(file, staged, error_text, sizeof(error)); });
    mj_deleteVFS(vfs.get());
    if (failed) return make_error(ErrorCode::environment_error, "sim: MuJoCo failed loading the scene: " + *failed);
    model = loaded;
    if (!model) return make_error(ErrorCode::internal, std::string("sim: MuJoCo rejected the scene: ") + error);
    checked(nullptr, [&] { data = mj_makeData(model); });
    world_changed();

    // Registry of names: items, then their parts.
    names.clear();
    name_owner.clear();
    name_joint.clear();
    name_open_value.clear();
    body_name.assign(static_cast<std::size_t>(model->nbody), -1);
    for (const auto& it : layout.items) {
      names.push_back(it.spec->name);
      name_owner.push_back(-1);
      const int body = mj_name2id(model, mjOBJ_BODY, it.body.c_str());
      const int jnt = mj_name2id(model, mjOBJ_JOINT, (it.body + "_free").c_str());
      name_joint.push_back(jnt);
      name_open_value.push_back(0.0);
      body_name[static_cast<std::size_t>(body)] = static_cast<int>(names.size()) - 1;
    }
    for (const auto& p : layout.parts) {
      names.push_back(p.name);
      name_owner.push_back(p.owner);
      name_joint.push_back(mj_name2id(model, mjOBJ_JOINT, p.joint.c_str()));
      name_open_value.push_back(p.open_value);
    }
    // Bodies inherit the name of their nearest named ancestor; parts override.
    for (int b = 1; b < model->nbody; ++b)
      if (body_name[static_cast<std::size_t>(b)] < 0) body_name[static_cast<std::size_t>(b)] = body_name[static_cast<std::size_t>(model->body_parentid[b])];
    for (std::size_t k = 0; k < layout.parts.size(); ++k) {
      const int body = mj_name2id(model, mjOBJ_BODY, layout.parts[k].body.c_str());
      body_name[static_cast<std::size_t>(body)] = static_cast<int>(layout.items.size() + k);
    }
    palm_body = mj_name2id(model, mjOBJ_BODY, "palm");
    finger_left_body = mj_name2id(model, mjOBJ_BODY, "finger_left");
    finger_right_body = mj_name2id(model, mjOBJ_BODY, "finger_right");
    for (int b : {palm_body, finger_left_body, finger_right_body}) body_name[static_cast<std::size_t>(b)] = kGripperItem;
    build_geom_items();
    mocap_id = model->body_mocapid[mj_name2id(model, mjOBJ_BODY, "ee_target")];
    act_left = mj_name2id(model, mjOBJ_ACTUATOR, "finger_left_act");
    act_right = mj_name2id(model, mjOBJ_ACTUATOR, "finger_right_act");

    // Initial articulations: the lamp switch starts in its spec's state.
    for (std::size_t k = 0; k < layout.parts.size(); ++k) {
      const auto& spec_item = *layout.items[static_cast<std::size_t>(layout.parts[k].owner)].spec;
      if (spec_item.kind == Kind::lamp) {
        const int j = name_joint[layout.items.size() + k];
        data->qpos[model->jnt_qposadr[j]] = spec_item.initially_on ? 0.3 : -0.3;
      }
    }
    for (const auto& [part, value] : task_spec.joints) {
      const int idx = articulation(name_index(part));
      const int j = idx >= 0 ? name_joint[static_cast<std::size_t>(idx)] : -1;
      if (j < 0) return make_error(ErrorCode::parse_error, "task: init_joints: '" + part + "' is not a drawer, button or switch");
      if (value < model->jnt_range[2 * j] || value > model->jnt_range[2 * j + 1])
        return make_error(ErrorCode::parse_error, "task: init_joints: '" + part + "' value outside its joint range");
      data->qpos[model->jnt_qposadr[j]] = value;
    }
    pressed_latch.assign(names.size(), false);
    gripper_command = 1.0;
    data->ctrl[act_left] = data->ctrl[act_right] = kFingerTravel;
    data->qpos[model->jnt_qposadr[mj_name2id(model, mjOBJ_JOINT, "finger_left_slide")]] = kFingerTravel;
    data->qpos[model->jnt_qposadr[mj_name2id(model, mjOBJ_JOINT, "finger_right_slide")]] = kFingerTravel;
    target.position = Eigen::Vector3d(0.1, 0, 0.35);
    target.orientation = Eigen::Quaterniond::Identity();
    apply_target();
    checked(data, [&] {
      mj_forward(model, data);
      // Let objects settle onto their supports before the clock starts.
      for (int i = 0; i < 150; ++i) mj_step(model, data);
    });
    data->time = 0.0;
    pressed_latch.assign(names.size(), false);
    filtered_gripper_force = 0.0;
    initial_min_z.assign(names.size(), 0.0);
    for (std::size_t i = 0; i < names.size(); ++i) initial_min_z[i] = aabb_of(static_cast<int>(i)).min.z();

    frames.clear();
    next_frame_time = 0.0;
    current_step = -1;
    update_lamp_colour();
    if (options.rendering) {
      gl->make_current();
      checked(data, [&] {
        mjv_defaultScene(&scene);
        mjv_makeScene(model, &scene, 2000);
        mjv_defaultOption(&vis_option);
        mjr_defaultContext(&render_context);
        mjr_makeContext(model, &render_context, mjFONTSCALE_100);
        mjr_setBuffer(mjFB_OFFSCREEN, &render_context);
      });
      if (render_context.currentBuffer != mjFB_OFFSCREEN)
        return make_error(ErrorCode::environment_error, "sim: the GL context has no offscreen framebuffer");
      render_ready = true;
    }
    SceneInfo info;
    info.object_names = public_names();
    info.workspace = workspace();
    return info;
  }

  static Aabb workspace() {
    return {Eigen::Vector3d(-kTableHalfX, -kTableHalfY, kWorkspaceMinZ), Eigen::Vector3d(kTableHalfX, kTableHalfY, 0.7)};
  }

  void apply_target() {
    for (int k = 0; k < 3; ++k) data->mocap_pos[3 * mocap_id + k] = target.position[k];
    const auto q = target.orientation.normalized();
    data->mocap_quat[4 * mocap_id + 0] = q.w();
    data->mocap_quat[4 * mocap_id + 1] = q.x();
    data->mocap_quat[4 * mocap_id + 2] = q.y();
    data->mocap_quat[4 * mocap_id + 3] = q.z();
    data->ctrl[act_left] = data->ctrl[act_right] = gripper_command * kFingerTravel;
  }

  // ---- geometry ----
  Aabb geom_aabb(int g) const {
    const Eigen::Vector3d c = to_vec(data->geom_xpos + 3 * g);
    const Eigen::Matrix3d r = to_mat(data->geom_xmat + 9 * g);
    const mjtNum* s = model->geom_size + 3 * g;
    Eigen::Vector3d half;
    switch (model->geom_type[g]) {
      case mjGEOM_BOX: half = {s[0], s[1], s[2]}; break;
      case mjGEOM_CYLINDER: case mjGEOM_CAPSULE: half = {s[0], s[0], s[1] + (model->geom_type[g] == mjGEOM_CAPSULE ? s[0] : 0)}; break;
      case mjGEOM_SPHERE: half = {s[0], s[0], s[0]}; break;
      default: half = Eigen::Vector3d::Constant(model->geom_rbound[g]); break;
    }
    const Eigen::Vector3d e = r.cwiseAbs() * half;
    return {c - e, c + e};
  }
  bool geom_collides(int g) const { return model->geom_contype[g] != 0 || model->geom_conaffinity[g] != 0; }
  /// The world box of everything named `idx` (including its parts).
  Aabb aabb_of(int idx) const {
    Aabb box{Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
             Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity())};
    for (int g = 0; g < model->ngeom; ++g) {
      if (!geom_collides(g)) continue;
      if (belongs(geom_item(g), idx)) box = box.merged(geom_aabb(g));
    }
    return box;
  }
  int body_of(int idx) const {
    const std::string& b = is_part(idx) ? layout.parts[static_cast<std::size_t>(idx) - layout.items.size()].body
                                        : layout.items[static_cast<std::size_t>(idx)].body;
    return mj_name2id(model, mjOBJ_BODY, b.c_str());
  }
  /// The articulated part behind a name: itself, or the first part of an item (a button's cap).
  int articulation(int idx) const {
    if (idx < 0 || is_part(idx)) return idx;
    for (std::size_t i = layout.items.size(); i < names.size(); ++i)
      if (name_owner[i] == idx) return static_cast<int>(i);
    return -1;
  }
  /// Names shown to planners: unique (a button's cap shares the button's name).
  std::vector<std::string> public_names() const {
    std::vector<std::string> out;
    for (const auto& n : names)
      if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
    return out;
  }
  double joint_value(int idx) const {
    const int j = name_joint[static_cast<std::size_t>(idx)];
    return j >= 0 ? data->qpos[model->jnt_qposadr[j]] : 0.0;
  }

  // ---- contacts ----
  struct ContactFacts {
    std::set<std::pair<int, int>> touching;  // finest names (and kTableItem / kGripperItem), both orders
    std::set<int> on_left, on_right;         // names touched by each finger
  };
  ContactFacts contacts() const {
    ContactFacts f;
    for (int i = 0; i < data->ncon; ++i) {
      const mjContact& c = data->contact[i];
      if (c.dist > 0.002) continue;  // within the margin, not touching
      const int a = geom_item(c.geom1), b = geom_item(c.geom2);
      const int ba = model->geom_bodyid[c.geom1], bb = model->geom_bodyid[c.geom2];
      f.touching.insert({a, b});
      f.touching.insert({b, a});
      if (ba == finger_left_body) f.on_left.insert(b);
      if (bb == finger_left_body) f.on_left.insert(a);
      if (ba == finger_right_body) f.on_right.insert(b);
      if (bb == finger_right_body) f.on_right.insert(a);
    }
    return f;
  }
  bool touching(const ContactFacts& f, int a, int b) const {
    for (const auto& [x, y] : f.touching)
      if (belongs(x, a) && belongs(y, b)) return true;
    return false;
  }
  int held(const ContactFacts& f) const {
    for (int n : f.on_left)
      if (n >= 0 && f.on_right.count(n) && is_movable(n)) return n;
    return -1;
  }

  // ---- stepping ----
  void step_once() {
    checked(data, [&] { mj_step(model, data); });
    world_changed();
    // Buttons register a press when pushed most of the way, like real ones.
    for (std::size_t i = layout.items.size(); i < names.size(); ++i) {
      const auto kind = layout.items[static_cast<std::size_t>(name_owner[i])].spec->kind;
      if (kind == Kind::button && joint_value(static_cast<int>(i)) < 0.7 * name_open_value[i]) pressed_latch[i] = true;
    }
    // Collisions: the gripper pressing on the table or a fixture, or its palm on
    // anything. Fingers squeezing or pushing movable objects is manipulation.
    // The force is low-passed over ~20 ms, as a wrist force sensor would be,
    // so single-step impact spikes of light parts do not count.
    double step_force = 0.0;
    std::string step_with;
    for (int i = 0; i < data->ncon; ++i) {
      const mjContact& c = data->contact[i];
      const bool g1 = geom_item(c.geom1) == kGripperItem, g2 = geom_item(c.geom2) == kGripperItem;
      if (g1 == g2) continue;
      const int gripper_geom = g1 ? c.geom1 : c.geom2;
      const int other = geom_item(g1 ? c.geom2 : c.geom1);
      const bool palm = model->geom_bodyid[gripper_geom] == palm_body;
      if (!palm && other >= 0 && is_movable(other)) continue;
      mjtNum force[6];
      mj_contactForce(model, data, i, force);
      step_force += std::abs(force[0]);
      if (step_with.empty()) step_with = other >= 0 ? names[static_cast<std::size_t>(other)] : other == kTableItem ? "table" : "scene";
    }
    const double alpha = std::min(1.0, model->opt.timestep / 0.02);
    filtered_gripper_force += alpha * (step_force - filtered_gripper_force);
    if (filtered_gripper_force > max_gripper_force) {
      max_gripper_force = filtered_gripper_force;
      collision_with = step_with;
    }
    update_lamp_colour();
    if (render_ready && options.frame_rate_hz > 0 && data->time + 1e-9 >= next_frame_time) {
      record_frame();
      next_frame_time += 1.0 / options.frame_rate_hz;
    }
  }
  void update_lamp_colour() {
    world_changed();
    for (std::size_t k = 0; k < layout.parts.size(); ++k) {
      const auto& owner = layout.items[static_cast<std::size_t>(layout.parts[k].owner)];
      if (owner.spec->kind != Kind::lamp) continue;
      const int shade = mj_name2id(model, mjOBJ_GEOM, (owner.body + "_shade").c_str());
      const bool on = joint_value(static_cast<int>(layout.items.size() + k)) > 0.0;
      const float rgb[3] = {on ? 1.0f : 0.35f, on ? 0.92f : 0.35f, on ? 0.45f : 0.33f};
      for (int c = 0; c < 3; ++c) model->geom_rgba[4 * shade + c] = rgb[c];
    }
  }
  void record_frame() {
    auto v = render_view("front", false);
    if (v) {
      v->color.step_index = current_step;
      frames.push_back(std::move(v->color));
    }
    if (options.wrist_camera) {
      auto w = render_view("wrist", false);
      if (w) {
        w->color.step_index = current_step;
        frames.push_back(std::move(w->color));
      }
    }
  }

  // ---- rendering ----
  Result<CameraModel> camera_model(std::string_view name) const {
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

  struct RawView {
    Frame color;
    std::vector<float> depth;      // metric, top row first
    std::vector<int> geom;         // geom id per pixel or -1
  };
  Result<RawView> render_raw(std::string_view camera, bool with_segmentation) {
    if (!render_ready) return make_error(ErrorCode::unsupported, "sim: rendering is off for this environment");
    const int id = mj_name2id(model, mjOBJ_CAMERA, std::string(camera).c_str());
    if (id < 0) return make_error(ErrorCode::not_found, "sim: no camera '" + std::string(camera) + "'");
    if (!gl->make_current()) return make_error(ErrorCode::environment_error, "sim: cannot make the GL context current");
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

  // The perception cameras' renders (depth + segmentation) of the current world
  // state, shared by every detect() and scene_points() until the world changes:
  // an executor detects every object several times between two motions.
  static constexpr std::array<const char*, 2> kPerceptionCameras{"front", "overhead"};
  std::array<std::optional<RawView>, kPerceptionCameras.size()> perception_views;
  std::uint64_t perception_version = ~std::uint64_t{0};

  Result<const RawView*> perception_view(std::size_t camera) {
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

  Result<RenderedView> render_view(std::string_view camera, bool with_segmentation) {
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

  /// Back-projects the pixels accepted by `keep(geom)` from the perception cameras.
  template <class Keep>
  Result<PointCloud> observe(Keep keep) {
    PointCloud cloud;
    for (std::size_t cam = 0; cam < kPerceptionCameras.size(); ++cam) {
      const char* camera = kPerceptionCameras[cam];
      auto view = perception_view(cam);
      if (!view) return view.error();
      const RawView* raw = *view;
      auto cm = camera_model(camera);
      const int w = options.image_width, h = options.image_height;
      const double f = 0.5 * h / std::tan(0.5 * cm->fovy_degrees * 3.14159265358979323846 / 180.0);
      auto point_at = [&](int r, int c) -> std::optional<Eigen::Vector3d> {
        if (r < 0 || c < 0 || r >= h || c >= w) return std::nullopt;
        const std::size_t i = static_cast<std::size_t>(r) * w + c;
        if (!keep(raw->geom[i]) || !std::isfinite(raw->depth[i])) return std::nullopt;
        const double z = raw->depth[i];
        const Eigen::Vector3d p_cam((c + 0.5 - 0.5 * w) / f * z, (0.5 * h - (r + 0.5)) / f * z, -z);
        return cm->position + cm->rotation * p_cam;
      };
      for (int r = 0; r < h; ++r)
        for (int c = 0; c < w; ++c) {
          auto p = point_at(r, c);
          if (!p) continue;
          // Normal from neighbouring pixels of the same surface, facing the camera.
          auto right = point_at(r, c + 1), down = point_at(r + 1, c);
          if (!right) right = point_at(r, c - 1);
          if (!down) down = point_at(r - 1, c);
          Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
          if (right && down) {
            Eigen::Vector3d cand = (*right - *p).cross(*down - *p);
            if (cand.norm() > 1e-12) {
              cand.normalize();
              if (cand.dot(cm->position - *p) < 0) cand = -cand;
              n = cand;
            }
          }
          cloud.points.push_back(*p);
          cloud.normals.push_back(n);
        }
    }
    return cloud;
  }

  /// Ground-truth surface samples of the accepted geoms (boxes and cylinders), ~1 cm apart.
  template <class Keep>
  PointCloud ground_truth(Keep keep) const {
    PointCloud cloud;
    const double spacing = 0.01;
    for (int g = 0; g < model->ngeom; ++g) {
      if (!geom_collides(g) || !keep(g)) continue;
      const Eigen::Vector3d c = to_vec(data->geom_xpos + 3 * g);
      const Eigen::Matrix3d r = to_mat(data->geom_xmat + 9 * g);
      const mjtNum* s = model->geom_size + 3 * g;
      auto add = [&](const Eigen::Vector3d& local, const Eigen::Vector3d& normal) {
        cloud.points.push_back(c + r * local);
        cloud.normals.push_back(r * normal);
      };
      if (model->geom_type[g] == mjGEOM_BOX) {
        for (int axis = 0; axis < 3; ++axis) {
          const int u = (axis + 1) % 3, v = (axis + 2) % 3;
          const int nu = std::max(1, static_cast<int>(2 * s[u] / spacing)), nv = std::max(1, static_cast<int>(2 * s[v] / spacing));
          for (int side : {-1, 1})
            for (int i = 0; i <= nu; ++i)
              for (int j = 0; j <= nv; ++j) {
                Eigen::Vector3d p, n = Eigen::Vector3d::Zero();
                p[axis] = side * s[axis];
                p[u] = -s[u] + 2 * s[u] * i / nu;
                p[v] = -s[v] + 2 * s[v] * j / nv;
                n[axis] = side;
                add(p, n);
              }
        }
      } else if (model->geom_type[g] == mjGEOM_CYLINDER) {
        const int around = std::max(8, static_cast<int>(2 * 3.14159 * s[0] / spacing));
        const int along = std::max(1, static_cast<int>(2 * s[1] / spacing));
        for (int i = 0; i < around; ++i) {
          const double a = 2 * 3.14159265358979 * i / around;
          const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0);
          for (int j = 0; j <= along; ++j) add(radial * s[0] + Eigen::Vector3d(0, 0, -s[1] + 2 * s[1] * j / along), radial);
          for (int k = 0; k <= static_cast<int>(s[0] / spacing); ++k) {
            const double rr = s[0] * k / std::max(1, static_cast<int>(s[0] / spacing));
            add(radial * rr + Eigen::Vector3d(0, 0, s[1]), Eigen::Vector3d::UnitZ());
            add(radial * rr - Eigen::Vector3d(0, 0, s[1]), -Eigen::Vector3d::UnitZ());
          }
        }
      }
    }
    return cloud;
  }

  bool use_ground_truth() const { return options.ground_truth_perception || !render_ready; }

  // ---- predicates ----
  struct Facts {
    ContactFacts contacts;
    int held = -1;
    std::vector<Aabb> boxes;
  };
  Facts facts() const {
    Facts f;
    f.contacts = contacts();
    f.held = held(f.contacts);
    for (std::size_t i = 0; i < names.size(); ++i) f.boxes.push_back(aabb_of(static_cast<int>(i)));
    return f;
  }
  const Region* region(const std::string& n) const {
    for (const auto& r : spec->regions)
      if (r.name == n) return &r;
    return nullptr;
  }
  bool in_region(const Eigen::Vector3d& p, const Region& r) const {
    Eigen::Vector2d local = p.head<2>();
    if (r.target != "table") {
      const int t = name_index(r.target);
      if (t < 0) return false;
      const int body = body_of(t);
      const Eigen::Matrix3d rot = to_mat(data->xmat + 9 * body);
      local = (rot.transpose() * (p - to_vec(data->xpos + 3 * body))).head<2>();
    }
    for (const auto& range : r.ranges)
      if (local.x() >= range[0] - 0.01 && local.x() <= range[2] + 0.01 && local.y() >= range[1] - 0.01 &&
          local.y() <= range[3] + 0.01)
        return true;
    return false;
  }

  bool evaluate(const GoalNode& node, const Facts& f) const {
    switch (node.op) {
      case GoalNode::Op::all:
        return std::all_of(node.children.begin(), node.children.end(), [&](const GoalNode& c) { return evaluate(c, f); });
      case GoalNode::Op::any:
        return std::any_of(node.children.begin(), node.children.end(), [&](const GoalNode& c) { return evaluate(c, f); });
      case GoalNode::Op::negate: return !evaluate(node.children.front(), f);
      case GoalNode::Op::leaf: break;
    }
    const std::string& p = node.predicate;
    const int a = name_index(node.args[0]);
    const int b = node.args.size() > 1 ? name_index(node.args[1]) : -1;
    const bool b_is_table = node.args.size() > 1 && node.args[1] == "table";
    if (a < 0) return false;
    const Aabb& A = f.boxes[static_cast<std::size_t>(a)];
    const Eigen::Vector3d ca = A.center();
    const bool free_a = f.held != a;
    if (p == "Grasped") return f.held == a;
    if (p == "Lifted") return A.min.z() > initial_min_z[static_cast<std::size_t>(a)] + 0.05;
    if (p == "Open" || p == "Close" || p == "Pressed" || p == "TurnOn" || p == "TurnOff") {
      const int part = articulation(a);
      if (part < 0) return false;
      if (p == "Open") return joint_value(part) >= 0.6 * name_open_value[static_cast<std::size_t>(part)];
      if (p == "Close") return joint_value(part) <= 0.015;
      if (p == "Pressed") return pressed_latch[static_cast<std::size_t>(part)];
      return (joint_value(part) > 0.0) == (p == "TurnOn");
    }
    if (p == "InRegion") {
      const Region* r = region(node.args[1]);
      return r && free_a && in_region(ca, *r);
    }
    if (b_is_table && p == "On") return free_a && A.min.z() < 0.02 && touching(f.contacts, a, kTableItem);
    if (b < 0) return false;
    const Aabb& B = f.boxes[static_cast<std::size_t>(b)];
    const Eigen::Vector3d cb = B.center();
    auto inside_xy = [&](double margin) {
      return ca.x() >= B.min.x() - margin && ca.x() <= B.max.x() + margin && ca.y() >= B.min.y() - margin &&
             ca.y() <= B.max.y() + margin;
    };
    const bool same_surface = std::abs(A.min.z() - B.min.z()) < 0.03;
    if (p == "On") return free_a && touching(f.contacts, a, b) && inside_xy(0.0) && A.min.z() > B.max.z() - 0.035;
    // In: centred over the container with its base between the container's floor and rim.
    if (p == "In") return free_a && inside_xy(-0.005) && A.min.z() >= B.min.z() - 0.01 && A.min.z() <= B.max.z() - 0.005;
    if (p == "NextTo") {
      const double gx = std::max({0.0, B.min.x() - A.max.x(), A.min.x() - B.max.x()});
      const double gy = std::max({0.0, B.min.y() - A.max.y(), A.min.y() - B.max.y()});
      return free_a && same_surface && std::hypot(gx, gy) < 0.06;
    }
    if (p == "LeftOf") return free_a && same_surface && ca.y() < B.min.y() && std::abs(ca.x() - cb.x()) < 0.2;
    if (p == "RightOf") return free_a && same_surface && ca.y() > B.max.y() && std::abs(ca.x() - cb.x()) < 0.2;
    if (p == "InFrontOf") return free_a && same_surface && ca.x() > B.max.x() && std::abs(ca.y() - cb.y()) < 0.2;
    if (p == "Behind") return free_a && same_surface && ca.x() < B.min.x() && std::abs(ca.y() - cb.y()) < 0.2;
    return false;
  }

  EndEffectorState end_effector(const ContactFacts& f) const {
    EndEffectorState ee;
    ee.pose.position = to_vec(data->xpos + 3 * palm_body);
    const mjtNum* q = data->xquat + 4 * palm_body;
    ee.pose.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    const double ql = data->qpos[model->jnt_qposadr[mj_name2id(model, mjOBJ_JOINT, "finger_left_slide")]];
    const double qr = data->qpos[model->jnt_qposadr[mj_name2id(model, mjOBJ_JOINT, "finger_right_slide")]];
    ee.gripper_opening = std::clamp((ql + qr) / (2 * kFingerTravel), 0.0, 1.0);
    const int h = held(f);
    if (h >= 0) ee.holding = names[static_cast<std::size_t>(h)];
    return ee;
  }
};

// ---------------------------------------------------------------------------

MujocoEnvironment::MujocoEnvironment(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MujocoEnvironment::~MujocoEnvironment() = default;

Result<std::unique_ptr<MujocoEnvironment>> MujocoEnvironment::create(MujocoEnvironmentOptions options) {
  if (options.image_width < 16 || options.image_height < 16 || options.image_width > 2048 || options.image_height > 2048)
    return make_error(ErrorCode::invalid_argument, "sim: image size must lie in [16, 2048] pixels");
  if (!(options.frame_rate_hz >= 0.0) || options.frame_rate_hz > 200.0)
    return make_error(ErrorCode::invalid_argument, "sim: frame_rate_hz must lie in [0, 200]");
  if (!(options.timestep > 0.0) || options.timestep > 0.01)
    return make_error(ErrorCode::invalid_argument, "sim: timestep must lie in (0, 0.01] s");
  if (!(options.max_linear_speed > 0.0) || !(options.max_angular_speed > 0.0) || !(options.reach_tolerance > 0.0) ||
      !(options.settle_time >= 0.0) || !(options.gripper_time >= 0.0) || !(options.collision_force > 0.0))
    return make_error(ErrorCode::invalid_argument, "sim: speeds, tolerances and times must be positive");
  auto impl = std::make_unique<Impl>();
  impl->options = std::move(options);
  if (impl->options.rendering) {
    auto gl = GlContext::create();
    if (!gl) return gl.error();
    impl->gl = std::move(*gl);
    log(LogLevel::debug, "sim.gl", "headless GL backend: " + impl->gl->backend());
  }
  return std::unique_ptr<MujocoEnvironment>(new MujocoEnvironment(std::move(impl)));
}

Result<SceneInfo> MujocoEnvironment::reset(const Task& task, std::uint64_t seed) {
  if (auto it = task.metadata.find("task_json"); it != task.metadata.end()) {
    auto def = parse_task(it->second);
    if (!def) return def.error();
    return reset(*def, seed);
  }
  if (auto it = task.metadata.find("task_file"); it != task.metadata.end()) {
    auto def = load_task_file(it->second);
    if (!def) return def.error();
    return reset(*def, seed);
  }
  if (task.id.empty()) return make_error(ErrorCode::invalid_argument, "sim: the task has no id");
  // The suite is read once per environment; later resets look ids up in memory.
  if (!impl_->suite_cache) {
    Result<std::vector<TaskDefinition>> suite = impl_->options.tasks_directory.empty()
                                                    ? load_builtin_suite()
                                                    : load_task_directory(impl_->options.tasks_directory);
    if (!suite) return suite.error();
    impl_->suite_cache = std::move(*suite);
  }
  for (const auto& def : *impl_->suite_cache)
    if (def.task.id == task.id) return reset(def, seed);
  return make_error(ErrorCode::not_found, "sim: no task '" + task.id + "' in the suite");
}

Result<SceneInfo> MujocoEnvironment::reset(const TaskDefinition& definition, std::uint64_t seed) {
  auto spec = parse_task_spec(definition.source_json);
  if (!spec) return spec.error();
  try {
    return impl_->load(*spec, seed);
  } catch (const MujocoFailure& e) {
    impl_->free_model();
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
}

GripperModel MujocoEnvironment::gripper_model() {
  // Matches the MJCF in scene.cpp: finger boxes 2.2 x 1.2 x 9 cm reaching 2 cm
  // below the TCP, the palm (4.4 x 13.2 x 2.8 cm) on top of them.
  GripperModel g;
  g.palm_half_extents = {0.022, 0.066, 0.014};
  g.finger_length = 0.09;
  g.tip_depth = 0.02;
  g.finger_thickness = 0.012;
  g.finger_depth = 0.022;
  g.max_opening = 2.0 * kFingerTravel;
  return g;
}

std::vector<std::string> MujocoEnvironment::object_names() const { return impl_->public_names(); }
Aabb MujocoEnvironment::workspace() const { return Impl::workspace(); }

Result<ObjectObservation> MujocoEnvironment::detect(std::string_view name) {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: detect() before reset()");
  const int idx = impl_->name_index(name);
  if (idx < 0) return make_error(ErrorCode::not_found, "sim: no object named '" + std::string(name) + "'");
  ObjectObservation obs;
  obs.name = std::string(name);
  auto keep = [&](int geom) { return geom >= 0 && impl_->belongs(impl_->geom_item(geom), idx); };
  if (impl_->use_ground_truth()) {
    obs.points = impl_->ground_truth(keep);
  } else {
    try {
      auto cloud = impl_->observe(keep);
      if (!cloud) return cloud.error();
      obs.points = std::move(*cloud);
    } catch (const MujocoFailure& e) {
      return make_error(ErrorCode::environment_error, std::string("sim: rendering failed: ") + e.what());
    }
  }
  if (obs.points.empty())
    return make_error(ErrorCode::not_found, "sim: '" + std::string(name) + "' is not visible from the cameras");
  obs.aabb = Aabb::of(obs.points.points);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), nsum = Eigen::Vector3d::Zero();
  for (const auto& p : obs.points.points) sum += p;
  for (const auto& n : obs.points.normals) nsum += n;
  obs.position = sum / static_cast<double>(obs.points.size());
  obs.normal = nsum.norm() > 1e-9 ? Eigen::Vector3d(nsum.normalized()) : Eigen::Vector3d::UnitZ();
  return obs;
}

PointCloud MujocoEnvironment::scene_points() {
  if (!impl_->model) return {};
  auto keep = [&](int geom) {
    const int it = impl_->geom_item(geom);
    return it >= 0 || it == kTableItem;
  };
  PointCloud raw;
  if (impl_->use_ground_truth()) {
    raw = impl_->ground_truth([&](int g) { return impl_->geom_item(g) >= 0; });
  } else {
    try {
      auto cloud = impl_->observe(keep);
      if (!cloud) {
        log(LogLevel::warning, "sim.perception", cloud.error().describe());
        return {};
      }
      raw = std::move(*cloud);
    } catch (const MujocoFailure& e) {
      log(LogLevel::warning, "sim.perception", e.what());
      return {};
    }
  }
  // One point per 1 cm voxel keeps collision checking cheap; keep the first seen.
  PointCloud out;
  std::unordered_map<std::int64_t, bool> seen;
  const Aabb ws = workspace();
  for (std::size_t i = 0; i < raw.points.size(); ++i) {
    const Eigen::Vector3d& p = raw.points[i];
    if (!ws.contains(p, 0.01)) continue;
    const auto key = (static_cast<std::int64_t>(std::floor(p.x() * 100)) + 1000) * 4000000 +
                     (static_cast<std::int64_t>(std::floor(p.y() * 100)) + 1000) * 2000 +
                     (static_cast<std::int64_t>(std::floor(p.z() * 100)) + 1000);
    if (!seen.emplace(key, true).second) continue;
    out.points.push_back(p);
    out.normals.push_back(raw.normals[i]);
  }
  return out;
}

EndEffectorState MujocoEnvironment::end_effector() const {
  if (!impl_->model) return {};
  return impl_->end_effector(impl_->contacts());
}

Result<FollowReport> MujocoEnvironment::follow(const Trajectory& trajectory, int step_index) {
  auto& s = *impl_;
  if (!s.model) return make_error(ErrorCode::invalid_argument, "sim: follow() before reset()");
  const Aabb ws = workspace();
  for (std::size_t i = 0; i < trajectory.waypoints.size(); ++i) {
    const auto& w = trajectory.waypoints[i];
    const std::string at = "sim: waypoint " + std::to_string(i) + ": ";
    if (!w.pose.is_finite() || !std::isfinite(w.gripper) || !std::isfinite(w.speed_scale))
      return make_error(ErrorCode::invalid_argument, at + "non-finite value");
    if (w.pose.orientation.norm() < 0.5) return make_error(ErrorCode::invalid_argument, at + "orientation is not a unit quaternion");
    if (w.gripper < 0.0 || w.gripper > 1.0) return make_error(ErrorCode::invalid_argument, at + "gripper must lie in [0, 1]");
    if (!(w.speed_scale > 0.0) || w.speed_scale > 1.0) return make_error(ErrorCode::invalid_argument, at + "speed_scale must lie in (0, 1]");
    if (!ws.contains(w.pose.position)) return make_error(ErrorCode::out_of_workspace, at + "outside the workspace");
  }
  FollowReport report;
  s.current_step = step_index;
  const double dt = s.model->opt.timestep;
  try {
    for (const auto& w : trajectory.waypoints) {
      s.max_gripper_force = 0.0;
      const Pose start = s.target;
      const Eigen::Quaterniond goal_q = w.pose.orientation.normalized();
      const double distance = (w.pose.position - start.position).norm();
      const double angle = start.orientation.angularDistance(goal_q);
      const double duration = std::max({distance / (s.options.max_linear_speed * w.speed_scale),
                                        angle / (s.options.max_angular_speed * w.speed_scale), dt});
      const int steps = static_cast<int>(std::ceil(duration / dt));
      for (int k = 1; k <= steps; ++k) {
        const double u = static_cast<double>(k) / steps;
        s.target.position = start.position + u * (w.pose.position - start.position);
        s.target.orientation = start.orientation.slerp(u, goal_q);
        s.apply_target();
        s.step_once();
      }
      s.target.position = w.pose.position;
      s.target.orientation = goal_q;
      s.apply_target();
      auto error = [&] {
        return (to_vec(s.data->xpos + 3 * s.palm_body) - w.pose.position).norm();
      };
      const int settle_steps = static_cast<int>(s.options.settle_time / dt);
      for (int k = 0; k < settle_steps && error() > 0.3 * s.options.reach_tolerance; ++k) s.step_once();
      if (std::abs(w.gripper - s.gripper_command) > 1e-9) {
        s.gripper_command = w.gripper;
        s.apply_target();
        const int grip_steps = static_cast<int>(s.options.gripper_time / dt);
        for (int k = 0; k < grip_steps; ++k) s.step_once();
      }
      const WaypointOutcome outcome = s.max_gripper_force > s.options.collision_force ? WaypointOutcome::collided
                                      : error() > s.options.reach_tolerance            ? WaypointOutcome::stalled
                                                                                      : WaypointOutcome::reached;
      report.outcomes.push_back(outcome);
      if (outcome == WaypointOutcome::collided) {
        log(LogLevel::info, "sim.follow",
            "gripper collided with " + s.collision_with + " (" + std::to_string(s.max_gripper_force) + " N)");
        report.completed = false;
        break;
      }
    }
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
  if (s.data->warning[mjWARN_BADQACC].number > 0) {
    s.data->warning[mjWARN_BADQACC].number = 0;
    return make_error(ErrorCode::environment_error, "sim: the physics became unstable");
  }
  return report;
}

std::vector<Frame> MujocoEnvironment::frames() const { return impl_->frames; }
std::size_t MujocoEnvironment::frame_count() const { return impl_->frames.size(); }

bool MujocoEnvironment::success() {
  if (!impl_->model) return false;
  return impl_->evaluate(impl_->spec->goal, impl_->facts());
}

std::optional<SceneState> MujocoEnvironment::state() const {
  const auto& s = *impl_;
  if (!s.model) return std::nullopt;
  const auto f = s.facts();
  SceneState st;
  for (std::size_t i = 0; i < s.names.size(); ++i) {
    if (s.is_part(static_cast<int>(i)) && s.names[i] == s.names[static_cast<std::size_t>(s.name_owner[i])]) {
      st.joints[s.names[i]] = s.joint_value(static_cast<int>(i));
      continue;  // a button's cap: reported as the button
    }
    SceneState::Object o;
    o.name = s.names[i];
    const int body = s.body_of(static_cast<int>(i));
    o.pose.position = to_vec(s.data->xpos + 3 * body);
    const mjtNum* q = s.data->xquat + 4 * body;
    o.pose.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    o.aabb = f.boxes[i];
    st.objects.push_back(std::move(o));
    if (s.is_part(static_cast<int>(i))) st.joints[s.names[i]] = s.joint_value(static_cast<int>(i));
  }
  auto label = [&](int n) -> std::string {
    if (n >= 0) return s.names[static_cast<std::size_t>(n)];
    if (n == kTableItem) return "table";
    if (n == kGripperItem) return "gripper";
    return "";
  };
  std::set<std::pair<std::string, std::string>> pairs;
  for (const auto& [a, b] : f.contacts.touching) {
    const auto la = label(a), lb = label(b);
    if (la.empty() || lb.empty() || la >= lb) continue;
    pairs.insert({la, lb});
  }
  st.contacts.assign(pairs.begin(), pairs.end());
  if (f.held >= 0) st.held = s.names[static_cast<std::size_t>(f.held)];
  // Every node of the goal: leaves, their negations and conjunctions, and the whole goal.
  std::function<void(const GoalNode&)> walk = [&](const GoalNode& n) {
    st.predicates[describe(n)] = s.evaluate(n, f);
    for (const auto& c : n.children) walk(c);
  };
  walk(s.spec->goal);
  st.end_effector = s.end_effector(f.contacts);
  return st;
}

Result<void> MujocoEnvironment::idle(double seconds) {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: idle() before reset()");
  if (!(seconds >= 0.0) || seconds > 600.0) return make_error(ErrorCode::invalid_argument, "sim: idle seconds must lie in [0, 600]");
  try {
    const int steps = static_cast<int>(std::ceil(seconds / impl_->model->opt.timestep));
    for (int k = 0; k < steps; ++k) impl_->step_once();
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
  return ok();
}

Result<void> MujocoEnvironment::set_object_pose(std::string_view name, const Pose& pose) {
  auto& s = *impl_;
  if (!s.model) return make_error(ErrorCode::invalid_argument, "sim: set_object_pose() before reset()");
  if (!pose.is_finite() || pose.orientation.norm() < 0.5) return make_error(ErrorCode::invalid_argument, "sim: bad pose");
  const int idx = s.name_index(name);
  if (idx < 0) return make_error(ErrorCode::not_found, "sim: no object named '" + std::string(name) + "'");
  if (!s.is_movable(idx)) return make_error(ErrorCode::unsupported, "sim: '" + std::string(name) + "' is a fixture");
  const int j = s.name_joint[static_cast<std::size_t>(idx)];
  mjtNum* q = s.data->qpos + s.model->jnt_qposadr[j];
  const auto o = pose.orientation.normalized();
  const mjtNum values[7] = {pose.position.x(), pose.position.y(), pose.position.z(), o.w(), o.x(), o.y(), o.z()};
  std::copy(values, values + 7, q);
  std::fill_n(s.data->qvel + s.model->jnt_dofadr[j], 6, 0.0);
  try {
    checked(s.data, [&] { mj_forward(s.model, s.data); });
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
  s.world_changed();
  return ok();
}

Result<void> MujocoEnvironment::set_joint(std::string_view name, double value) {
  auto& s = *impl_;
  if (!s.model) return make_error(ErrorCode::invalid_argument, "sim: set_joint() before reset()");
  const int idx = s.articulation(s.name_index(name));
  if (s.name_index(name) < 0) return make_error(ErrorCode::not_found, "sim: no part named '" + std::string(name) + "'");
  if (idx < 0) return make_error(ErrorCode::unsupported, "sim: '" + std::string(name) + "' has no joint");
  const int j = s.name_joint[static_cast<std::size_t>(idx)];
  const double lo = s.model->jnt_range[2 * j], hi = s.model->jnt_range[2 * j + 1];
  if (!std::isfinite(value) || value < lo || value > hi)
    return make_error(ErrorCode::out_of_range, "sim: '" + std::string(name) + "' joint range is [" + std::to_string(lo) +
                                                   ", " + std::to_string(hi) + "]");
  s.data->qpos[s.model->jnt_qposadr[j]] = value;
  s.data->qvel[s.model->jnt_dofadr[j]] = 0.0;
  try {
    checked(s.data, [&] { mj_forward(s.model, s.data); });
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: MuJoCo failed: ") + e.what());
  }
  s.world_changed();
  return ok();
}

Result<RenderedView> MujocoEnvironment::render(std::string_view camera, bool segmentation) {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: render() before reset()");
  try {
    return impl_->render_view(camera, segmentation);
  } catch (const MujocoFailure& e) {
    return make_error(ErrorCode::environment_error, std::string("sim: rendering failed: ") + e.what());
  }
}

Result<CameraModel> MujocoEnvironment::camera(std::string_view camera) const {
  if (!impl_->model) return make_error(ErrorCode::invalid_argument, "sim: camera() before reset()");
  return impl_->camera_model(camera);
}

std::vector<std::string> MujocoEnvironment::goal_predicates() const {
  std::vector<std::string> out;
  if (!impl_->spec) return out;
  std::vector<const GoalNode*> leaves;
  collect_leaves(impl_->spec->goal, leaves);
  for (const auto* l : leaves) out.push_back(describe(*l));
  return out;
}

double MujocoEnvironment::sim_time() const { return impl_->data ? impl_->data->time : 0.0; }
const std::string& MujocoEnvironment::scene_xml() const { return impl_->layout.xml; }

}  // namespace vireskill::sim
