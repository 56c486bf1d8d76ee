// The VoxPoser API bound into lmp::Globals (see voxposer_api.hpp).

#include "vireskill/lmp/voxposer_api.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include <Eigen/Geometry>

#include "vireskill/core/log.hpp"

namespace vireskill::lmp {
namespace {

constexpr double kPi = 3.14159265358979323846;

Error code_error(std::string message) { return make_error(ErrorCode::code_error, std::move(message)); }

std::string_view low_level_function(LmpKind kind) {
  switch (kind) {
    case LmpKind::parse_query_obj: return "parse_query_obj";
    case LmpKind::affordance: return "get_affordance_map";
    case LmpKind::avoidance: return "get_avoidance_map";
    case LmpKind::rotation: return "get_rotation_map";
    case LmpKind::velocity: return "get_velocity_map";
    case LmpKind::gripper: return "get_gripper_map";
    default: return "lmp";
  }
}

std::string_view map_word(LmpKind kind) {
  switch (kind) {
    case LmpKind::affordance: return "affordance";
    case LmpKind::avoidance: return "avoidance";
    case LmpKind::rotation: return "rotation";
    case LmpKind::velocity: return "velocity";
    case LmpKind::gripper: return "gripper";
    default: return "affordance";
  }
}

std::optional<double> number_of(const Value& v) {
  if (!v.is_number()) return std::nullopt;
  return v.as_double();
}

// A vector of `n` finite numbers from a list, tuple or np array.
Result<std::vector<double>> numbers_of(const Value& v, std::size_t n, std::string_view what) {
  std::vector<double> out;
  if (v.kind() == ValueKind::array) {
    out = v.array_values();
  } else if (v.kind() == ValueKind::list || v.kind() == ValueKind::tuple) {
    for (const auto& item : v.items()) {
      auto d = number_of(item);
      if (!d) return code_error(std::string(what) + " must contain numbers, got " + std::string(item.type_name()));
      out.push_back(*d);
    }
  } else {
    return code_error(std::string(what) + " must be a list, tuple or np.array of " + std::to_string(n) +
                      " numbers, got " + std::string(v.type_name()));
  }
  if (out.size() != n)
    return code_error(std::string(what) + " must have " + std::to_string(n) + " numbers, got " + std::to_string(out.size()));
  for (double d : out)
    if (!std::isfinite(d)) return code_error(std::string(what) + " contains a NaN or infinite number");
  return out;
}

Result<Eigen::Vector3d> vec3_of(const Value& v, std::string_view what) {
  auto n = numbers_of(v, 3, what);
  if (!n) return std::move(n).error();
  return Eigen::Vector3d((*n)[0], (*n)[1], (*n)[2]);
}

/// A list or tuple of strings; nullopt for anything else.
std::optional<std::vector<std::string>> string_list_of(const Value& v) {
  if (v.kind() != ValueKind::list && v.kind() != ValueKind::tuple) return std::nullopt;
  std::vector<std::string> out;
  for (const auto& item : v.items()) {
    if (item.kind() != ValueKind::string) return std::nullopt;
    out.push_back(item.as_string());
  }
  return out;
}

Result<Eigen::Quaterniond> quat_of(const Value& v, std::string_view what) {
  auto n = numbers_of(v, 4, what);
  if (!n) return std::move(n).error();
  Eigen::Quaterniond q((*n)[0], (*n)[1], (*n)[2], (*n)[3]);  // (w, x, y, z)
  if (q.norm() < 1e-9) return code_error(std::string(what) + " is a zero quaternion");
  return q.normalized();
}

Value quat_value(const Eigen::Quaterniond& q) { return Value::array({q.w(), q.x(), q.y(), q.z()}); }
Value vec_value(const Eigen::Vector3d& v) { return Value::array({v.x(), v.y(), v.z()}); }
Value voxel_value(const VoxelIndex& v) { return Value::array({double(v.x()), double(v.y()), double(v.z())}); }

Result<std::string> string_arg(const CallArgs& a, std::string_view fn) {
  if (auto r = a.expect(fn, 1, 1); !r) return std::move(r).error();
  if (a.positional[0].kind() != ValueKind::string)
    return code_error(std::string(fn) + "() takes a string, got " + std::string(a.positional[0].type_name()));
  return a.positional[0].as_string();
}

Result<int> axis_arg(const Value& v, std::string_view fn) {
  if (v.kind() == ValueKind::string) {
    const auto& s = v.as_string();
    if (s == "x") return 0;
    if (s == "y") return 1;
    if (s == "z") return 2;
  } else if (v.kind() == ValueKind::integer && v.as_int() >= 0 && v.as_int() <= 2) {
    return static_cast<int>(v.as_int());
  }
  return code_error(std::string(fn) + "(): axis must be 'x', 'y' or 'z', got " + v.repr());
}

}  // namespace

// ---------------------------------------------------------------- LmpProvider

LmpProvider::LmpProvider(const Skill& skill, Planner* generator, LmpContext context)
    : skill_(&skill), generator_(generator), context_(std::move(context)) {}

Result<std::string> LmpProvider::code(LmpKind kind, std::string_view query, std::string_view parent_query) {
  if (const std::string* c = skill_->find_code(kind, query)) return *c;
  LmpKey key{kind, std::string(query)};
  if (auto it = generated_.find(key); it != generated_.end()) return it->second;
  if (!generator_)
    return make_error(ErrorCode::cache_miss, "no " + std::string(to_string(kind)) + " program cached for query '" +
                                                 std::string(query) + "' (replay never calls a model)");
  LmpContext ctx = context_;
  ctx.parent_query = std::string(parent_query);
  ++calls_;
  auto r = generator_->generate_lmp(kind, query, ctx);
  if (!r) return std::move(r).error();
  for (const auto& [phase, u] : r->usage) usage_[phase] += u;
  generated_[key] = r->code;
  return std::move(r->code);
}

// ---------------------------------------------------------------- host objects

struct VoxPoserApi::Impl {
  Environment* env = nullptr;
  LmpProvider* provider = nullptr;
  ProgramCache* cache = nullptr;
  MotionBackend* backend = nullptr;
  VoxPoserApiConfig config;
  WorkspaceMapping mapping;
  Globals composer_globals;
  Globals low_level_globals;
  CallControl control;
  std::string parent_query;
  std::uint64_t epoch = 0;       // bumped after every motion: lazy values re-run
  std::size_t map_bytes = 0;
  int depth = 0;
  /// What each object was last seen as (config.remember_hidden_parts): the
  /// points remembered, and the box of what a frame showed where it now
  /// stands (what "has not moved" compares with: fixed while it has not, so
  /// a push in small steps is seen as a move once it adds up to 1 cm).
  struct Seen {
    std::vector<Eigen::Vector3d> points;
    Aabb frame_box;
  };
  std::map<std::string, Seen, std::less<>> seen;

  /// `points` (what the cameras see of `name` now) with the points seen
  /// before that are hidden now, when the object has not moved.
  std::vector<Eigen::Vector3d> with_hidden_parts(const std::string& name, std::vector<Eigen::Vector3d> points);

  explicit Impl(WorkspaceMapping m) : mapping(std::move(m)) {}

  GridShape shape() const { return mapping.shape(); }
  Result<void> charge_map(std::size_t bytes) {
    if (map_bytes + bytes > config.max_map_bytes)
      return code_error("voxel map budget spent: programs of this step allocated " + std::to_string(map_bytes >> 20) +
                        " MiB of maps (limit " + std::to_string(config.max_map_bytes >> 20) +
                        " MiB). Hint: create each map once and edit it in place.");
    map_bytes += bytes;
    return ok();
  }
  Result<RunResult> run(std::string_view source, const Globals& globals);
  /// `hidden`, when given, is set when the name is the scene's but the cameras cannot see it.
  Result<Value> detect(std::string_view name, bool* hidden = nullptr);
  Result<Value> empty_map(ValueMapKind kind);
  Result<Value> execute(const CallArgs& a);
  void bind();
};

/// A voxel map seen by programs: `m[x, y, z] = v`, `m[a:b, :, z] = v`, reads of one voxel, `m.shape`.
class MapObject final : public HostObject {
 public:
  MapObject(ValueMapKind kind, std::shared_ptr<ScalarMap> scalar) : kind_(kind), scalar_(std::move(scalar)) {}
  explicit MapObject(std::shared_ptr<RotationMap> rotation) : kind_(ValueMapKind::rotation), rotation_(std::move(rotation)) {}

  [[nodiscard]] std::string type_name() const override { return "voxel map"; }
  [[nodiscard]] std::string repr() const override {
    return "<" + std::string(kind_name()) + " voxel map " + shape().to_string() + ">";
  }
  [[nodiscard]] ValueMapKind kind() const { return kind_; }
  [[nodiscard]] const std::shared_ptr<ScalarMap>& scalar() const { return scalar_; }
  [[nodiscard]] const std::shared_ptr<RotationMap>& rotation() const { return rotation_; }
  [[nodiscard]] GridShape shape() const { return scalar_ ? scalar_->shape() : rotation_->shape(); }
  [[nodiscard]] std::string_view kind_name() const {
    switch (kind_) {
      case ValueMapKind::affordance: return "affordance";
      case ValueMapKind::avoidance: return "avoidance";
      case ValueMapKind::rotation: return "rotation";
      case ValueMapKind::velocity: return "velocity";
      case ValueMapKind::gripper: return "gripper";
    }
    return "value";
  }

  Result<Value> get_attr(std::string_view name, CallContext& ctx) override {
    if (name == "shape") {
      const auto s = shape();
      return Value::tuple({Value(s.nx), Value(s.ny), Value(s.nz)});
    }
    return HostObject::get_attr(name, ctx);
  }
  Result<std::int64_t> length(CallContext&) override { return shape().nx; }

  Result<Value> get_item(const Value& key, CallContext&) override {
    auto r = resolve(key);
    if (!r) return std::move(r).error();
    const auto& x = *r;
    for (const auto& a : x)
      if (a.stop - a.start != 1)
        return code_error("reading a block of a voxel map is not supported; read one voxel, e.g. m[x, y, z]");
    const VoxelIndex v(int(x[0].start), int(x[1].start), int(x[2].start));
    if (scalar_) return Value((*scalar_)[v]);
    const auto& q = (*rotation_)[v];
    return Value::array({q[0], q[1], q[2], q[3]});
  }

  Result<void> set_item(const Value& key, const Value& value, CallContext& ctx) override {
    auto r = resolve(key);
    if (!r) return std::move(r).error();
    if (ctx.control().should_stop()) return code_error("stopped");
    const auto& x = *r;
    if (scalar_) {
      auto d = number_of(value);
      if (!d) return code_error("a " + std::string(kind_name()) + " map voxel takes a number, not " +
                                std::string(value.type_name()));
      if (!std::isfinite(*d)) return code_error("voxel map values must be finite numbers, not NaN or infinity");
      fill(*scalar_, x, *d);
      return ok();
    }
    auto q = quat_of(value, "a rotation map voxel (a quaternion w, x, y, z)");
    if (!q) return std::move(q).error();
    fill(*rotation_, x, Quaternion4{q->w(), q->x(), q->y(), q->z()});
    return ok();
  }

 private:
  Result<std::array<IndexRange, 3>> resolve(const Value& key) const {
    auto parts = split_index(key);
    if (!parts) return std::move(parts).error();
    if (parts->size() != 3)
      return code_error("voxel maps take 3 indices [x, y, z], got " + std::to_string(parts->size()));
    std::array<IndexRange, 3> out;
    const auto s = shape();
    for (int a = 0; a < 3; ++a) {
      const auto& p = (*parts)[static_cast<std::size_t>(a)];
      for (const Value* b : {&p.index, &p.start, &p.stop, &p.step})
        if (b->kind() == ValueKind::real && !std::isfinite(b->as_double()))
          return code_error("voxel index on axis " + std::string(1, "xyz"[a]) + " is NaN or infinite");
      auto r = resolve_index(p, s.dim(a));
      if (!r) return std::move(r).error();
      if (r->step < 1) return code_error("negative slice steps are not supported on voxel maps");
      out[static_cast<std::size_t>(a)] = *r;
    }
    return out;
  }
  template <class T>
  static void fill(VoxelGrid<T>& g, const std::array<IndexRange, 3>& x, const T& v) {
    for (auto i = x[0].start; i < x[0].stop; i += x[0].step)
      for (auto j = x[1].start; j < x[1].stop; j += x[1].step)
        for (auto k = x[2].start; k < x[2].stop; k += x[2].step) g(int(i), int(j), int(k)) = v;
  }

  ValueMapKind kind_;
  std::shared_ptr<ScalarMap> scalar_;
  std::shared_ptr<RotationMap> rotation_;
};

/// An object observation in voxel coordinates: name, position, aabb, normal, occupancy_map.
class ObservationObject final : public HostObject {
 public:
  ObservationObject(VoxPoserApi::Impl* api, MovableObservation m, Eigen::Vector3d normal, std::vector<Eigen::Vector3d> points,
                    VoxelIndex aabb_min, VoxelIndex aabb_max)
      : api_(api), m_(std::move(m)), normal_(normal), points_(std::move(points)), lo_(aabb_min), hi_(aabb_max) {}

  [[nodiscard]] std::string type_name() const override { return "object observation"; }
  [[nodiscard]] std::string repr() const override { return "<object observation '" + m_.name + "'>"; }

  Result<Value> get_attr(std::string_view name, CallContext& ctx) override {
    if (name == "name") return Value(m_.name);
    if (name == "position") return voxel_value(m_.voxel);
    if (name == "aabb") return Value::tuple({voxel_value(lo_), voxel_value(hi_)});
    if (name == "normal") return vec_value(normal_);
    if (m_.end_effector) {  // the hand: its facts and its heading
      const GripperModel& g = api_->config.gripper;
      if (name == "max_opening_cm") return Value(100.0 * g.max_opening);
      if (name == "tip_depth_cm") return Value(100.0 * g.tip_depth);
      if (name == "palm_height_cm") return Value(100.0 * (g.finger_length - g.tip_depth));
      if (name == "palm_length_cm") return Value(200.0 * g.palm_half_extents.y());  // along the jaws' closing axis
      if (name == "palm_width_cm") return Value(200.0 * g.palm_half_extents.x());
      if (name == "yaw") {
        // The heading of the jaws' closing axis (the TCP's y) about world z.
        const Eigen::Vector3d y = api_->env->end_effector().pose.orientation.normalized() * Eigen::Vector3d::UnitY();
        return Value(std::atan2(y.y(), y.x()) - 0.5 * kPi);
      }
    } else if (name == "narrow_yaw" || name == "narrow_cm" || name == "long_cm" || name == "height_cm") {
      const Footprint f = footprint();
      if (name == "narrow_yaw") return Value(f.narrow_yaw);
      if (name == "narrow_cm") return Value(100.0 * f.narrow);
      if (name == "long_cm") return Value(100.0 * f.wide);
      return Value(100.0 * m_.world_aabb.extent().z());
    } else if (name == "top_aabb") {  // the voxel box of the top's points (a mug's rim without its handle)
      const std::vector<Eigen::Vector3d> top = top_points();
      if (top.empty()) return Value::tuple({voxel_value(lo_), voxel_value(hi_)});
      VoxelIndex lo = api_->mapping.world_to_voxel(top.front()), hi = lo;
      for (const auto& p : top) {
        const VoxelIndex v = api_->mapping.world_to_voxel(p);
        lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      }
      return Value::tuple({voxel_value(lo), voxel_value(hi)});
    } else if (name == "open_top") {
      return Value(has_opening());
    } else if (name == "front_normal") {
      return vec_value(front_normal_of(points_, normal_));
    } else if (name == "handle_aabb" || name == "handle_gap_cm" || name == "handle_depth_cm") {
      const std::optional<FrontHandle>& h = handle();
      if (!h) return Value();
      if (name == "handle_gap_cm") return Value(100.0 * h->gap);
      if (name == "handle_depth_cm") return Value(100.0 * h->depth);
      VoxelIndex lo = api_->mapping.world_to_voxel(h->points.front()), hi = lo;
      for (const auto& p : h->points) {
        const VoxelIndex v = api_->mapping.world_to_voxel(p);
        lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      }
      return Value::tuple({voxel_value(lo), voxel_value(hi)});
    } else if (name == "top_narrow_yaw" || name == "top_narrow_cm" || name == "top_long_cm") {
      const Footprint f = top_footprint();
      if (name == "top_narrow_yaw") return Value(f.narrow_yaw);
      if (name == "top_narrow_cm") return Value(100.0 * f.narrow);
      return Value(100.0 * f.wide);
    }
    if (name == "occupancy_map") {
      auto occ = occupancy();
      if (!occ) return std::move(occ).error();
      if (auto c = api_->charge_map(api_->shape().size() * sizeof(double)); !c) return std::move(c).error();
      auto g = ScalarMap::create(api_->shape(), 0.0);
      if (!g) return std::move(g).error();
      auto data = g->data();
      auto src = (*occ)->data();
      for (std::size_t i = 0; i < data.size(); ++i) data[i] = src[i] ? 1.0 : 0.0;
      return Value(std::shared_ptr<HostObject>(
          std::make_shared<MapObject>(ValueMapKind::avoidance, std::make_shared<ScalarMap>(std::move(g).value()))));
    }
    return HostObject::get_attr(name, ctx);
  }

  /// The observation for execute(); builds the occupancy voxels on first use.
  Result<MovableObservation> movable() {
    if (!m_.end_effector) {
      auto occ = occupancy();
      if (!occ) return std::move(occ).error();
      m_.occupancy = *occ;
    }
    return m_;
  }

  /// The voxel z of the highest of the object's points whose voxel x, y lie
  /// in [x0, x1] x [y0, y1]; nullopt when none do (top_within()).
  [[nodiscard]] std::optional<int> top_within(double x0, double y0, double x1, double y1) const {
    std::optional<int> top;
    for (const auto& p : points_) {
      if (!p.allFinite()) continue;
      const VoxelIndex v = api_->mapping.world_to_voxel(p);
      if (v.x() >= x0 && v.x() <= x1 && v.y() >= y0 && v.y() <= y1) top = std::max(top.value_or(v.z()), v.z());
    }
    return top;
  }

 private:
  Result<std::shared_ptr<const OccupancyMap>> occupancy() {
    if (occupancy_) return occupancy_;
    auto g = std::make_shared<OccupancyMap>();
    if (m_.end_effector) {
      if (auto r = g->reshape(api_->shape(), 0); !r) return std::move(r).error();
      (*g)[m_.voxel] = 1;
    } else if (auto r = points_to_voxel_map(points_, api_->mapping, *g); !r) {
      return std::move(r).error();
    }
    occupancy_ = g;
    return occupancy_;
  }

  /// The footprint from the object's points (its box's when it has too few).
  Footprint footprint() const {
    if (points_.size() >= 8) return footprint_of(points_);
    return footprint_of({m_.world_aabb.min, m_.world_aabb.max, {m_.world_aabb.min.x(), m_.world_aabb.max.y(), 0.0},
                         {m_.world_aabb.max.x(), m_.world_aabb.min.y(), 0.0}});
  }

  /// The footprint of the object's top: its points within 1 cm of the
  /// highest (a knob's grip above its base, a bottle's neck); the whole
  /// footprint when too few points are up there.
  Footprint top_footprint() const {
    const std::vector<Eigen::Vector3d> top = top_points();
    return top.empty() ? footprint() : footprint_of(top);
  }

  /// Whether the object shows an opening (a bowl, a mug, a basket): its top
  /// points ring most of its footprint (60 % of both sides) and what the
  /// camera sees inside that ring, around its middle, lies more than 1 cm
  /// lower (an inner floor: 80 % of those points). A closed box's middle is
  /// its top; a moka pot's highest points (its handle) span one side only.
  [[nodiscard]] bool has_opening() const {
    const std::vector<Eigen::Vector3d> top = top_points();
    if (top.empty()) return false;
    Aabb ring = Aabb::of(top);
    const Eigen::Vector3d whole = m_.world_aabb.extent();
    const Eigen::Vector3d span = ring.extent();
    if (span.x() < 0.6 * whole.x() || span.y() < 0.6 * whole.y()) return false;
    const Eigen::Vector3d mid = ring.center();
    std::vector<double> inside;
    for (const auto& p : points_)
      if (std::abs(p.x() - mid.x()) <= 0.2 * span.x() && std::abs(p.y() - mid.y()) <= 0.2 * span.y()) inside.push_back(p.z());
    if (inside.size() < 3) return false;
    // Nearly all of it (the 80th percentile: a stray point does not close it).
    const auto k = static_cast<std::ptrdiff_t>(inside.size() * 4 / 5);
    std::nth_element(inside.begin(), inside.begin() + k, inside.end());
    return inside[static_cast<std::size_t>(k)] < ring.max.z() - 0.01;
  }

  /// The handle on its front (front_handle_of), worked out once: a program
  /// reads its box, depth and gap one after another.
  const std::optional<FrontHandle>& handle() const {
    if (!handle_) handle_ = front_handle_of(points_, normal_);
    return *handle_;
  }

  /// The object's points within 1 cm of its highest; none when fewer than 8
  /// are up there (then its top is taken as the whole object).
  std::vector<Eigen::Vector3d> top_points() const {
    double high = -std::numeric_limits<double>::infinity();
    for (const auto& p : points_) high = std::max(high, p.z());
    std::vector<Eigen::Vector3d> top;
    for (const auto& p : points_)
      if (p.z() >= high - 0.01) top.push_back(p);
    if (top.size() < 8) top.clear();
    return top;
  }

  VoxPoserApi::Impl* api_;
  MovableObservation m_;
  Eigen::Vector3d normal_;
  std::vector<Eigen::Vector3d> points_;
  VoxelIndex lo_, hi_;
  std::shared_ptr<const OccupancyMap> occupancy_;
  mutable std::optional<std::optional<FrontHandle>> handle_;
};

/// The value of a low-level LMP call, evaluated when used (VoxPoser's lazy
/// wrapper): the program runs on first use after each motion.
class LazyLmpObject final : public HostObject {
 public:
  LazyLmpObject(VoxPoserApi::Impl* api, LmpKind kind, std::string query)
      : api_(api), kind_(kind), query_(std::move(query)) {}
  [[nodiscard]] std::string type_name() const override {
    return kind_ == LmpKind::parse_query_obj ? "object observation" : "voxel map";
  }
  [[nodiscard]] std::string repr() const override {
    return "<" + std::string(low_level_function(kind_)) + "('" + query_ + "')>";
  }
  [[nodiscard]] LmpKind kind() const { return kind_; }

  Result<Value> force() {
    if (evaluated_ && epoch_ == api_->epoch) return value_;
    if (api_->depth >= api_->config.max_lmp_depth)
      return code_error(std::string(low_level_function(kind_)) + "('" + query_ + "'): low-level programs nested deeper than " +
                        std::to_string(api_->config.max_lmp_depth) + " calls (a program that calls itself?)");
    auto code = api_->provider->code(kind_, query_, api_->parent_query);
    if (!code) return std::move(code).error();
    ++api_->depth;
    auto r = api_->run(*code, api_->low_level_globals);
    --api_->depth;
    const std::string who = std::string(low_level_function(kind_)) + "('" + query_ + "')";
    if (!r) {
      Error e = std::move(r).error();
      e.message = "in the program of " + who + ": " + e.message;
      return e;
    }
    Value v = r->result;
    // Unwrap a lazy value the program returned (e.g. ret_val = parse_query_obj('x')).
    while (auto* inner = dynamic_cast<LazyLmpObject*>(v.host())) {
      if (inner == this) return code_error(who + " returned itself");
      auto f = inner->force();
      if (!f) return std::move(f).error();
      v = *f;
    }
    if (auto e = check(v, who); !e) return std::move(e).error();
    value_ = v;
    evaluated_ = true;
    epoch_ = api_->epoch;
    return value_;
  }

  Result<Value> get_attr(std::string_view name, CallContext& ctx) override {
    auto v = force();
    if (!v) return std::move(v).error();
    return v->host()->get_attr(name, ctx);
  }
  Result<Value> get_item(const Value& key, CallContext& ctx) override {
    auto v = force();
    if (!v) return std::move(v).error();
    return v->host()->get_item(key, ctx);
  }
  Result<void> set_item(const Value& key, const Value& value, CallContext& ctx) override {
    auto v = force();
    if (!v) return std::move(v).error();
    return v->host()->set_item(key, value, ctx);
  }
  Result<std::int64_t> length(CallContext& ctx) override {
    auto v = force();
    if (!v) return std::move(v).error();
    return v->host()->length(ctx);
  }

 private:
  Result<void> check(const Value& v, const std::string& who) const {
    if (kind_ == LmpKind::parse_query_obj) {
      if (!dynamic_cast<ObservationObject*>(v.host()))
        return code_error(who + ": the program must set ret_val to an object observation (from detect(...)), got " +
                          std::string(v.type_name()));
      return ok();
    }
    auto* m = dynamic_cast<MapObject*>(v.host());
    const bool want_rotation = kind_ == LmpKind::rotation;
    if (!m || (m->kind() == ValueMapKind::rotation) != want_rotation)
      return code_error(who + ": the program must set ret_val to a " + (want_rotation ? "rotation" : "scalar") +
                        " voxel map (start from get_empty_" + std::string(map_word(kind_)) + "_map()), got " +
                        (m ? std::string(m->kind_name()) + " map" : std::string(v.type_name())));
    return ok();
  }

  VoxPoserApi::Impl* api_;
  LmpKind kind_;
  std::string query_;
  Value value_;
  bool evaluated_ = false;
  std::uint64_t epoch_ = 0;
};

// ---------------------------------------------------------------- the API

Result<RunResult> VoxPoserApi::Impl::run(std::string_view source, const Globals& globals) {
  RunOptions opts;
  opts.budgets = config.budgets;
  opts.control = control;
  auto r = run_source(*cache, source, globals, opts);
  // What programs print is for whoever debugs them: the log, at debug level.
  if (r && log_enabled(LogLevel::debug))
    for (const auto& line : r->printed) log(LogLevel::debug, "lmp.print", line);
  return r;
}

Result<Value> VoxPoserApi::Impl::detect(std::string_view name, bool* hidden) {
  const EndEffectorState ee = env->end_effector();
  MovableObservation m;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector3d> points;
  VoxelIndex lo, hi;
  if (name == "gripper" || name == "ee" || name == "end effector") {
    if (!ee.pose.is_finite()) return make_error(ErrorCode::environment_error, "the end-effector pose is not finite");
    m.name = "gripper";
    m.end_effector = true;
    m.world_position = ee.pose.position;
    m.voxel = mapping.world_to_voxel(ee.pose.position);
    m.world_aabb = Aabb{ee.pose.position, ee.pose.position};
    normal = ee.pose.orientation.normalized() * Eigen::Vector3d(0, 0, -1);  // the approach direction
    lo = hi = m.voxel;
  } else if (name == "table") {
    // VoxPoser: the workspace's xy inset by 10% on each side, z at the table top.
    const Aabb& ws = mapping.bounds();
    const double z = config.table_height.value_or(ws.min.z());
    const Eigen::Vector3d inset = 0.1 * ws.extent();
    m.name = "table";
    m.end_effector = false;
    m.world_aabb = Aabb{Eigen::Vector3d(ws.min.x() + inset.x(), ws.min.y() + inset.y(), z),
                        Eigen::Vector3d(ws.max.x() - inset.x(), ws.max.y() - inset.y(), z)};
    m.world_position = m.world_aabb.center();
    m.voxel = mapping.world_to_voxel(m.world_position);
    lo = mapping.world_to_voxel(m.world_aabb.min);
    hi = mapping.world_to_voxel(m.world_aabb.max);
    for (int i = 0; i <= 4; ++i)
      for (int j = 0; j <= 4; ++j)
        points.push_back(m.world_aabb.min + Eigen::Vector3d(i / 4.0, j / 4.0, 0).cwiseProduct(m.world_aabb.extent()));
  } else {
    auto obs = env->detect(name);
    if (!obs) {
      if (obs.error().code != ErrorCode::not_found) return std::move(obs).error();
      std::string names;
      bool known = false;
      for (const auto& n : env->object_names()) {
        names += (names.empty() ? "'" : ", '") + n + "'";
        known = known || n == name;
      }
      if (known) {
        if (hidden) *hidden = true;
        return code_error("detect('" + std::string(name) + "'): the cameras cannot see it now (" + obs.error().message +
                          "). Hint: detect(name, missing_ok=True) is None then");
      }
      return code_error("detect('" + std::string(name) + "'): no such object; objects = [" + names +
                        "] (or 'gripper', 'table')");
    }
    if (!obs->position.allFinite() || !obs->aabb.min.allFinite() || !obs->aabb.max.allFinite())
      return make_error(ErrorCode::environment_error, "detect('" + std::string(name) + "') returned non-finite numbers");
    m.name = obs->name.empty() ? std::string(name) : obs->name;
    m.end_effector = false;
    m.world_position = obs->position;
    m.world_aabb = obs->aabb;
    m.voxel = mapping.world_to_voxel(obs->position);
    if (obs->normal.allFinite() && obs->normal.norm() > 1e-9) normal = obs->normal.normalized();
    for (const auto& p : obs->points.points)
      if (p.allFinite()) points.push_back(p);
    if (points.empty()) points = {obs->aabb.min, obs->aabb.max, obs->position};
    else if (config.remember_hidden_parts) {
      points = with_hidden_parts(m.name, std::move(points));
      m.world_aabb = Aabb::of(points);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (const auto& p : points) sum += p;
      m.world_position = sum / static_cast<double>(points.size());
      m.voxel = mapping.world_to_voxel(m.world_position);
    }
    lo = hi = mapping.world_to_voxel(points.front());
    for (const auto& p : points) {
      const VoxelIndex v = mapping.world_to_voxel(p);
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  }
  return Value(std::shared_ptr<HostObject>(
      std::make_shared<ObservationObject>(this, std::move(m), normal, std::move(points), lo, hi)));
}

std::vector<Eigen::Vector3d> VoxPoserApi::Impl::with_hidden_parts(const std::string& name,
                                                                   std::vector<Eigen::Vector3d> points) {
  Seen& before = seen[name];
  const Aabb frame_box = Aabb::of(points);
  bool unmoved = false;
  if (!before.points.empty()) {
    Aabb was = before.frame_box;
    was.min.array() -= 0.01;
    was.max.array() += 0.01;
    unmoved = was.contains(frame_box.min) && was.contains(frame_box.max);
    if (unmoved) {
      // Unmoved: the earlier points in 5 mm cells the current ones leave empty.
      auto cell = [](const Eigen::Vector3d& p) {
        const Eigen::Vector3d c = (p / 0.005).array().floor();
        return std::array<long, 3>{static_cast<long>(c.x()), static_cast<long>(c.y()), static_cast<long>(c.z())};
      };
      std::set<std::array<long, 3>> taken;
      for (const auto& p : points) taken.insert(cell(p));
      for (const auto& p : before.points)
        if (taken.insert(cell(p)).second) points.push_back(p);
    }
  }
  // Unmoved, the box compared with stays the one first seen there.
  if (!unmoved) before.frame_box = frame_box;
  before.points = points;
  return points;
}

Result<Value> VoxPoserApi::Impl::empty_map(ValueMapKind kind) {
  const EndEffectorState ee = env->end_effector();
  if (kind == ValueMapKind::rotation) {
    if (auto c = charge_map(shape().size() * sizeof(Quaternion4)); !c) return std::move(c).error();
    const Eigen::Quaterniond q = ee.pose.orientation;
    auto g = empty_rotation_map(shape(), Quaternion4{q.w(), q.x(), q.y(), q.z()});
    if (!g) return std::move(g).error();
    return Value(std::shared_ptr<HostObject>(std::make_shared<MapObject>(std::make_shared<RotationMap>(std::move(g).value()))));
  }
  if (auto c = charge_map(shape().size() * sizeof(double)); !c) return std::move(c).error();
  // VoxPoser: the gripper map starts at the last gripper action (1 open, 0 closed).
  const std::optional<double> commanded = backend ? backend->commanded_gripper() : std::nullopt;
  const double last = commanded ? (*commanded >= 0.5 ? 1.0 : 0.0) : ((ee.gripper_opening >= 0.5 && !ee.holding) ? 1.0 : 0.0);
  auto g = empty_scalar_map(kind, shape(), last);
  if (!g) return std::move(g).error();
  return Value(std::shared_ptr<HostObject>(std::make_shared<MapObject>(kind, std::make_shared<ScalarMap>(std::move(g).value()))));
}

Result<Value> VoxPoserApi::Impl::execute(const CallArgs& a) {
  static constexpr std::string_view kMaps[] = {"affordance_map", "avoidance_map", "rotation_map", "velocity_map",
                                               "gripper_map"};
  if (auto r = a.expect("execute", 1, 2,
                        {"movable_obs_func", "movable", "affordance_map", "avoidance_map", "rotation_map",
                         "velocity_map", "gripper_map"});
      !r)
    return std::move(r).error();
  if (!backend) return code_error("execute() is not available here (no motion backend)");
  const Value* movable_v = a.positional.empty() ? a.keyword("movable") : &a.positional[0];
  if (!movable_v) movable_v = a.keyword("movable_obs_func");
  if (!movable_v) return code_error("execute() needs the movable, e.g. execute(movable, affordance_map=affordance_map)");

  // Evaluate everything against the latest observations (VoxPoser evaluates inside execute).
  ++epoch;
  auto force = [&](const Value& v) -> Result<Value> {
    if (auto* lazy = dynamic_cast<LazyLmpObject*>(v.host())) return lazy->force();
    return v;
  };
  auto mv = force(*movable_v);
  if (!mv) return std::move(mv).error();
  auto* obs = dynamic_cast<ObservationObject*>(mv->host());
  if (!obs)
    return code_error("execute(): movable must be an object observation (parse_query_obj('gripper') or an object), got " +
                      std::string(mv->type_name()));
  ExecuteRequest req;
  auto m = obs->movable();
  if (!m) return std::move(m).error();
  req.movable = std::move(m).value();
  if (req.movable.name == "table") return code_error("execute(): the table cannot be moved");

  const Value* affordance = a.positional.size() > 1 ? &a.positional[1] : a.keyword("affordance_map");
  if (a.positional.size() > 1 && a.keyword("affordance_map"))
    return code_error("execute() got affordance_map twice (positionally and as a keyword)");
  for (std::string_view name : kMaps) {
    const Value* v = name == "affordance_map" ? affordance : a.keyword(name);
    if (!v || v->is_none()) continue;
    auto fv = force(*v);
    if (!fv) return std::move(fv).error();
    auto* map = dynamic_cast<MapObject*>(fv->host());
    const bool want_rotation = name == "rotation_map";
    if (!map || (map->kind() == ValueMapKind::rotation) != want_rotation)
      return code_error("execute(): " + std::string(name) + " must be a " + (want_rotation ? "rotation" : "scalar") +
                        " voxel map, got " + (map ? std::string(map->kind_name()) + " map" : std::string(fv->type_name())));
    if (map->shape() != shape())
      return code_error("execute(): " + std::string(name) + " has shape " + map->shape().to_string() +
                        ", the workspace grid is " + shape().to_string());
    if (name == "affordance_map") req.affordance = map->scalar();
    else if (name == "avoidance_map") req.avoidance = map->scalar();
    else if (name == "rotation_map") req.rotation = map->rotation();
    else if (name == "velocity_map") req.velocity = map->scalar();
    else req.gripper = map->scalar();
  }
  if (req.affordance) {
    const auto d = req.affordance->data();
    if (std::find(d.begin(), d.end(), 1.0) == d.end())
      return code_error("execute(): the affordance map has no target voxel (set the target voxels to 1, e.g. "
                        "affordance_map[x, y, z] = 1)");
  }
  auto r = backend->execute(req, control);
  ++epoch;  // the world moved: lazy values re-run on next use
  if (!r) return std::move(r).error();
  return Value();
}

void VoxPoserApi::Impl::bind() {
  auto both = [this](const std::string& name, NativeFunction fn) {
    (void)composer_globals.set_function(name, fn);
    (void)low_level_globals.set_function(name, std::move(fn));
  };
  std::vector<Value> names;
  for (const auto& n : env->object_names()) names.emplace_back(n);
  (void)composer_globals.set("objects", Value::list(names));
  (void)low_level_globals.set("objects", Value::list(std::move(names)));

  both("detect", [this](const CallArgs& a) -> Result<Value> {
    // Extension: detect(name, missing_ok=True) is None for an object of the
    // scene the cameras cannot see now (a loop over `objects` must not stop
    // at a hidden knob); without it that is a code_error, as for an unknown name.
    if (auto r = a.expect("detect", 1, 1, {"missing_ok"}); !r) return std::move(r).error();
    if (a.positional[0].kind() != ValueKind::string)
      return code_error("detect() takes a string, got " + std::string(a.positional[0].type_name()));
    const Value* missing_ok = a.keyword("missing_ok");
    if (missing_ok && missing_ok->kind() != ValueKind::boolean) return code_error("detect(): missing_ok must be True or False");
    const std::string name = a.positional[0].as_string();
    bool hidden = false;
    auto found = detect(name, &hidden);
    if (!found && hidden && missing_ok && missing_ok->as_bool()) return Value();
    return found;
  });
  for (LmpKind kind : {LmpKind::parse_query_obj, LmpKind::affordance, LmpKind::avoidance, LmpKind::rotation,
                       LmpKind::velocity, LmpKind::gripper}) {
    const std::string fn(low_level_function(kind));
    both(fn, [this, kind, fn](const CallArgs& a) -> Result<Value> {
      auto q = string_arg(a, fn);
      if (!q) return std::move(q).error();
      if (q->empty()) return code_error(fn + "() needs a non-empty query");
      return Value(std::shared_ptr<HostObject>(std::make_shared<LazyLmpObject>(this, kind, std::move(q).value())));
    });
  }
  const std::pair<const char*, ValueMapKind> empties[] = {{"get_empty_affordance_map", ValueMapKind::affordance},
                                                          {"get_empty_avoidance_map", ValueMapKind::avoidance},
                                                          {"get_empty_rotation_map", ValueMapKind::rotation},
                                                          {"get_empty_velocity_map", ValueMapKind::velocity},
                                                          {"get_empty_gripper_map", ValueMapKind::gripper}};
  for (const auto& [fn, kind] : empties) {
    both(fn, [this, kind = kind, fn = std::string(fn)](const CallArgs& a) -> Result<Value> {
      if (auto r = a.expect(fn, 0, 0); !r) return std::move(r).error();
      return empty_map(kind);
    });
  }
  both("set_voxel_by_radius", [this](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("set_voxel_by_radius", 2, 4, {"voxel_xyz", "radius_cm", "value"}); !r)
      return std::move(r).error();
    auto* map = dynamic_cast<MapObject*>(a.positional[0].host());
    if (!map || !map->scalar())
      return code_error("set_voxel_by_radius(): the first argument must be a scalar voxel map, got " +
                        std::string(a.positional[0].type_name()));
    auto xyz = vec3_of(a.positional[1], "set_voxel_by_radius(): voxel_xyz");
    if (!xyz) return std::move(xyz).error();
    const Value* rv = a.positional.size() > 2 ? &a.positional[2] : a.keyword("radius_cm");
    const Value* vv = a.positional.size() > 3 ? &a.positional[3] : a.keyword("value");
    const double radius = rv ? number_of(*rv).value_or(std::nan("")) : 0.0;
    const double value = vv ? number_of(*vv).value_or(std::nan("")) : 1.0;
    if (!std::isfinite(radius) || radius < 0)
      return code_error("set_voxel_by_radius(): radius_cm must be a finite number >= 0");
    if (radius > config.max_radius_cm)
      return code_error("set_voxel_by_radius(): radius_cm " + std::to_string(radius) + " is larger than " +
                        std::to_string(config.max_radius_cm) + " cm. Hint: to set the whole map write m[:, :, :] = value");
    if (!std::isfinite(value)) return code_error("set_voxel_by_radius(): value must be a finite number");
    auto n = set_voxel_by_radius(*map->scalar(), mapping, round_clamp(*xyz, shape()), radius, value);
    if (!n) return code_error("set_voxel_by_radius(): " + n.error().message);
    return Value();
  });
  // Extension: how high an object's points reach over a patch of the table
  // (a cabinet's top over the back of its open drawer), where its box says
  // only that it is somewhere inside.
  both("top_within", [](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("top_within", 5, 5); !r) return std::move(r).error();
    Value forced = a.positional[0];
    if (auto* lazy = dynamic_cast<LazyLmpObject*>(forced.host())) {  // parse_query_obj('...')
      auto f = lazy->force();
      if (!f) return std::move(f).error();
      forced = std::move(f).value();
    }
    const auto* o = dynamic_cast<const ObservationObject*>(forced.host());
    if (!o) return code_error("top_within(): the first argument must be an object observation (detect(name)), got " +
                              std::string(forced.type_name()));
    double b[4];
    for (int i = 0; i < 4; ++i) {
      auto d = number_of(a.positional[static_cast<std::size_t>(i + 1)]);
      if (!d || std::isnan(*d)) return code_error("top_within(): x0, y0, x1, y1 must be numbers (voxel indices)");
      b[i] = *d;
    }
    const auto top = o->top_within(b[0], b[1], b[2], b[3]);
    return top ? Value(*top) : Value();
  });
  // Extension: whether the hand fits at a pose, as the motions' rules would
  // judge it (the hand and, on an arm, its links against the scene; the
  // arm's reach) -- what a grasp needs to know of the walls it could take,
  // which perception's boxes alone cannot tell (the wrist over an open drawer).
  auto blocker = [this](const CallArgs& a, const char* fn) -> Result<std::optional<std::string>> {
    if (auto r = a.expect(fn, 4, 6, {"x", "y", "z", "yaw", "opening", "touching"}); !r) return std::move(r).error();
    double v[3];
    for (int i = 0; i < 3; ++i) {
      auto d = number_of(a.positional[static_cast<std::size_t>(i)]);
      if (!d || !std::isfinite(*d))
        return code_error(std::string(fn) + "(): x, y, z (voxel indices) must be finite numbers");
      v[i] = *d;
    }
    // The hand's rotation: a yaw about the vertical (pointing down), or any
    // rotation as the rotation map takes it (a level hand at a drawer's handle).
    Eigen::Quaterniond rotation;
    if (auto yaw = number_of(a.positional[3])) {
      if (!std::isfinite(*yaw)) return code_error(std::string(fn) + "(): yaw must be a finite number (radians)");
      rotation = Eigen::Quaterniond(Eigen::AngleAxisd(*yaw, Eigen::Vector3d::UnitZ()));
    } else {
      auto q = quat_of(a.positional[3], std::string(fn) + "() rotation (a yaw in radians or a quaternion w, x, y, z)");
      if (!q) return std::move(q).error();
      rotation = *q;
    }
    double opening = 1.0;
    if (const auto c = backend ? backend->commanded_gripper() : std::nullopt) opening = *c;
    if (const Value* o = a.positional.size() > 4 ? &a.positional[4] : a.keyword("opening"); o && !o->is_none()) {
      auto d = number_of(*o);
      if (!d || !(*d >= 0.0 && *d <= 1.0)) return code_error(std::string(fn) + "(): opening must be a number in [0, 1] (1 open)");
      opening = *d;
    }
    std::vector<std::string> touching;
    if (const Value* t = a.positional.size() > 5 ? &a.positional[5] : a.keyword("touching"); t && !t->is_none()) {
      if (t->kind() == ValueKind::string) {
        touching.push_back(t->as_string());
      } else {
        auto names = string_list_of(*t);
        if (!names)
          return code_error(std::string(fn) + "(): touching must be an object's name or a list of names");
        touching = std::move(*names);
      }
    }
    if (!backend) return std::optional<std::string>{};  // nothing to judge by: fits
    Pose tcp;
    tcp.position = mapping.voxel_to_world(Eigen::Vector3d(v[0], v[1], v[2]));
    tcp.orientation = rotation;
    return backend->pose_blocker(tcp, opening, touching);
  };
  both("hand_fits", [blocker](const CallArgs& a) -> Result<Value> {
    auto b = blocker(a, "hand_fits");
    if (!b) return std::move(b).error();
    return Value(!b->has_value());
  });
  both("hand_blocker", [blocker](const CallArgs& a) -> Result<Value> {
    auto b = blocker(a, "hand_blocker");
    if (!b) return std::move(b).error();
    return b->has_value() ? Value(**b) : Value();
  });
  both("cm2index", [this](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("cm2index", 2, 2); !r) return std::move(r).error();
    auto cm = number_of(a.positional[0]);
    if (!cm || !std::isfinite(*cm) || std::abs(*cm) > 1e6)
      return code_error("cm2index(): cm must be a finite number of centimetres (|cm| <= 1e6)");
    auto axis = axis_arg(a.positional[1], "cm2index");
    if (!axis) return std::move(axis).error();
    auto i = mapping.cm_to_index(*cm, *axis);
    if (!i) return code_error("cm2index(): " + i.error().message);
    return Value(*i);
  });
  both("index2cm", [this](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("index2cm", 1, 2); !r) return std::move(r).error();
    auto idx = number_of(a.positional[0]);
    if (!idx || !std::isfinite(*idx)) return code_error("index2cm(): index must be a finite number");
    int axis = -1;
    if (a.positional.size() > 1) {
      auto ax = axis_arg(a.positional[1], "index2cm");
      if (!ax) return std::move(ax).error();
      axis = *ax;
    }
    auto cm = mapping.index_to_cm(*idx, axis);
    if (!cm) return code_error("index2cm(): " + cm.error().message);
    return Value(*cm);
  });
  // Rotation helpers, quaternions as (w, x, y, z) like transforms3d.
  auto pointat = [](const CallArgs& a, const char* fn) -> Result<Value> {
    if (auto r = a.expect(fn, 1, 1); !r) return std::move(r).error();
    auto v = vec3_of(a.positional[0], std::string(fn) + "()");
    if (!v) return std::move(v).error();
    if (v->norm() < 1e-9) return code_error(std::string(fn) + "(): the direction is a zero vector");
    // The gripper approaches along its -z axis: rotate -z onto the requested direction.
    return quat_value(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(0, 0, -1), v->normalized()));
  };
  both("pointat2quat", [pointat](const CallArgs& a) { return pointat(a, "pointat2quat"); });
  both("vec2quat", [pointat](const CallArgs& a) { return pointat(a, "vec2quat"); });
  both("euler2quat", [](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("euler2quat", 1, 3); !r) return std::move(r).error();
    Eigen::Vector3d e;
    if (a.positional.size() == 1) {
      auto v = vec3_of(a.positional[0], "euler2quat()");
      if (!v) return std::move(v).error();
      e = *v;
    } else if (a.positional.size() == 3) {
      for (int i = 0; i < 3; ++i) {
        auto d = number_of(a.positional[static_cast<std::size_t>(i)]);
        if (!d || !std::isfinite(*d)) return code_error("euler2quat(): angles must be finite numbers (radians)");
        e[i] = *d;
      }
    } else {
      return code_error("euler2quat() takes (ai, aj, ak) or one [ai, aj, ak] in radians");
    }
    // transforms3d's default axes 'sxyz': static x, then y, then z.
    const Eigen::Quaterniond q = Eigen::AngleAxisd(e.z(), Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(e.y(), Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(e.x(), Eigen::Vector3d::UnitX());
    return quat_value(q);
  });
  both("quat2euler", [](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("quat2euler", 1, 1); !r) return std::move(r).error();
    auto q = quat_of(a.positional[0], "quat2euler()");
    if (!q) return std::move(q).error();
    const Eigen::Matrix3d R = q->toRotationMatrix();
    const double ai = std::atan2(R(2, 1), R(2, 2));
    const double aj = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
    const double ak = std::atan2(R(1, 0), R(0, 0));
    return Value::array({ai, aj, ak});
  });
  both("qinverse", [](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("qinverse", 1, 1); !r) return std::move(r).error();
    auto q = quat_of(a.positional[0], "qinverse()");
    if (!q) return std::move(q).error();
    return quat_value(q->conjugate());
  });
  both("qmult", [](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("qmult", 2, 2); !r) return std::move(r).error();
    auto p = quat_of(a.positional[0], "qmult()");
    if (!p) return std::move(p).error();
    auto q = quat_of(a.positional[1], "qmult()");
    if (!q) return std::move(q).error();
    return quat_value(*p * *q);
  });
  both("get_ee_pos", [this](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("get_ee_pos", 0, 0); !r) return std::move(r).error();
    return voxel_value(mapping.world_to_voxel(env->end_effector().pose.position));
  });
  (void)composer_globals.set_function("execute", [this](const CallArgs& a) { return execute(a); });
  (void)composer_globals.set_function("reset_to_default_pose", [this](const CallArgs& a) -> Result<Value> {
    if (auto r = a.expect("reset_to_default_pose", 0, 0); !r) return std::move(r).error();
    if (!backend) return code_error("reset_to_default_pose() is not available here (no motion backend)");
    auto r = backend->reset_to_default_pose(control);
    ++epoch;
    if (!r) return std::move(r).error();
    return Value();
  });
  const char* motion_only = "is only available in composer programs; low-level programs return a map in ret_val";
  (void)low_level_globals.set_function("execute", [motion_only](const CallArgs&) -> Result<Value> {
    return code_error(std::string("execute() ") + motion_only);
  });
  (void)low_level_globals.set_function("reset_to_default_pose", [motion_only](const CallArgs&) -> Result<Value> {
    return code_error(std::string("reset_to_default_pose() ") + motion_only);
  });
}

// ---------------------------------------------------------------- VoxPoserApi

VoxPoserApi::VoxPoserApi(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
VoxPoserApi::~VoxPoserApi() = default;

Result<std::unique_ptr<VoxPoserApi>> VoxPoserApi::create(Environment& env, LmpProvider& provider, ProgramCache& cache,
                                                         MotionBackend* backend, VoxPoserApiConfig config) {
  if (config.map_size < 2 || config.map_size > 512)
    return make_error(ErrorCode::invalid_argument, "map_size must be in 2..512, got " + std::to_string(config.map_size));
  if (config.max_lmp_depth < 1) return make_error(ErrorCode::invalid_argument, "max_lmp_depth must be >= 1");
  if (!(config.max_radius_cm > 0)) return make_error(ErrorCode::invalid_argument, "max_radius_cm must be > 0");
  auto mapping = WorkspaceMapping::create(env.workspace(), GridShape::cube(config.map_size));
  if (!mapping) return std::move(mapping).error();
  auto impl = std::make_unique<Impl>(std::move(mapping).value());
  impl->env = &env;
  impl->provider = &provider;
  impl->cache = &cache;
  impl->backend = backend;
  impl->config = config;
  impl->bind();
  return std::unique_ptr<VoxPoserApi>(new VoxPoserApi(std::move(impl)));
}

Result<RunResult> VoxPoserApi::run_composer(std::string_view instruction, const CallControl& control) {
  auto code = impl_->provider->code(LmpKind::composer, instruction, {});
  if (!code) return std::move(code).error();
  impl_->parent_query = std::string(instruction);
  auto r = run_program(*code, control);
  if (!r) {
    Error e = std::move(r).error();
    e.message = "in the composer program of '" + std::string(instruction) + "': " + e.message;
    return e;
  }
  return r;
}

Result<RunResult> VoxPoserApi::run_program(std::string_view source, const CallControl& control) {
  impl_->control = control;
  impl_->map_bytes = 0;
  impl_->depth = 0;
  ++impl_->epoch;
  return impl_->run(source, impl_->composer_globals);
}

Result<RunResult> VoxPoserApi::run_low_level(std::string_view source, const CallControl& control) {
  impl_->control = control;
  impl_->map_bytes = 0;
  impl_->depth = 0;
  ++impl_->epoch;
  return impl_->run(source, impl_->low_level_globals);
}

const WorkspaceMapping& VoxPoserApi::mapping() const { return impl_->mapping; }
const Globals& VoxPoserApi::composer_globals() const { return impl_->composer_globals; }
const Globals& VoxPoserApi::low_level_globals() const { return impl_->low_level_globals; }
void VoxPoserApi::invalidate_observations() { ++impl_->epoch; }
std::size_t VoxPoserApi::map_bytes() const { return impl_->map_bytes; }

const ScalarMap* as_scalar_map(const Value& value) {
  auto* m = dynamic_cast<MapObject*>(value.host());
  return m && m->scalar() ? m->scalar().get() : nullptr;
}
const RotationMap* as_rotation_map(const Value& value) {
  auto* m = dynamic_cast<MapObject*>(value.host());
  return m && m->rotation() ? m->rotation().get() : nullptr;
}

}  // namespace vireskill::lmp
