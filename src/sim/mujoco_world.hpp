#pragma once
// Private: the MuJoCo world's state, MujocoEnvironment::Impl, shared by the
// units that implement it:
//   mujoco_loading.cpp     a task -> MJCF -> model and data, the name registry
//   mujoco_physics.cpp     geometry, contacts, stepping, frames
//   mujoco_perception.cpp  cameras, renders (shared until the world changes)
//   mujoco_predicates.cpp  the goal's facts and predicates
//   mujoco_environment.cpp the Environment API over them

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
#include "vireskill/motion/arm_planner.hpp"
#include "sim/mujoco_errors.hpp"
#include "sim/task_spec.hpp"
#include "vireskill/core/log.hpp"
#include "vireskill/sim/mujoco_environment.hpp"

namespace vireskill::sim {

namespace detail {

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

inline Eigen::Vector3d to_vec(const mjtNum* v) { return {v[0], v[1], v[2]}; }
inline Eigen::Matrix3d to_mat(const mjtNum* m) {
  Eigen::Matrix3d r;
  r << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8];
  return r;
}

}  // namespace detail

using namespace detail;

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
  // The Panda (options.robot == "panda"): its joints' qpos / dof addresses, its
  // servos, its model (IK of each TCP target) and the base's place.
  std::optional<RobotModel> arm;
  std::vector<int> arm_qpos, arm_dof, arm_act;
  Eigen::Isometry3d arm_base = Eigen::Isometry3d::Identity();
  Eigen::VectorXd arm_q;  // the servos' current target, the next IK's seed
  [[nodiscard]] bool has_arm() const { return arm.has_value(); }
  [[nodiscard]] double travel() const { return finger_travel(has_arm() ? RobotKind::panda : RobotKind::floating); }

  std::vector<int> item_of_geom;           // geom id -> geom_item()
  std::uint64_t world_version = 0;         // see world_changed()

  std::vector<Frame> frames;
  double next_frame_time = 0.0;
  bool frames_wanted = true;  // set_frame_recording(): evaluation turns frames off
  int current_step = -1;
  double gripper_command = 1.0;
  Pose target;
  double max_gripper_force = 0.0;  // during the current waypoint
  std::string collision_with;      // what that force came from
  double filtered_gripper_force = 0.0;

  ~Impl() { free_model(); }

  void free_model();

  int name_index(std::string_view n) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return static_cast<int>(i);
    return -1;
  }
  bool is_part(int idx) const { return name_owner[static_cast<std::size_t>(idx)] >= 0; }
  bool is_movable(int idx) const {
    return !is_part(idx) && !layout.items[static_cast<std::size_t>(idx)].spec->fixture;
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
  void build_geom_items();
  /// Called whenever the world may look different: the perception renders are stale.
  void world_changed() { ++world_version; }

  // ---- loading ----
  Result<SceneInfo> load(const TaskSpec& task_spec, std::uint64_t seed);

  /// The table's extent up to 0.7 m (before any task is loaded: the built-in table).
  Aabb workspace() const {
    const double hx = spec ? spec->table_half[0] : kTableHalfX, hy = spec ? spec->table_half[1] : kTableHalfY;
    return {Eigen::Vector3d(-hx, -hy, kWorkspaceMinZ), Eigen::Vector3d(hx, hy, 0.7)};
  }

  void apply_target();
  void apply_joints(const Eigen::VectorXd& q);  // the arm's servo targets (and the gripper's)
  /// The arm's servo targets, one per control step, that move the tool from
  /// `start` to `goal` in at least `steps` steps: the straight line through IK
  /// when it is continuous within the joints' speed limits (`speed_scale` of
  /// them), else a joint-space move to the goal's IK solution nearest the arm's
  /// configuration. Empty when the arm cannot reach `goal`.
  /// `straight` (when given) says whether the path is the straight line through IK.
  std::vector<Eigen::VectorXd> arm_path(const Pose& start, const Pose& goal, int steps, double speed_scale,
                                        bool* straight_line = nullptr) const;
  /// The configuration that puts the tool at `goal`: from the current one, then
  /// from home, then the nearest of a few random starts' solutions.
  std::optional<Eigen::VectorXd> arm_solve(const Pose& goal) const;

  // ---- geometry ----
  Aabb geom_aabb(int g) const;
  bool geom_collides(int g) const { return model->geom_contype[g] != 0 || model->geom_conaffinity[g] != 0; }
  /// The world box of everything named `idx` (including its parts).
  Aabb aabb_of(int idx) const;
  int body_of(int idx) const {
    const std::string& b = is_part(idx) ? layout.parts[static_cast<std::size_t>(idx) - layout.items.size()].body
                                        : layout.items[static_cast<std::size_t>(idx)].body;
    return mj_name2id(model, mjOBJ_BODY, b.c_str());
  }
  /// The articulated part behind a name: itself, or the first part of an item (a button's cap).
  int articulation(int idx) const;
  /// Names shown to planners: unique (a button's cap shares the button's name).
  std::vector<std::string> public_names() const;
  double joint_value(int idx) const {
    const int j = name_joint[static_cast<std::size_t>(idx)];
    return j >= 0 ? data->qpos[model->jnt_qposadr[j]] : 0.0;
  }

  // ---- contacts ----
  struct ContactFacts {
    std::set<std::pair<int, int>> touching;  // finest names (and kTableItem / kGripperItem), both orders
    std::set<int> on_left, on_right;         // names touched by each finger
  };
  ContactFacts contacts() const;
  /// ", touching: <robot geom> on <what>, ..." for the robot's contacts now
  /// (empty without any): why a waypoint stalled, in its log line.
  std::string robot_contacts() const;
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
  void step_once();
  void update_lamp_colour();
  void record_frame();

  // ---- rendering ----
  Result<CameraModel> camera_model(std::string_view name) const;

  struct RawView {
    Frame color;
    std::vector<float> depth;      // metric, top row first
    std::vector<int> geom;         // geom id per pixel or -1
  };
  Result<RawView> render_raw(std::string_view camera, bool with_segmentation);

  // The perception cameras' renders (depth + segmentation) of the current world
  // state, shared by every detect() and scene_points() until the world changes:
  // an executor detects every object several times between two motions.
  static constexpr std::array<const char*, 2> kPerceptionCameras{"front", "overhead"};
  std::array<std::optional<RawView>, kPerceptionCameras.size()> perception_views;
  std::uint64_t perception_version = ~std::uint64_t{0};

  Result<const RawView*> perception_view(std::size_t camera);

  Result<RenderedView> render_view(std::string_view camera, bool with_segmentation);
  /// A frame as the recording camera gives it: colour, and with
  /// options.record_perception (or `perception`) depth in mm, labelled instance masks and the camera.
  Result<Frame> recorded_frame(std::string_view camera, bool perception);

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
          cloud.points.push_back(*p);
          cloud.normals.push_back(pixel_normal(*p, right, down, cm->position));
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
  Facts facts() const;
  const Region* region(const std::string& n) const {
    for (const auto& r : spec->regions)
      if (r.name == n) return &r;
    return nullptr;
  }
  bool in_region(const Eigen::Vector3d& p, const Region& r) const;

  bool evaluate(const GoalNode& node, const Facts& f) const;
  /// A region as LIBERO's goal checks see it: a box site (centre, rotation, half
  /// sizes) and the item it belongs to (-1: a table zone).
  struct Zone {
    Eigen::Vector3d centre;
    Eigen::Matrix3d rotation;
    Eigen::Vector3d half;
    int owner;
  };
  std::optional<Zone> libero_zone(const std::string& region) const;
  /// The part (name index) whose joint moves a site region (a drawer's inside), or -1.
  int region_part(const Region& r) const;
  /// A leaf as LIBERO's object states decide it (TaskSpec::libero_semantics).
  bool evaluate_libero(const GoalNode& leaf, const Facts& f) const;
  /// LIBERO's object position: the asset's root body (robosuite's "<name>_main").
  Eigen::Vector3d libero_position(int item) const;
  /// The joint values LIBERO's Open/Close/TurnOn/TurnOff read for `name`: a
  /// site region reads the joints of the bodies carrying its site, an item all its joints.
  std::vector<double> libero_joint_values(const std::string& name, const LiberoArticulation** rules) const;

  EndEffectorState end_effector(const ContactFacts& f) const;
};

}  // namespace vireskill::sim
