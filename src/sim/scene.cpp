// MJCF generation: table, gripper, cameras and the task's items.
#include "sim/scene.hpp"

#include <cmath>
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
  }
}

void write_item(std::ostringstream& x, const PlacedItem& it, std::vector<PartInfo>& parts, int index) {
  const auto& spec = *it.spec;
  const auto& s = it.size;
  const std::string rgba = rgba_of(spec.rgba);
  const std::string dark = rgba_of(spec.rgba, 0.75f);
  x << "<body name=\"" << it.body << "\" pos=\"" << vec({it.position.x(), it.position.y(), it.position.z()})
    << "\" quat=\"" << quat_yaw(it.yaw) << "\">\n";
  if (!is_fixture(spec.kind)) x << "<freejoint name=\"" << it.body << "_free\"/>\n";
  BodyWriter b(x, is_fixture(spec.kind) ? 0.0 : it.mass, it.friction);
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

}  // namespace

std::uint64_t SeededRandom::next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double SeededRandom::uniform(double lo, double hi) {
  const double u = static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * u;
}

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
    measure(it);

    const Region* region = nullptr;
    for (const auto& r : spec.regions)
      if (r.name == pl.target) region = &r;
    const int target_item = index_of(region ? region->target : pl.target);
    Eigen::Vector3d base = Eigen::Vector3d::Zero();
    double base_yaw = 0.0;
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
        yaw = base_yaw + rng.uniform(region->yaw_min, region->yaw_max);
      }
      it.position = p;
      it.yaw = yaw;
      if (target_item >= 0 && !region) {  // directly on/in another item: no overlap test
        placed = true;
        break;
      }
      if (std::abs(p.x()) > kTableHalfX - 0.02 || std::abs(p.y()) > kTableHalfY - 0.02) continue;
      placed = true;
      for (const auto& other : layout.items) {
        if (std::abs(other.position.z() - p.z()) > 0.02) continue;  // different support surface
        if ((other.position.head<2>() - p.head<2>()).norm() < other.footprint_radius + it.footprint_radius + 0.008) {
          placed = false;
          break;
        }
      }
    }
    if (!placed)
      return make_error(ErrorCode::invalid_argument,
                        "task '" + spec.task.id + "': no free place for '" + pl.item + "' in '" + pl.target + "'");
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
    << "<geom name=\"table\" type=\"box\" size=\"" << vec({kTableHalfX, kTableHalfY, 0.025})
    << "\" pos=\"0 0 -0.025\" rgba=\"0.78 0.7 0.58 1\" friction=\"0.8 0.005 0.0001\"/>\n"
    // Cameras: `front` looks back at the table from +x; `overhead` looks down.
    << "<camera name=\"front\" pos=\"0.85 0 0.62\" xyaxes=\"0 1 0 -0.55 0 0.835\" fovy=\"50\"/>\n"
    << "<camera name=\"overhead\" pos=\"0.3 0 1.15\" xyaxes=\"0 1 0 -0.96 0 0.28\" fovy=\"55\"/>\n"
    << "<body name=\"ee_target\" mocap=\"true\" pos=\"0.1 0 0.35\"><site name=\"ee_target_site\" size=\"0.004\" rgba=\"0 1 0 0.3\" group=\"3\"/></body>\n"
    << "<body name=\"palm\" pos=\"0.1 0 0.35\">\n<freejoint name=\"palm_free\"/>\n"
    << "<geom name=\"palm_geom\" type=\"box\" size=\"0.022 0.066 0.014\" pos=\"0 0 0.084\" rgba=\"0.25 0.25 0.28 1\" mass=\"0.3\"/>\n"
    << "<geom name=\"wrist_geom\" type=\"cylinder\" size=\"0.02 0.03\" pos=\"0 0 0.128\" rgba=\"0.35 0.35 0.38 1\" mass=\"0.1\"/>\n"
    << "<camera name=\"wrist\" pos=\"0.045 0 0.11\" xyaxes=\"0 1 0 -0.5 0 0.0\" fovy=\"70\"/>\n";
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? -1.0 : 1.0;
    const std::string name = side == 0 ? "finger_left" : "finger_right";
    x << "<body name=\"" << name << "\">\n"
      << "<joint name=\"" << name << "_slide\" type=\"slide\" axis=\"0 " << num(sign) << " 0\" range=\"0 "
      << num(kFingerTravel) << "\" damping=\"4\" armature=\"0.01\"/>\n"
      << "<geom name=\"" << name << "_geom\" type=\"box\" size=\"0.011 0.006 0.045\" pos=\"0 " << num(sign * 0.006)
      << " 0.025\" rgba=\"0.15 0.15 0.17 1\" mass=\"0.05\" condim=\"4\" friction=\"1.4 0.01 0.0001\"/>\n"
      << "</body>\n";
  }
  x << "</body>\n";
  for (std::size_t i = 0; i < layout.items.size(); ++i) write_item(x, layout.items[i], layout.parts, static_cast<int>(i));
  x << "</worldbody>\n"
    << "<equality><weld body1=\"palm\" body2=\"ee_target\" solref=\"0.006 1\" solimp=\"0.95 0.99 0.001\"/></equality>\n"
    << "<contact><exclude body1=\"finger_left\" body2=\"finger_right\"/>\n";
  // Parts of fixtures ride in or on their fixture: a welded parent is the world
  // to MuJoCo's parent filter, so exclude those pairs explicitly.
  for (const auto& part : layout.parts)
    x << "<exclude body1=\"" << layout.items[static_cast<std::size_t>(part.owner)].body << "\" body2=\"" << part.body << "\"/>\n";
  x << "</contact>\n"
    << "<actuator>\n"
    << "<position name=\"finger_left_act\" joint=\"finger_left_slide\" kp=\"300\" ctrlrange=\"0 " << num(kFingerTravel)
    << "\" forcerange=\"-12 12\"/>\n"
    << "<position name=\"finger_right_act\" joint=\"finger_right_slide\" kp=\"300\" ctrlrange=\"0 " << num(kFingerTravel)
    << "\" forcerange=\"-12 12\"/>\n"
    << "</actuator>\n</mujoco>\n";
  layout.xml = x.str();
  return layout;
}

}  // namespace vireskill::sim::detail
