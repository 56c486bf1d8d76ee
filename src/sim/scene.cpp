// MJCF generation: table, gripper, cameras and the task's items.
#include "sim/scene.hpp"

#include "vireskill/motion/robot_model.hpp"

#include <cmath>
#include <map>
#include <iomanip>
#include <sstream>

namespace vireskill::sim::detail {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(9) << (std::abs(v) < 1e-12 ? 0.0 : v);
  return s.str();
}
std::string vec(std::initializer_list<double> v) {
  std::string out;
  for (double x : v) out += (out.empty() ? "" : " ") + num(x);
  return out;
}
std::string rgba_of(const std::array<float, 4>& c, float scale = 1.0f) {
  return vec({c[0] * scale, c[1] * scale, c[2] * scale, c[3]});
}

/// Collects the geoms of one body, splitting the body's mass equally over its collision geoms.
class BodyWriter {
 public:
  BodyWriter(std::ostringstream& out, double mass, double friction) : out_(out), mass_(mass), friction_(friction) {}
  void box(const Eigen::Vector3d& half, const Eigen::Vector3d& pos, const std::string& rgba, double yaw = 0.0,
           const std::string& name = {}) {
    add("box", vec({half.x(), half.y(), half.z()}), pos, rgba, yaw, name, true);
  }
  void cylinder(double r, double half_h, const Eigen::Vector3d& pos, const std::string& rgba,
                const std::string& name = {}) {
    add("cylinder", vec({r, half_h}), pos, rgba, 0.0, name, true);
  }
  void visual_cylinder(double r, double half_h, const Eigen::Vector3d& pos, const std::string& rgba,
                       const std::string& name = {}) {
    add("cylinder", vec({r, half_h}), pos, rgba, 0.0, name, false);
  }
  /// A ring of boxes approximating a cylindrical wall (cups, bowls, pans).
  void ring(double r_outer, double thickness, double z0, double z1, int segments, const std::string& rgba) {
    const double r_mid = r_outer - thickness / 2;
    const double half_len = r_mid * std::tan(kPi / segments) + thickness / 2;
    for (int i = 0; i < segments; ++i) {
      const double a = 2 * kPi * i / segments;
      box({thickness / 2, half_len, (z1 - z0) / 2}, {r_mid * std::cos(a), r_mid * std::sin(a), (z0 + z1) / 2}, rgba, a);
    }
  }
  void flush() {
    const int n = static_cast<int>(geoms_.size());
    int colliding = 0;
    for (const auto& g : geoms_) colliding += g.collides ? 1 : 0;
    for (const auto& g : geoms_) {
      out_ << "<geom type=\"" << g.type << "\" size=\"" << g.size << "\" pos=\"" << g.pos << "\" rgba=\"" << g.rgba
           << "\"";
      if (!g.name.empty()) out_ << " name=\"" << g.name << "\"";
      if (g.yaw != 0.0) out_ << " euler=\"0 0 " << num(g.yaw) << "\"";
      if (g.collides) {
        out_ << " friction=\"" << num(friction_) << " 0.005 0.0001\"";
        if (mass_ > 0) out_ << " mass=\"" << num(mass_ / colliding) << "\"";
      } else {
        out_ << " contype=\"0\" conaffinity=\"0\" group=\"1\" mass=\"0\"";
      }
      out_ << "/>\n";
    }
    (void)n;
    geoms_.clear();
  }

 private:
  struct G {
    std::string type, size, pos, rgba, name;
    double yaw;
    bool collides;
  };
  void add(const char* type, std::string size, const Eigen::Vector3d& pos, const std::string& rgba, double yaw,
           const std::string& name, bool collides) {
    geoms_.push_back({type, std::move(size), vec({pos.x(), pos.y(), pos.z()}), rgba, name, yaw, collides});
  }
  std::ostringstream& out_;
  double mass_;
  double friction_;
  std::vector<G> geoms_;
};

std::string quat_yaw(double yaw) { return vec({std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)}); }

/// Per-kind geometry derived from the sampled size.
void measure(PlacedItem& it) {
  const auto& s = it.size;
  switch (it.spec->kind) {
    case Kind::block: it.footprint_radius = 0.5 * std::hypot(s[0], s[1]); it.top_height = s[2]; break;
    case Kind::can: case Kind::bottle: case Kind::cup: case Kind::bowl: case Kind::plate:
      it.footprint_radius = s[0]; it.top_height = s[1]; it.floor_height = 0.008; break;
    case Kind::mug: it.footprint_radius = s[0] + 0.022; it.top_height = s[1]; it.floor_height = 0.008; break;
    case Kind::saucepan: it.footprint_radius = s[0] + 0.13; it.top_height = s[1]; it.floor_height = 0.008; break;
    case Kind::lid: it.footprint_radius = s[0]; it.top_height = s[1] + 0.03; break;
    case Kind::tray: case Kind::basket: case Kind::bin:
      it.footprint_radius = 0.5 * std::hypot(s[0], s[1]); it.top_height = s[2]; it.floor_height = 0.01; break;
    case Kind::cabinet: it.footprint_radius = 0.5 * std::hypot(s[0] + 0.12, s[1]); it.top_height = s[2]; break;
    case Kind::button: it.footprint_radius = 0.06; it.top_height = s[1] + 0.012; break;
    case Kind::lamp: it.footprint_radius = s[0] + 0.05; it.top_height = s[1]; break;
    case Kind::asset: {
      Eigen::Isometry3d tilt = Eigen::Isometry3d::Identity();
      tilt.linear() = it.tilt.toRotationMatrix();
      const Aabb b = it.spec->model->collision_bounds(tilt);
      // LIBERO's samplers keep objects apart by the radius the XML states
      // (horizontal_radius_site, about the origin), not by their geometry: its
      // scenes put a bowl's rim over a plate's. Without that site, the geometry's.
      if (auto r = it.spec->model->find_site("horizontal_radius_site")) {
        it.footprint_radius = std::abs(r->pose.translation().x());
      } else {
        it.footprint_offset = Eigen::Vector2d(b.center().x(), b.center().y());
        it.footprint_radius = 0.5 * std::max(b.extent().x(), b.extent().y());
      }
      it.top_height = b.max.z() - b.min.z();
      it.origin_height = -b.min.z();
      break;
    }
  }
}

std::string quat_text(const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond n = q.normalized();
  return vec({n.w(), n.x(), n.y(), n.z()});
}
std::string vec3_text(const Eigen::Vector3d& v) { return vec({v.x(), v.y(), v.z()}); }

/// The contents of one LIBERO asset body, written into the MuJoCo body being
/// written with `place` (the asset body's pose relative to it). A body with no
/// joint of its own is merged into its parent (MuJoCo wants mass on every body
/// that moves, and LIBERO's static wrapper bodies carry none); a jointed body
/// (a drawer, a door, a knob) becomes a MuJoCo body of its own.
void write_asset_contents(std::ostringstream& x, const AssetBody& b, const Eigen::Isometry3d& place, const PlacedItem& it,
                          const std::string& rgba, std::vector<std::string>& bodies,
                          std::map<std::string, std::string>& body_of_joint) {
  auto pose_of = [](const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = q.normalized().toRotationMatrix();
    t.translation() = p;
    return t;
  };
  const Eigen::Isometry3d own = place * pose_of(b.pos, b.quat);
  Eigen::Isometry3d frame = own;  // what geoms and sites are written relative to
  const bool jointed = !b.joints.empty();
  if (jointed) {
    const std::string name = it.body + "_" + (b.name.empty() ? "b" + std::to_string(bodies.size()) : b.name);
    bodies.push_back(name);
    x << "<body name=\"" << name << "\" pos=\"" << vec3_text(own.translation()) << "\" quat=\""
      << quat_text(Eigen::Quaterniond(own.linear())) << "\">\n";
    frame = Eigen::Isometry3d::Identity();
    if (b.inertial)
      x << "<inertial pos=\"" << vec3_text(b.inertial->pos) << "\" mass=\"" << num(b.inertial->mass) << "\" diaginertia=\""
        << vec3_text(b.inertial->diaginertia) << "\"/>\n";
    for (const auto& j : b.joints) {
      body_of_joint[j.name] = name;
      x << "<joint name=\"" << it.body << "_" << j.name << "\" type=\"" << j.type << "\" pos=\"" << vec3_text(j.pos)
        << "\" axis=\"" << vec3_text(j.axis) << "\"";
      if (j.range) x << " range=\"" << num(j.range->first) << " " << num(j.range->second) << "\"";
      x << " damping=\"" << num(j.damping) << "\" armature=\"" << num(j.armature) << "\" frictionloss=\""
        << num(j.frictionloss) << "\"/>\n";
    }
  }
  for (const auto& g : b.geoms) {
    const Eigen::Isometry3d gp = frame * pose_of(g.pos, g.quat);
    x << "<geom type=\"" << g.type << "\" size=\"";
    const int n = g.type == "sphere" ? 1 : (g.type == "cylinder" || g.type == "capsule") ? 2 : 3;
    for (int k = 0; k < n; ++k) x << (k ? " " : "") << num(g.size[static_cast<std::size_t>(k)]);
    x << "\" pos=\"" << vec3_text(gp.translation()) << "\" quat=\"" << quat_text(Eigen::Quaterniond(gp.linear()))
      << "\" rgba=\"" << rgba << "\" friction=\"" << vec({g.friction[0], g.friction[1], g.friction[2]}) << "\"";
    if (g.mass) x << " mass=\"" << num(*g.mass) << "\"";
    else x << " density=\"" << num(g.density) << "\"";
    x << "/>\n";
  }
  for (const auto& site : b.sites) {
    if (site.name.empty()) continue;
    const Eigen::Isometry3d sp = frame * pose_of(site.pos, site.quat);
    x << "<site name=\"" << it.body << "_" << site.name << "\" type=\"" << site.type << "\" size=\""
      << vec({site.size[0], site.size[1], site.size[2]}) << "\" pos=\"" << vec3_text(sp.translation()) << "\" quat=\""
      << quat_text(Eigen::Quaterniond(sp.linear())) << "\" rgba=\"0 0 0 0\" group=\"4\"/>\n";
  }
  for (const auto& c : b.children) write_asset_contents(x, c, frame, it, rgba, bodies, body_of_joint);
  if (jointed) x << "</body>\n";
}

/// A LIBERO asset inside the item's (free or welded) body; its named joints become parts.
void write_asset(std::ostringstream& x, PlacedItem& it, std::vector<PartInfo>& parts, int index) {
  const auto& spec = *it.spec;
  it.bodies.push_back(it.body);
  std::map<std::string, std::string> body_of_joint;  // asset joint -> the MuJoCo body that carries it
  write_asset_contents(x, spec.model->root, Eigen::Isometry3d::Identity(), it, rgba_of(spec.rgba), it.bodies, body_of_joint);
  for (std::size_t k = 0; k < spec.asset_joints.size(); ++k) {
    const std::string& joint = spec.asset_joints[k];
    const std::string& body = body_of_joint[joint];
    double open_value = 0.0;
    if (const auto& art = spec.category->articulation) {
      if (art->open) open_value = art->open_below ? art->open->first : art->open->second;
      else if (art->turn_on) open_value = art->turn_on->second;
    }
    parts.push_back({spec.drawers[k], body, it.body + "_" + joint, index, open_value});
  }
}

void write_item(std::ostringstream& x, PlacedItem& it, std::vector<PartInfo>& parts, int index) {
  const auto& spec = *it.spec;
  const auto& s = it.size;
  const std::string rgba = rgba_of(spec.rgba);
  const std::string dark = rgba_of(spec.rgba, 0.75f);
  if (spec.kind == Kind::asset) {
    const Eigen::Isometry3d frame = it.frame();
    x << "<body name=\"" << it.body << "\" pos=\"" << vec3_text(frame.translation()) << "\" quat=\""
      << quat_text(Eigen::Quaterniond(frame.linear())) << "\">\n";
  } else {
    x << "<body name=\"" << it.body << "\" pos=\"" << vec({it.position.x(), it.position.y(), it.position.z()})
      << "\" quat=\"" << quat_yaw(it.yaw) << "\">\n";
  }
  if (!spec.fixture) x << "<freejoint name=\"" << it.body << "_free\"/>\n";
  if (spec.kind == Kind::asset) {
    write_asset(x, it, parts, index);
    x << "</body>\n";
    return;
  }
  it.bodies.push_back(it.body);
  BodyWriter b(x, spec.fixture ? 0.0 : it.mass, it.friction);
  switch (spec.kind) {
    case Kind::block: b.box({s[0] / 2, s[1] / 2, s[2] / 2}, {0, 0, s[2] / 2}, rgba); break;
    case Kind::can: b.cylinder(s[0], s[1] / 2, {0, 0, s[1] / 2}, rgba); break;
    case Kind::bottle:
      b.cylinder(s[0], 0.35 * s[1], {0, 0, 0.35 * s[1]}, rgba);
      b.cylinder(0.45 * s[0], 0.15 * s[1], {0, 0, 0.85 * s[1]}, rgba);
      break;
    case Kind::cup: case Kind::mug: case Kind::bowl: case Kind::saucepan: {
      const double wall = spec.kind == Kind::bowl ? 0.006 : 0.005;
      b.cylinder(s[0] - 0.002, 0.004, {0, 0, 0.004}, rgba);
      b.ring(s[0], wall, 0.006, s[1], spec.kind == Kind::saucepan ? 18 : 12, rgba);
      if (spec.kind == Kind::mug) b.box({0.006, 0.011, 0.3 * s[1]}, {0, s[0] + 0.009, 0.5 * s[1]}, dark);
      if (spec.kind == Kind::saucepan) b.box({0.012, 0.065, 0.007}, {0, -(s[0] + 0.06), 0.8 * s[1]}, rgba_of({0.1f, 0.1f, 0.1f, 1.f}));
      break;
    }
    case Kind::plate:
      b.cylinder(s[0], s[1] / 2, {0, 0, s[1] / 2}, rgba);
      break;
    case Kind::lid:
      b.cylinder(s[0], s[1] / 2, {0, 0, s[1] / 2}, rgba);
      b.cylinder(0.012, 0.015, {0, 0, s[1] + 0.015}, rgba_of({0.1f, 0.1f, 0.1f, 1.f}));
      break;
    case Kind::tray: case Kind::basket: case Kind::bin: {
      const double t = spec.kind == Kind::tray ? 0.008 : 0.01;
      b.box({s[0] / 2, s[1] / 2, 0.005}, {0, 0, 0.005}, rgba);
      b.box({t / 2, s[1] / 2, s[2] / 2}, {s[0] / 2 - t / 2, 0, s[2] / 2}, dark);
      b.box({t / 2, s[1] / 2, s[2] / 2}, {-s[0] / 2 + t / 2, 0, s[2] / 2}, dark);
      b.box({s[0] / 2, t / 2, s[2] / 2}, {0, s[1] / 2 - t / 2, s[2] / 2}, dark);
      b.box({s[0] / 2, t / 2, s[2] / 2}, {0, -s[1] / 2 + t / 2, s[2] / 2}, dark);
      break;
    }
    case Kind::cabinet: {
      // Carcass with two bays; drawers slide out along +x (the cabinet's front).
      const double d = s[0], w = s[1], h = s[2], t = 0.012;
      b.box({d / 2, w / 2, t / 2}, {0, 0, t / 2}, rgba);
      b.box({d / 2, w / 2, t / 2}, {0, 0, h - t / 2}, rgba);
      b.box({d / 2, t / 2, h / 2}, {0, w / 2 - t / 2, h / 2}, rgba);
      b.box({d / 2, t / 2, h / 2}, {0, -w / 2 + t / 2, h / 2}, rgba);
      b.box({t / 2, w / 2, h / 2}, {-d / 2 + t / 2, 0, h / 2}, rgba);
      b.box({d / 2, w / 2, t / 4}, {0, 0, h / 2}, rgba);
      b.flush();
      for (int k = 0; k < 2; ++k) {
        const double bay_lo = k == 0 ? h / 2 + t / 4 : t, bay_hi = k == 0 ? h - t : h / 2 - t / 4;
        const double dh = bay_hi - bay_lo - 0.01, dd = d - t - 0.006, dw = w - 2 * t - 0.006, wt = 0.006;
        const std::string body = it.body + "_drawer" + std::to_string(k);
        x << "<body name=\"" << body << "\" pos=\"" << vec({t / 2 + 0.003, 0, bay_lo + 0.004}) << "\">\n";
        x << "<joint name=\"" << body << "_slide\" type=\"slide\" axis=\"1 0 0\" range=\"0 " << num(0.75 * dd)
          << "\" damping=\"8\" frictionloss=\"0.4\" armature=\"0.05\"/>\n";
        BodyWriter dw_(x, 0.6, 0.8);
        const std::string wood = rgba_of(spec.rgba, 0.9f);
        dw_.box({dd / 2, dw / 2, wt / 2}, {0, 0, wt / 2}, wood);
        dw_.box({dd / 2, wt / 2, dh / 2}, {0, dw / 2 - wt / 2, dh / 2}, wood);
        dw_.box({dd / 2, wt / 2, dh / 2}, {0, -dw / 2 + wt / 2, dh / 2}, wood);
        dw_.box({wt / 2, dw / 2, dh / 2}, {-dd / 2 + wt / 2, 0, dh / 2}, wood);
        // Front panel covers the bay; the handle is a bar on two posts, leaving a gap to hook into.
        dw_.box({0.006, w / 2 - 0.004, (bay_hi - bay_lo) / 2}, {dd / 2 + 0.006, 0, (bay_hi - bay_lo) / 2 - 0.004}, wood);
        const std::string metal = rgba_of({0.75f, 0.76f, 0.78f, 1.f});
        const double hz = (bay_hi - bay_lo) * 0.55;
        dw_.box({0.022, 0.006, 0.006}, {dd / 2 + 0.034, 0.05, hz}, metal);
        dw_.box({0.022, 0.006, 0.006}, {dd / 2 + 0.034, -0.05, hz}, metal);
        dw_.box({0.006, 0.062, 0.008}, {dd / 2 + 0.06, 0, hz}, metal);
        dw_.flush();
        x << "</body>\n";
        parts.push_back({spec.drawers[static_cast<std::size_t>(k)], body, body + "_slide", index, 0.75 * dd});
      }
      break;
    }
    case Kind::button: {
      const double base_h = s[1];
      b.box({0.045, 0.045, base_h / 2}, {0, 0, base_h / 2}, rgba_of({0.2f, 0.2f, 0.22f, 1.f}));
      b.flush();
      const std::string body = it.body + "_cap";
      x << "<body name=\"" << body << "\" pos=\"" << vec({0, 0, base_h}) << "\">\n";
      x << "<joint name=\"" << body << "_press\" type=\"slide\" axis=\"0 0 1\" range=\"-0.016 0\" stiffness=\"250\""
        << " damping=\"3\"/>\n";
      BodyWriter cap(x, 0.03, 1.0);
      cap.cylinder(s[0], 0.009, {0, 0, 0.009}, rgba);
      cap.flush();
      x << "</body>\n";
      parts.push_back({spec.name, body, body + "_press", index, -0.012});
      break;
    }
    case Kind::asset: break;  // written above
    case Kind::lamp: {
      const double r = s[0], h = s[1];
      b.cylinder(r, 0.012, {0, 0, 0.012}, rgba);
      b.cylinder(0.008, h / 2, {0, 0, h / 2}, rgba);
      b.visual_cylinder(0.07, 0.04, {0, 0, h}, rgba_of({0.95f, 0.9f, 0.55f, 1.f}), it.body + "_shade");
      b.box({0.025, 0.035, 0.008}, {r + 0.03, 0, 0.008}, rgba_of({0.2f, 0.2f, 0.22f, 1.f}));
      b.flush();
      // A rocker: +y end up = on. Pressing the raised end down turns the lamp off.
      const std::string body = it.body + "_lever";
      x << "<body name=\"" << body << "\" pos=\"" << vec({r + 0.03, 0, 0.022}) << "\">\n";
      x << "<joint name=\"" << body << "_switch\" type=\"hinge\" axis=\"1 0 0\" range=\"-0.3 0.3\" damping=\"0.02\""
        << " frictionloss=\"0.02\"/>\n";
      BodyWriter lever(x, 0.02, 1.0);
      lever.box({0.014, 0.03, 0.005}, {0, 0, 0.002}, rgba_of({0.9f, 0.9f, 0.9f, 1.f}));
      lever.flush();
      x << "</body>\n";
      parts.push_back({spec.name + " switch", body, body + "_switch", index, spec.initially_on ? 0.3 : -0.3});
      break;
    }
  }
  b.flush();
  x << "</body>\n";
}

/// The asset joints of `item` that the task's init_joints set, by joint name.
std::map<std::string, double> initial_joint_values(const TaskSpec& spec, const ItemSpec& item) {
  std::map<std::string, double> out;
  for (const auto& [part, value] : spec.joints)
    for (std::size_t k = 0; k < item.drawers.size() && k < item.asset_joints.size(); ++k)
      if (item.drawers[k] == part) out[item.asset_joints[k]] = value;
  return out;
}

}  // namespace

Eigen::Isometry3d PlacedItem::frame() const {
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.translation() = position + Eigen::Vector3d(0, 0, origin_height);
  f.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * tilt).toRotationMatrix();
  return f;
}

Eigen::Vector2d PlacedItem::footprint_centre() const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return position.head<2>() + Eigen::Vector2d(c * footprint_offset.x() - s * footprint_offset.y(),
                                              s * footprint_offset.x() + c * footprint_offset.y());
}

std::uint64_t SeededRandom::next() { return splitmix64_next(state_); }

double SeededRandom::uniform(double lo, double hi) { return lo + (hi - lo) * splitmix64_unit(state_); }

// robosuite places the Panda 0.16 m behind the table's near edge (base_xpos_offset["table"]), as LIBERO does.
Eigen::Vector3d panda_mount(const TaskSpec& spec) { return {-spec.table_half[0] - 0.16, 0.0, 0.0}; }

Result<SceneLayout> build_scene(const TaskSpec& spec, std::uint64_t seed, const SceneOptions& options) {
  SeededRandom rng(seed);
  SceneLayout layout;
  layout.items.reserve(spec.items.size());
  auto index_of = [&](const std::string& name) -> int {
    for (std::size_t i = 0; i < layout.items.size(); ++i)
      if (layout.items[i].spec->name == name) return static_cast<int>(i);
    return -1;
  };
  for (const auto& pl : spec.placements) {
    const ItemSpec* item_spec = nullptr;
    for (const auto& i : spec.items)
      if (i.name == pl.item) item_spec = &i;
    PlacedItem it;
    it.spec = item_spec;
    it.body = "item" + std::to_string(layout.items.size());
    for (int k = 0; k < 3; ++k) it.size[static_cast<std::size_t>(k)] = rng.uniform(item_spec->size_min[k], item_spec->size_max[k]);
    it.mass = item_spec->mass * rng.uniform(0.9, 1.1);
    it.friction = item_spec->friction * rng.uniform(0.9, 1.1);
    // LIBERO: a movable object turns as its class says, whatever its region's yaw;
    // a fixture turns by its region's yaw only.
    const bool own_rotation = item_spec->kind == Kind::asset && !item_spec->fixture;
    if (own_rotation) {
      const auto& c = *item_spec->category;
      it.tilt = c.placement_quat ? *c.placement_quat
                                 : Eigen::Quaterniond(Eigen::AngleAxisd(rng.uniform(c.placement_yaw.first, c.placement_yaw.second),
                                                                        Eigen::Vector3d::UnitZ()));
    }
    measure(it);

    const Region* region = nullptr;
    for (const auto& r : spec.regions)
      if (r.name == pl.target) region = &r;
    const int target_item = index_of(region ? region->target : pl.target);
    Eigen::Vector3d base = Eigen::Vector3d::Zero();
    double base_yaw = 0.0;
    if (region && !region->site.empty()) {
      // A site of the target's asset (a drawer's inside, a cabinet's top): on or in its box.
      if (target_item < 0) return make_error(ErrorCode::parse_error, "task: place '" + region->target + "' before '" + pl.item + "'");
      const auto& t = layout.items[static_cast<std::size_t>(target_item)];
      const auto site = t.spec->model->find_site(region->site, initial_joint_values(spec, *t.spec));
      if (!site) return make_error(ErrorCode::parse_error, "task: '" + t.spec->name + "' has no site '" + region->site + "'");
      const auto joints = initial_joint_values(spec, *t.spec);
      const Eigen::Vector3d size(site->site->size[0], site->site->size[1], site->site->size[2]);
      // In the target's frame: the site's box, and the geometry under it the object must stand on.
      const Eigen::Vector3d local_half = site->pose.linear().cwiseAbs() * size;
      const Eigen::Vector3d local_c = site->pose.translation();
      const Aabb footprint{local_c - local_half, local_c + local_half};
      const bool inside = pl.relation == "In";
      double stand = inside ? local_c.z() - local_half.z() : local_c.z() + local_half.z();
      // In: the highest floor inside the box; On: whatever is highest under the box (a stove's burner).
      if (auto floor = t.spec->model->support_under(footprint, inside ? local_c.z() : local_c.z() + local_half.z() + 0.05, joints))
        stand = inside ? std::max(stand, *floor) : std::max(stand, *floor);
      const Eigen::Isometry3d world = t.frame() * Eigen::Translation3d(t.spec->model->root.pos) *
                                      Eigen::Quaterniond(t.spec->model->root.quat);
      it.position = world * Eigen::Vector3d(local_c.x(), local_c.y(), stand + 0.002);
      it.yaw = own_rotation ? 0.0 : t.yaw + rng.uniform(region->yaw_min, region->yaw_max);
      layout.items.push_back(it);
      continue;
    }
    if (target_item >= 0) {
      const auto& t = layout.items[static_cast<std::size_t>(target_item)];
      base = t.position;
      base_yaw = t.yaw;
      base.z() += pl.relation == "In" ? t.floor_height : t.top_height;
      if (pl.relation == "In" && t.floor_height == 0.0)
        return make_error(ErrorCode::parse_error, "task: '" + t.spec->name + "' is not a container");
    }
    bool placed = false;
    for (int attempt = 0; attempt < 300 && !placed; ++attempt) {
      Eigen::Vector3d p = base;
      double yaw = base_yaw;
      if (region) {
        const auto& range = region->ranges[rng.next() % region->ranges.size()];
        Eigen::Vector3d offset(rng.uniform(range[0], range[2]), rng.uniform(range[1], range[3]), 0.0);
        const double c = std::cos(base_yaw), s = std::sin(base_yaw);
        p += Eigen::Vector3d(c * offset.x() - s * offset.y(), s * offset.x() + c * offset.y(), 0.0);
        yaw = own_rotation ? 0.0 : base_yaw + rng.uniform(region->yaw_min, region->yaw_max);
      }
      it.position = p;
      it.yaw = yaw;
      if (target_item >= 0 && !region) {  // directly on/in another item: no overlap test
        placed = true;
        break;
      }
      if (std::abs(p.x()) > spec.table_half[0] - 0.02 || std::abs(p.y()) > spec.table_half[1] - 0.02) continue;
      placed = true;
      for (const auto& other : layout.items) {
        if (std::abs(other.position.z() - p.z()) > 0.02) continue;  // different support surface
        const double margin = other.spec->kind == Kind::asset && it.spec->kind == Kind::asset ? 0.0 : 0.008;
        if ((other.footprint_centre() - it.footprint_centre()).norm() <= other.footprint_radius + it.footprint_radius + margin) {
          placed = false;
          break;
        }
      }
    }
    if (!placed) {
      std::string near;
      for (const auto& other : layout.items)
        if (std::abs(other.position.z() - it.position.z()) <= 0.02 &&
            (other.footprint_centre() - it.footprint_centre()).norm() < other.footprint_radius + it.footprint_radius + 0.008)
          near += (near.empty() ? "" : ", ") + other.spec->name;
      return make_error(ErrorCode::invalid_argument, "task '" + spec.task.id + "': no free place for '" + pl.item + "' in '" +
                                                         pl.target + "'" + (near.empty() ? "" : " (it overlaps " + near + ")"));
    }
    layout.items.push_back(it);
  }

  std::ostringstream x;
  x << "<mujoco model=\"vireskill_tabletop\">\n"
    << "<compiler angle=\"radian\" autolimits=\"true\"/>\n"
    << "<option timestep=\"" << num(options.timestep) << "\" cone=\"elliptic\" impratio=\"10\"/>\n"
    << "<size njmax=\"1000\" nconmax=\"400\"/>\n"
    << "<visual><global offwidth=\"" << options.offscreen_width << "\" offheight=\"" << options.offscreen_height
    << "\" fovy=\"45\"/><quality shadowsize=\"1024\" offsamples=\"0\"/>"
    << "<map znear=\"0.02\" zfar=\"20\"/><headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.4 0.4 0.4\"/></visual>\n"
    << "<statistic extent=\"1.5\" center=\"0 0 0.2\"/>\n"
    << "<default><geom condim=\"3\" solref=\"0.01 1\" solimp=\"0.95 0.99 0.001\"/></default>\n"
    << "<worldbody>\n"
    << "<light directional=\"true\" pos=\"0.5 0.3 2\" dir=\"-0.3 -0.2 -1\" diffuse=\"0.55 0.55 0.55\" castshadow=\"true\"/>\n"
    << "<geom name=\"floor\" type=\"plane\" pos=\"0 0 -0.76\" size=\"4 4 0.1\" rgba=\"0.32 0.33 0.36 1\"/>\n"
    << "<geom name=\"table\" type=\"box\" size=\"" << vec({spec.table_half[0], spec.table_half[1], 0.025})
    << "\" pos=\"0 0 -0.025\" rgba=\"" << vec({spec.table_rgba[0], spec.table_rgba[1], spec.table_rgba[2]})
    << " 1\" friction=\"0.8 0.005 0.0001\"/>\n"
    // Cameras: `front` looks back at the table from +x; `overhead` looks down.
    << (spec.camera ? "<camera name=\"front\" pos=\"" + vec3_text(spec.camera->position) + "\" quat=\"" +
                          vec({spec.camera->orientation.w(), spec.camera->orientation.x(), spec.camera->orientation.y(),
                               spec.camera->orientation.z()}) +
                          "\" fovy=\"" + num(spec.camera->fovy_degrees) + "\"/>\n"
                    : std::string("<camera name=\"front\" pos=\"0.85 0 0.62\" xyaxes=\"0 1 0 -0.55 0 0.835\" fovy=\"50\"/>\n"))
    << "<camera name=\"overhead\" pos=\"0.3 0 1.15\" xyaxes=\"0 1 0 -0.96 0 0.28\" fovy=\"55\"/>\n"
    ;
  const double travel = finger_travel(options.robot);
  // The palm (frame: the TCP between the pads, +z towards the wrist) and its
  // two fingers, sliding along y; the same hand on the floating mount and on the arm.
  auto write_hand = [&](const std::string& palm_attributes, const std::string& palm_joint) {
    x << "<body name=\"palm\" " << palm_attributes << ">\n" << palm_joint
      << (options.robot == RobotKind::panda
              ? "<geom name=\"palm_geom\" type=\"box\" size=\"0.03 0.1 0.028\" pos=\"0 0 0.075\" rgba=\"0.9 0.9 0.92 1\" mass=\"0.73\"/>\n"
              : "<geom name=\"palm_geom\" type=\"box\" size=\"0.022 0.066 0.014\" pos=\"0 0 0.084\" rgba=\"0.25 0.25 0.28 1\" mass=\"0.3\"/>\n"
                "<geom name=\"wrist_geom\" type=\"cylinder\" size=\"0.02 0.03\" pos=\"0 0 0.128\" rgba=\"0.35 0.35 0.38 1\" mass=\"0.1\"/>\n")
      << "<camera name=\"wrist\" pos=\"0.045 0 0.11\" xyaxes=\"0 1 0 -0.5 0 0.0\" fovy=\"70\"/>\n";
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? -1.0 : 1.0;
      const std::string name = side == 0 ? "finger_left" : "finger_right";
      x << "<body name=\"" << name << "\">\n"
        << "<joint name=\"" << name << "_slide\" type=\"slide\" axis=\"0 " << num(sign) << " 0\" range=\"0 "
        << num(travel) << "\" damping=\"4\" armature=\"0.01\"/>\n"
        << "<geom name=\"" << name << "_geom\" type=\"box\" size=\"0.011 0.006 0.045\" pos=\"0 " << num(sign * 0.006)
        << " 0.025\" rgba=\"0.15 0.15 0.17 1\" mass=\"0.05\" condim=\"4\" friction=\"1.4 0.01 0.0001\"/>\n"
        << "</body>\n";
    }
    x << "</body>\n";
  };
  if (options.robot == RobotKind::panda) {
    // The Franka Panda from RobotModel::panda() (its published chain and capsule
    // links), on a pedestal; masses and inertias from shared/robots/panda.md.
    // Arm geoms collide with the scene but not with each other (contype 2).
    static const char* kInertia[8] = {
        "0.629769\" pos=\"-0.041018 -0.00014 0.049974\" fullinertia=\"0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6",
        "4.970684\" pos=\"0.003875 0.002081 -0.04762\" fullinertia=\"0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169",
        "0.646926\" pos=\"-0.003141 -0.02872 0.003495\" fullinertia=\"0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704",
        "3.228604\" pos=\"0.027518 0.039252 -0.066502\" fullinertia=\"0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805",
        "3.587895\" pos=\"-0.05317 0.104419 0.027454\" fullinertia=\"0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641",
        "1.225946\" pos=\"-0.011953 0.041065 -0.038437\" fullinertia=\"0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229",
        "1.666555\" pos=\"0.060149 -0.014117 -0.010517\" fullinertia=\"0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341",
        "0.735522\" pos=\"0.010517 -0.004252 0.061597\" fullinertia=\"0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"};
    const RobotModel panda = RobotModel::panda();
    auto capsules = [&](const std::vector<CollisionShape>& shapes, const std::string& body) {
      int k = 0;
      for (const auto& c : shapes)
        x << "<geom name=\"" << body << "_geom" << k++ << "\" type=\"capsule\" fromto=\"" << vec3_text(c.a) << " "
          << vec3_text(c.b) << "\" size=\"" << num(c.radius) << "\" contype=\"2\" conaffinity=\"1\" mass=\"0\""
          << " rgba=\"0.92 0.92 0.94 1\"/>\n";
    };
    const Eigen::Vector3d mount = panda_mount(spec);
    x << "<geom name=\"pedestal\" type=\"cylinder\" size=\"0.1 " << num(0.5 * (mount.z() + 0.76)) << "\" pos=\""
      << vec({mount.x(), mount.y(), 0.5 * (mount.z() - 0.76)}) << "\" rgba=\"0.2 0.2 0.22 1\"/>\n"
      << "<body name=\"panda_link0\" pos=\"" << vec3_text(mount) << "\">\n<inertial mass=\"" << kInertia[0] << "\"/>\n";
    capsules(panda.base_shapes(), "panda_link0");
    const auto& joints = panda.joints();
    const double damping[7] = {40, 40, 40, 40, 2, 2, 2};
    for (std::size_t i = 0; i < joints.size(); ++i) {
      const auto& j = joints[i];
      const std::string body = "panda_" + j.child_link;
      x << "<body name=\"" << body << "\" pos=\"" << vec3_text(j.origin.position) << "\" quat=\""
        << vec({j.origin.orientation.w(), j.origin.orientation.x(), j.origin.orientation.y(), j.origin.orientation.z()})
        << "\">\n<inertial mass=\"" << kInertia[i + 1] << "\"/>\n"
        << "<joint name=\"panda_" << j.name << "\" axis=\"0 0 1\" range=\"" << num(j.lower) << " " << num(j.upper)
        << "\" damping=\"" << num(damping[i]) << "\" armature=\"0.1\"/>\n";
      // link7's own hand capsules stand for the hand the palm and fingers below are.
      capsules(i + 1 == joints.size() ? std::vector<CollisionShape>{j.shapes.front()} : j.shapes, body);
    }
    // The palm at the TCP, turned so that its +z points back up the hand.
    const Eigen::Quaterniond palm = panda.tool().orientation * Eigen::Quaterniond(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()));
    write_hand("pos=\"" + vec3_text(panda.tool().position) + "\" quat=\"" +
                   vec({palm.w(), palm.x(), palm.y(), palm.z()}) + "\"",
               "");
    for (std::size_t i = 0; i < joints.size(); ++i) x << "</body>\n";
    x << "</body>\n";
  } else {
    x << "<body name=\"ee_target\" mocap=\"true\" pos=\"0.1 0 0.35\"><site name=\"ee_target_site\" size=\"0.004\" rgba=\"0 1 0 0.3\" group=\"3\"/></body>\n";
    write_hand("pos=\"0.1 0 0.35\"", "<freejoint name=\"palm_free\"/>\n");
  }
  for (std::size_t i = 0; i < layout.items.size(); ++i) write_item(x, layout.items[i], layout.parts, static_cast<int>(i));
  x << "</worldbody>\n";
  if (options.robot == RobotKind::floating)
    x << "<equality><weld body1=\"palm\" body2=\"ee_target\" solref=\"0.006 1\" solimp=\"0.95 0.99 0.001\"/></equality>\n";
  x << "<contact><exclude body1=\"finger_left\" body2=\"finger_right\"/>\n";
  // Parts of fixtures ride in or on their fixture: a welded parent is the world
  // to MuJoCo's parent filter, so exclude those pairs explicitly.
  for (const auto& part : layout.parts)
    if (layout.items[static_cast<std::size_t>(part.owner)].spec->kind != Kind::asset)
      x << "<exclude body1=\"" << layout.items[static_cast<std::size_t>(part.owner)].body << "\" body2=\"" << part.body << "\"/>\n";
  // An asset's bodies overlap where LIBERO's meshes nest (drawers in their carcass): never collide within one.
  for (const auto& it : layout.items)
    if (it.spec->kind == Kind::asset)
      for (std::size_t a = 0; a < it.bodies.size(); ++a)
        for (std::size_t b = a + 1; b < it.bodies.size(); ++b)
          x << "<exclude body1=\"" << it.bodies[a] << "\" body2=\"" << it.bodies[b] << "\"/>\n";
  x << "</contact>\n"
    << "<actuator>\n"
    << "<position name=\"finger_left_act\" joint=\"finger_left_slide\" kp=\"300\" ctrlrange=\"0 " << num(travel)
    << "\" forcerange=\"-12 12\"/>\n"
    << "<position name=\"finger_right_act\" joint=\"finger_right_slide\" kp=\"300\" ctrlrange=\"0 " << num(travel)
    << "\" forcerange=\"-12 12\"/>\n";
  if (options.robot == RobotKind::panda) {
    // Joint position servos (MuJoCo's Panda gains) tracking the IK of the
    // planned TCP path; gravity is compensated in the step (mujoco_physics.cpp).
    const double kp[7] = {1000, 1000, 750, 750, 300, 300, 300};
    const double torque[7] = {87, 87, 87, 87, 12, 12, 12};
    for (int i = 0; i < 7; ++i)
      x << "<position name=\"panda_act" << i + 1 << "\" joint=\"panda_joint" << i + 1 << "\" kp=\"" << num(kp[i])
        << "\" forcerange=\"" << num(-torque[i]) << " " << num(torque[i]) << "\"/>\n";
  }
  x    << "</actuator>\n</mujoco>\n";
  layout.xml = x.str();
  return layout;
}

}  // namespace vireskill::sim::detail
