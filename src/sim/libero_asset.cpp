// Reading LIBERO's object XMLs (tinyxml2) into the parts the world rebuilds.
#include "sim/libero_asset.hpp"

#include <tinyxml2.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

namespace vireskill::sim::detail {
namespace {

using tinyxml2::XMLElement;

/// Up to `n` numbers from an attribute; nullopt when absent, an error when not numbers.
struct Reader {
  const std::string& path;

  [[noreturn]] void fail(const XMLElement* e, const std::string& what) const {
    throw std::runtime_error(path + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": " + what);
  }
  std::vector<double> numbers(const XMLElement* e, const char* attr, std::size_t min_count, std::size_t max_count) const {
    return numbers(e, attr, e->Attribute(attr), min_count, max_count);
  }
  /// `text` is the attribute's value, the element's own or its default class's; errors name the element's line.
  std::vector<double> numbers(const XMLElement* e, const char* attr, const char* text, std::size_t min_count,
                              std::size_t max_count) const {
    std::vector<double> out;
    if (!text) return out;
    std::istringstream in(text);
    std::string word;
    while (in >> word) {
      char* end = nullptr;
      const double v = std::strtod(word.c_str(), &end);
      if (end == word.c_str() || *end != '\0' || !std::isfinite(v))
        fail(e, std::string("<") + e->Name() + "> " + attr + " is not a list of numbers: '" + text + "'");
      out.push_back(v);
    }
    if (out.size() < min_count || out.size() > max_count)
      fail(e, std::string("<") + e->Name() + "> " + attr + " needs " + std::to_string(min_count) +
                  (min_count == max_count ? "" : "-" + std::to_string(max_count)) + " numbers, got " +
                  std::to_string(out.size()));
    return out;
  }
  Eigen::Vector3d vec3(const XMLElement* e, const char* attr, const Eigen::Vector3d& fallback) const {
    auto v = numbers(e, attr, 3, 3);
    return v.empty() ? fallback : Eigen::Vector3d(v[0], v[1], v[2]);
  }
  Eigen::Quaterniond rotation(const XMLElement* e) const {
    auto text = [&](const char* a) { const char* t = e->Attribute(a); return std::string(t ? t : ""); };
    for (const char* a : {"quat", "euler", "axisangle"}) numbers(e, a, 0, 4);  // validates
    for (const char* a : {"xyaxes", "zaxis", "fromto"})
      if (e->Attribute(a)) fail(e, std::string("<") + e->Name() + "> uses '" + a + "', which this reader does not model");
    return rotation_of(text("quat"), text("euler"), text("axisangle"));
  }
};

using Defaults = std::map<std::string, std::map<std::string, std::string>>;  // class -> geom attributes

/// An attribute of a geom, from the geom itself or its default class.
const char* attribute(const XMLElement* e, const char* name, const Defaults& defaults) {
  if (const char* v = e->Attribute(name)) return v;
  if (const char* cls = e->Attribute("class")) {
    auto d = defaults.find(cls);
    if (d != defaults.end()) {
      auto a = d->second.find(name);
      if (a != d->second.end()) return a->second.c_str();
    }
  }
  return nullptr;
}

void collect_defaults(const XMLElement* node, Defaults& out) {
  for (const XMLElement* d = node; d; d = d->NextSiblingElement("default")) {
    if (const char* cls = d->Attribute("class"))
      if (const XMLElement* g = d->FirstChildElement("geom"))
        for (const auto* a = g->FirstAttribute(); a; a = a->Next()) out[cls][a->Name()] = a->Value();
    if (const XMLElement* inner = d->FirstChildElement("default")) collect_defaults(inner, out);
  }
}

bool collides(const XMLElement* g, const Defaults& defaults) {
  const char* group = attribute(g, "group", defaults);
  const char* contype = attribute(g, "contype", defaults);
  const char* conaffinity = attribute(g, "conaffinity", defaults);
  if (contype && conaffinity && std::atoi(contype) == 0 && std::atoi(conaffinity) == 0) return false;
  // LIBERO's convention: group 1 is visual, group 0 (or none) collides.
  return !group || std::atoi(group) != 1;
}

AssetBody read_body(const XMLElement* e, const Reader& r, const Defaults& defaults) {
  AssetBody body;
  if (const char* n = e->Attribute("name")) body.name = n;
  body.pos = r.vec3(e, "pos", Eigen::Vector3d::Zero());
  body.quat = r.rotation(e);
  for (const XMLElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    const std::string tag = c->Name();
    if (tag == "body") {
      body.children.push_back(read_body(c, r, defaults));
    } else if (tag == "geom") {
      if (!collides(c, defaults)) continue;
      AssetGeom g;
      const char* type = attribute(c, "type", defaults);
      g.type = type ? type : "sphere";
      if (g.type == "mesh" || g.type == "hfield" || g.type == "plane")
        r.fail(c, "a colliding " + g.type + " geom: only primitive collision geoms are modelled");
      if (g.type != "box" && g.type != "cylinder" && g.type != "capsule" && g.type != "sphere" && g.type != "ellipsoid")
        r.fail(c, "unknown geom type '" + g.type + "'");
      auto read_list = [&](const char* attr, std::size_t lo, std::size_t hi) {
        return r.numbers(c, attr, attribute(c, attr, defaults), lo, hi);
      };
      const auto size = read_list("size", 1, 3);
      if (size.empty()) r.fail(c, "a collision geom without 'size'");
      for (std::size_t k = 0; k < size.size(); ++k) g.size[k] = size[k];
      const auto pos = read_list("pos", 3, 3);
      if (!pos.empty()) g.pos = Eigen::Vector3d(pos[0], pos[1], pos[2]);
      g.quat = r.rotation(c);
      const auto friction = read_list("friction", 1, 3);
      for (std::size_t k = 0; k < friction.size(); ++k) g.friction[k] = friction[k];
      const auto density = read_list("density", 1, 1);
      if (!density.empty()) g.density = density[0];
      const auto mass = read_list("mass", 1, 1);
      if (!mass.empty()) g.mass = mass[0];
      body.geoms.push_back(g);
    } else if (tag == "site") {
      AssetSite s;
      if (const char* n = c->Attribute("name")) s.name = n;
      if (const char* t = c->Attribute("type")) s.type = t;
      const auto size = r.numbers(c, "size", 1, 3);
      for (std::size_t k = 0; k < size.size(); ++k) s.size[k] = size[k];
      s.pos = r.vec3(c, "pos", Eigen::Vector3d::Zero());
      s.quat = r.rotation(c);
      body.sites.push_back(s);
    } else if (tag == "joint") {
      AssetJoint j;
      if (const char* n = c->Attribute("name")) j.name = n;
      if (const char* t = c->Attribute("type")) j.type = t;
      if (j.type != "hinge" && j.type != "slide") r.fail(c, "a " + j.type + " joint inside an object is not modelled");
      j.pos = r.vec3(c, "pos", Eigen::Vector3d::Zero());
      j.axis = r.vec3(c, "axis", Eigen::Vector3d::UnitZ());
      if (j.axis.norm() < 1e-9) r.fail(c, "a joint axis of zero length");
      j.axis.normalize();
      const auto range = r.numbers(c, "range", 2, 2);
      const char* limited = c->Attribute("limited");
      if (!range.empty() && !(limited && std::string(limited) == "false")) j.range = std::pair{range[0], range[1]};
      for (auto [attr, out] : {std::pair{"damping", &j.damping}, {"armature", &j.armature}, {"frictionloss", &j.frictionloss}}) {
        const auto v = r.numbers(c, attr, 1, 1);
        if (!v.empty()) *out = v[0];
      }
      body.joints.push_back(j);
    } else if (tag == "inertial") {
      AssetInertial in;
      in.pos = r.vec3(c, "pos", Eigen::Vector3d::Zero());
      const auto mass = r.numbers(c, "mass", 1, 1);
      if (mass.empty() || !(mass[0] > 0)) r.fail(c, "an inertial needs a positive mass");
      in.mass = mass[0];
      in.diaginertia = r.vec3(c, "diaginertia", Eigen::Vector3d::Constant(1e-4));
      body.inertial = in;
    } else if (tag == "include" || tag == "composite" || tag == "flexcomp") {
      r.fail(c, "<" + tag + "> inside an object is not modelled");
    }
    // freejoint, camera, light: the world supplies its own.
  }
  return body;
}

Eigen::Isometry3d pose_of(const Eigen::Vector3d& pos, const Eigen::Quaterniond& quat) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = quat.normalized().toRotationMatrix();
  t.translation() = pos;
  return t;
}

/// The corners (or extreme points) of a geom, in its parent body's frame.
void extend_bounds(const AssetGeom& g, const Eigen::Isometry3d& body, Aabb& box, bool& any) {
  const Eigen::Isometry3d frame = body * pose_of(g.pos, g.quat);
  Eigen::Vector3d half;
  if (g.type == "box" || g.type == "ellipsoid") half = {g.size[0], g.size[1], g.size[2]};
  else if (g.type == "cylinder") half = {g.size[0], g.size[0], g.size[1]};
  else if (g.type == "capsule") half = {g.size[0], g.size[0], g.size[1] + g.size[0]};
  else half = Eigen::Vector3d::Constant(g.size[0]);
  // The rotated box's world half-extents: |R| * half.
  const Eigen::Vector3d extent = frame.linear().cwiseAbs() * half;
  const Eigen::Vector3d c = frame.translation();
  if (!any) box = {c - extent, c + extent};
  else box = box.merged({c - extent, c + extent});
  any = true;
}

void walk_bounds(const AssetBody& b, const Eigen::Isometry3d& parent, Aabb& box, bool& any) {
  const Eigen::Isometry3d frame = parent * pose_of(b.pos, b.quat);
  for (const auto& g : b.geoms) extend_bounds(g, frame, box, any);
  for (const auto& c : b.children) walk_bounds(c, frame, box, any);
}

/// A body's frame after its own joints moved by `values` (slide: along the axis; hinge: about it).
Eigen::Isometry3d articulated(const AssetBody& b, const Eigen::Isometry3d& frame, const std::map<std::string, double>& values) {
  Eigen::Isometry3d out = frame;
  for (const auto& j : b.joints) {
    auto v = values.find(j.name);
    if (v == values.end()) continue;
    Eigen::Isometry3d move = Eigen::Isometry3d::Identity();
    if (j.type == "slide") {
      move.translation() = j.axis * v->second;
    } else {
      move.translate(j.pos);
      move.rotate(Eigen::AngleAxisd(v->second, j.axis));
      move.translate(-j.pos);
    }
    out = out * move;
  }
  return out;
}

bool walk_sites(const AssetBody& b, const Eigen::Isometry3d& parent, const std::string& name, AssetSiteInfo& out,
                const std::map<std::string, double>& values) {
  const Eigen::Isometry3d frame = articulated(b, parent * pose_of(b.pos, b.quat), values);
  out.path.push_back(&b);
  for (const auto& s : b.sites)
    if (s.name == name) {
      out.site = &s;
      out.pose = frame * pose_of(s.pos, s.quat);
      return true;
    }
  for (const auto& c : b.children)
    if (walk_sites(c, frame, name, out, values)) return true;
  out.path.pop_back();
  return false;
}

void walk_support(const AssetBody& b, const Eigen::Isometry3d& parent, const std::map<std::string, double>& values,
                  const Aabb& footprint, double below_z, std::optional<double>& best) {
  const Eigen::Isometry3d frame = articulated(b, parent * pose_of(b.pos, b.quat), values);
  for (const auto& g : b.geoms) {
    Aabb box;
    bool any = false;
    extend_bounds(g, frame, box, any);
    const bool overlaps = box.min.x() < footprint.max.x() && box.max.x() > footprint.min.x() &&
                          box.min.y() < footprint.max.y() && box.max.y() > footprint.min.y();
    if (overlaps && box.max.z() <= below_z && (!best || box.max.z() > *best)) best = box.max.z();
  }
  for (const auto& c : b.children) walk_support(c, frame, values, footprint, below_z, best);
}

void walk_joints(const AssetBody& b, std::vector<const AssetJoint*>& out) {
  for (const auto& j : b.joints) out.push_back(&j);
  for (const auto& c : b.children) walk_joints(c, out);
}

}  // namespace

Eigen::Quaterniond rotation_of(const std::string& quat, const std::string& euler, const std::string& axisangle) {
  auto parse = [](const std::string& s) {
    std::vector<double> v;
    std::istringstream in(s);
    double x;
    while (in >> x) v.push_back(x);
    return v;
  };
  if (!quat.empty()) {
    auto q = parse(quat);
    if (q.size() == 4) {
      Eigen::Quaterniond r(q[0], q[1], q[2], q[3]);
      return r.norm() > 1e-12 ? r.normalized() : Eigen::Quaterniond::Identity();
    }
  }
  if (!euler.empty()) {
    auto e = parse(euler);
    // MuJoCo's default eulerseq "xyz": rotations about the moving x, then y, then z.
    if (e.size() == 3)
      return Eigen::Quaterniond(Eigen::AngleAxisd(e[0], Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(e[1], Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(e[2], Eigen::Vector3d::UnitZ()));
  }
  if (!axisangle.empty()) {
    auto a = parse(axisangle);
    if (a.size() == 4) {
      Eigen::Vector3d axis(a[0], a[1], a[2]);
      if (axis.norm() > 1e-12) return Eigen::Quaterniond(Eigen::AngleAxisd(a[3], axis.normalized()));
    }
  }
  return Eigen::Quaterniond::Identity();
}

Aabb AssetModel::collision_bounds(const Eigen::Isometry3d& frame) const {
  Aabb box;
  bool any = false;
  walk_bounds(root, frame, box, any);
  return any ? box : Aabb{frame.translation(), frame.translation()};
}

std::optional<AssetSiteInfo> AssetModel::find_site(const std::string& name,
                                                  const std::map<std::string, double>& joint_values) const {
  AssetSiteInfo info;
  for (const auto& s : descriptive_sites)
    if (s.name == name) {
      info.site = &s;
      info.pose = pose_of(s.pos, s.quat);
      return info;
    }
  if (!walk_sites(root, Eigen::Isometry3d::Identity(), name, info, joint_values)) return std::nullopt;
  // The root's own placement is the world's: report poses in the root frame.
  info.pose = pose_of(root.pos, root.quat).inverse() * info.pose;
  return info;
}

std::optional<double> AssetModel::support_under(const Aabb& footprint, double below_z,
                                                const std::map<std::string, double>& joint_values) const {
  std::optional<double> best;
  walk_support(root, Eigen::Isometry3d::Identity(), joint_values, footprint, below_z, best);
  return best;
}

std::vector<const AssetJoint*> AssetModel::joints() const {
  std::vector<const AssetJoint*> out;
  walk_joints(root, out);
  return out;
}

Result<AssetModel> read_asset(const std::string& path) {
  tinyxml2::XMLDocument doc;
  const auto status = doc.LoadFile(path.c_str());
  if (status == tinyxml2::XML_ERROR_FILE_NOT_FOUND || status == tinyxml2::XML_ERROR_FILE_COULD_NOT_BE_OPENED ||
      status == tinyxml2::XML_ERROR_FILE_READ_ERROR)
    return make_error(ErrorCode::io_error, "libero asset: cannot read '" + path + "'");
  if (status != tinyxml2::XML_SUCCESS)
    return make_error(ErrorCode::parse_error, "libero asset: " + path + ":" + std::to_string(doc.ErrorLineNum()) +
                                                  ": malformed XML (" + doc.ErrorStr() + ")");
  try {
    Reader r{path};
    const XMLElement* mujoco = doc.FirstChildElement("mujoco");
    if (!mujoco) r.fail(nullptr, "no <mujoco> element");
    Defaults defaults;
    if (const XMLElement* d = mujoco->FirstChildElement("default")) collect_defaults(d, defaults);
    if (const XMLElement* compiler = mujoco->FirstChildElement("compiler"))
      if (const char* angle = compiler->Attribute("angle"); angle && std::string(angle) == "degree")
        r.fail(compiler, "angles in degrees are not modelled");
    const XMLElement* world = mujoco->FirstChildElement("worldbody");
    const XMLElement* top = world ? world->FirstChildElement("body") : nullptr;
    if (!top) r.fail(world, "no <worldbody><body>");
    AssetModel model;
    model.path = path;
    // robosuite takes the body named "object" as the object, without its own
    // pos and quat; the outer body's sites (bottom_site, top_site,
    // horizontal_radius_site) only describe it.
    const XMLElement* object = top->FirstChildElement("body");
    while (object && !(object->Attribute("name") && std::string(object->Attribute("name")) == "object"))
      object = object->NextSiblingElement("body");
    if (object) {
      model.root = read_body(object, r, defaults);
      model.root.pos = Eigen::Vector3d::Zero();
      model.root.quat = Eigen::Quaterniond::Identity();
      AssetBody outer = read_body(top, r, defaults);
      model.descriptive_sites = std::move(outer.sites);
    } else {
      model.root = read_body(top, r, defaults);
    }
    bool any = false;
    Aabb box;
    walk_bounds(model.root, Eigen::Isometry3d::Identity(), box, any);
    if (!any) r.fail(top, "no collision geom");
    return model;
  } catch (const std::runtime_error& e) {
    return make_error(ErrorCode::parse_error, std::string("libero asset: ") + e.what());
  }
}

}  // namespace vireskill::sim::detail
