// Parsing and validation of task documents.
#include "sim/task_spec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/json_internal.hpp"

namespace vireskill::sim::detail {
namespace {

using nlohmann::json;

struct KindInfo {
  Kind kind;
  std::string_view name;
  std::array<double, 3> default_size;  // full dimensions
  double default_mass;
};

// Sizes are chosen so that every graspable item fits the 10 cm jaw opening.
constexpr KindInfo kKinds[] = {
    {Kind::block, "block", {0.045, 0.045, 0.045}, 0.08},
    {Kind::can, "can", {0.033, 0.09, 0}, 0.15},          // radius, height
    {Kind::bottle, "bottle", {0.03, 0.17, 0}, 0.2},
    {Kind::cup, "cup", {0.032, 0.08, 0}, 0.08},
    {Kind::mug, "mug", {0.034, 0.085, 0}, 0.1},
    {Kind::bowl, "bowl", {0.042, 0.045, 0}, 0.1},
    {Kind::plate, "plate", {0.08, 0.014, 0}, 0.25},
    {Kind::tray, "tray", {0.2, 0.26, 0.025}, 0.5},       // x, y, rim height
    {Kind::basket, "basket", {0.16, 0.18, 0.07}, 0.6},
    {Kind::bin, "bin", {0.16, 0.16, 0.11}, 0.8},
    {Kind::saucepan, "saucepan", {0.06, 0.07, 0}, 0.9},  // radius, height
    {Kind::lid, "lid", {0.068, 0.008, 0}, 0.08},          // radius, disk thickness
    {Kind::cabinet, "cabinet", {0.2, 0.24, 0.22}, 0},     // x (depth), y (width), height
    {Kind::button, "button", {0.03, 0.02, 0}, 0},         // cap radius, base height
    {Kind::lamp, "lamp", {0.05, 0.3, 0}, 0},              // base radius, height
};

const std::map<std::string, std::array<float, 3>>& palette() {
  static const std::map<std::string, std::array<float, 3>> p = {
      {"red", {0.85f, 0.12f, 0.1f}},    {"green", {0.15f, 0.7f, 0.2f}},   {"blue", {0.12f, 0.3f, 0.9f}},
      {"yellow", {0.95f, 0.85f, 0.1f}}, {"white", {0.95f, 0.95f, 0.93f}}, {"black", {0.07f, 0.07f, 0.08f}},
      {"orange", {0.95f, 0.5f, 0.08f}}, {"purple", {0.55f, 0.2f, 0.75f}}, {"grey", {0.5f, 0.5f, 0.52f}},
      {"brown", {0.5f, 0.32f, 0.16f}},  {"pink", {0.95f, 0.5f, 0.7f}},    {"cyan", {0.1f, 0.8f, 0.85f}},
      {"wood", {0.62f, 0.45f, 0.28f}},  {"silver", {0.75f, 0.76f, 0.78f}},
  };
  return p;
}

struct Arity {
  std::string_view name;
  int args;
};
constexpr Arity kPredicates[] = {
    {"On", 2},      {"In", 2},      {"Open", 1},    {"Close", 1},   {"Pressed", 1},
    {"Grasped", 1}, {"Lifted", 1},  {"NextTo", 2},  {"LeftOf", 2},  {"RightOf", 2},
    {"InFrontOf", 2}, {"Behind", 2}, {"InRegion", 2}, {"TurnOn", 1}, {"TurnOff", 1}, {"Up", 1},
};

// Every problem is reported as "task: <path>: <what>" (the shared reader's
// form, core/json_internal.hpp), e.g. "task: $.regions.bowl_region.ranges[0][2]:
// must lie in [-2, 2] metres, got 5".
using json_detail::array;
using json_detail::element_path;
using json_detail::fail;
using json_detail::member_path;
using json_detail::num_in;
using json_detail::optional_field;
using json_detail::str;

constexpr double kMaxRegionOffset = 2.0;  // metres: the whole scene is well within it
constexpr double kPi = 3.14159265358979323846;

std::array<double, 3> size_array(const json& j, const std::string& path) {
  if (!j.is_array() || j.empty() || j.size() > 3) fail(path, "must be an array of 1-3 numbers");
  std::array<double, 3> out{};
  // From 2 mm (thinner is below MuJoCo's contact margins) to the 2 m scene.
  for (std::size_t i = 0; i < j.size(); ++i) out[i] = num_in(j[i], element_path(path, i), 0.002, 2.0, "metres");
  return out;
}

GoalNode parse_goal(const json& j, const std::string& path, int depth) {
  if (depth > 16) fail(path, "goal nesting deeper than 16");
  if (!j.is_array() || j.empty() || !j[0].is_string()) fail(path, "a goal is [\"Op\", args...]");
  GoalNode node;
  const auto op = j[0].get<std::string>();
  if (op == "And" || op == "Or" || op == "Not") {
    node.op = op == "And" ? GoalNode::Op::all : op == "Or" ? GoalNode::Op::any : GoalNode::Op::negate;
    if (j.size() < 2) fail(path, op + " needs at least one operand");
    if (op == "Not" && j.size() != 2) fail(path, "Not takes exactly one operand");
    for (std::size_t i = 1; i < j.size(); ++i) node.children.push_back(parse_goal(j[i], element_path(path, i), depth + 1));
    return node;
  }
  const auto* pred = std::find_if(std::begin(kPredicates), std::end(kPredicates),
                                  [&](const Arity& a) { return a.name == op; });
  if (pred == std::end(kPredicates)) fail(path, "unknown predicate '" + op + "'");
  if (static_cast<int>(j.size()) - 1 != pred->args)
    fail(path, op + " takes " + std::to_string(pred->args) + " argument(s)");
  node.predicate = op;
  for (std::size_t i = 1; i < j.size(); ++i) node.args.push_back(str(j[i], element_path(path, i)));
  return node;
}

// The travel of an articulated part, as the scene builds it (scene.cpp):
// drawers slide out up to 3/4 of their depth, buttons press 16 mm, lamp
// switches rock +-0.3 rad. nullopt for a name that is no such part.
std::optional<std::pair<double, double>> joint_range(const std::vector<ItemSpec>& items, const std::string& part) {
  for (const auto& i : items) {
    if (i.kind == Kind::cabinet && (part == i.drawers[0] || part == i.drawers[1])) {
      const double depth = i.size_min[0] - 0.012 - 0.006;  // the smallest cabinet its size range allows
      return std::pair{0.0, 0.75 * depth};
    }
    if (i.kind == Kind::button && part == i.name) return std::pair{-0.016, 0.0};
    if (i.kind == Kind::asset)
      for (std::size_t k = 0; k < i.drawers.size(); ++k)
        if (part == i.drawers[k])
          for (const auto* joint : i.model->joints())
            if (joint->name == i.asset_joints[k]) return joint->range.value_or(std::pair{-10.0, 10.0});
    if (i.kind == Kind::lamp && part == i.name + " switch") return std::pair{-0.3, 0.3};
  }
  return std::nullopt;
}

/// Task-level fields: id, language, suite, group, libero_source.
void parse_header(const json& doc, TaskSpec& spec) {
  json_detail::only_keys(doc, "$",
                         {"id", "language", "suite", "group", "libero_source", "semantics", "table", "camera", "robot",
                          "fixtures", "objects", "regions", "init", "init_joints", "goal"});
  spec.task.id = json_detail::str_field(doc, "id", "$");
  if (spec.task.id.empty()) fail("$.id", "must not be empty");
  spec.task.description = json_detail::str_field(doc, "language", "$");
  // The instruction is what every planner plans from: an empty one would fail every iteration.
  if (spec.task.description.find_first_not_of(" \t\r\n") == std::string::npos)
    fail("$.language", "must not be empty (the task's instruction)");
  const std::string suite = json_detail::str_or(doc, "suite", "$");
  spec.task.suite = suite.empty() ? "builtin" : suite;
  spec.task.group = json_detail::str_or(doc, "group", "$");
  if (const json* src = optional_field(doc, "libero_source")) spec.task.metadata["libero_source"] = str(*src, "$.libero_source");
  const std::string semantics = json_detail::str_or(doc, "semantics", "$", "vireskill");
  if (semantics != "vireskill" && semantics != "libero") fail("$.semantics", "must be \"vireskill\" or \"libero\"");
  spec.libero_semantics = semantics == "libero";
  spec.robot = json_detail::str_or(doc, "robot", "$");
  if (!spec.robot.empty() && spec.robot != "panda" && spec.robot != "floating") fail("$.robot", "must be \"panda\" or \"floating\"");
  if (const json* c = optional_field(doc, "camera")) {
    json_detail::object(*c, "$.camera");
    json_detail::only_keys(*c, "$.camera", {"position", "quaternion", "fovy_degrees"});
    TaskSpec::CameraPose cam;
    const json& p = json_detail::field(*c, "position", "$.camera");
    if (!p.is_array() || p.size() != 3) fail("$.camera.position", "must be [x, y, z] in metres");
    for (std::size_t i = 0; i < 3; ++i) cam.position[static_cast<Eigen::Index>(i)] = num_in(p[i], element_path("$.camera.position", i), -5.0, 5.0, "metres");
    const json& q = json_detail::field(*c, "quaternion", "$.camera");
    if (!q.is_array() || q.size() != 4) fail("$.camera.quaternion", "must be [w, x, y, z]");
    double v[4];
    for (std::size_t i = 0; i < 4; ++i) v[i] = num_in(q[i], element_path("$.camera.quaternion", i), -1.0, 1.0);
    cam.orientation = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
    if (cam.orientation.norm() < 0.5) fail("$.camera.quaternion", "is not a rotation (its norm is near 0)");
    cam.orientation.normalize();
    if (const json* f = optional_field(*c, "fovy_degrees")) cam.fovy_degrees = num_in(*f, "$.camera.fovy_degrees", 5.0, 150.0, "degrees");
    spec.camera = cam;
  }
  if (const json* t = optional_field(doc, "table")) {
    json_detail::object(*t, "$.table");
    json_detail::only_keys(*t, "$.table", {"half_extents", "zone_z", "rgba"});
    if (const json* h = optional_field(*t, "half_extents")) {
      if (!h->is_array() || h->size() != 2) fail("$.table.half_extents", "must be [half_x, half_y] in metres");
      for (std::size_t i = 0; i < 2; ++i)
        spec.table_half[i] = num_in((*h)[i], element_path("$.table.half_extents", i), 0.2, 2.0, "metres");
    }
    if (const json* z = optional_field(*t, "zone_z")) spec.zone_z = num_in(*z, "$.table.zone_z", -1.0, 1.0, "metres");
    if (const json* c = optional_field(*t, "rgba")) {
      if (!c->is_array() || c->size() != 3) fail("$.table.rgba", "must be [r, g, b] in [0, 1]");
      for (std::size_t i = 0; i < 3; ++i)
        spec.table_rgba[i] = num_in((*c)[i], element_path("$.table.rgba", i), 0.0, 1.0);
    }
  }
}

/// An object built from one of LIBERO's XMLs: {"name", "kind": "asset", "asset": category,
/// "libero_name"?, "parts"?: {joint: part name}, "colour"?}.
ItemSpec parse_asset_item(const json& o, const std::string& path, ItemSpec item, bool fixture_section) {
  item.kind = Kind::asset;
  item.fixture = fixture_section;
  json_detail::only_keys(o, path, {"name", "kind", "asset", "libero_name", "parts", "colour"});
  auto registry = LiberoRegistry::shared();
  if (!registry) fail(path, registry.error().message);
  item.registry = *registry;
  const std::string category = json_detail::str_field(o, "asset", path);
  item.category = item.registry->category(category);
  if (!item.category) fail(member_path(path, "asset"), "unknown LIBERO object category '" + category + "'");
  auto model = item.registry->model(*item.category);
  if (!model) fail(member_path(path, "asset"), model.error().message);
  item.model = *model;
  item.libero_name = json_detail::str_or(o, "libero_name", path);
  const auto& tint = item.category->tint;
  item.rgba = {tint[0], tint[1], tint[2], 1.0f};
  if (const json* c = optional_field(o, "colour")) {
    auto colour = palette().find(str(*c, member_path(path, "colour")));
    if (colour == palette().end()) fail(member_path(path, "colour"), "unknown colour for '" + item.name + "'");
    item.rgba = {colour->second[0], colour->second[1], colour->second[2], 1.0f};
  }
  // Parts: the category's joint -> name table, renamed where the task says so.
  std::map<std::string, std::string> parts = item.category->parts;
  if (const json* p = optional_field(o, "parts")) {
    const std::string pp = member_path(path, "parts");
    if (!p->is_object()) fail(pp, "must map joint names to part names");
    for (auto it = p->begin(); it != p->end(); ++it) {
      if (!parts.count(it.key())) fail(member_path(pp, it.key()), "'" + category + "' has no articulated joint '" + it.key() + "'");
      parts[it.key()] = str(it.value(), member_path(pp, it.key()));
    }
  }
  for (const auto* joint : item.model->joints())
    if (auto it = parts.find(joint->name); it != parts.end()) {
      item.drawers.push_back(it->second);
      item.asset_joints.push_back(joint->name);
    }
  item.mass = 0.0;  // from the asset's densities
  return item;
}

ItemSpec parse_item(const json& o, const std::string& path, bool fixture_section) {
  json_detail::object(o, path);
  ItemSpec item;
  item.name = json_detail::str_field(o, "name", path);
  if (item.name.empty() || item.name == "table") fail(member_path(path, "name"), "invalid item name '" + item.name + "'");
  const auto kind_name = json_detail::str_field(o, "kind", path);
  if (kind_name == "asset") return parse_asset_item(o, path, std::move(item), fixture_section);
  const auto* info = std::find_if(std::begin(kKinds), std::end(kKinds), [&](const KindInfo& k) { return k.name == kind_name; });
  if (info == std::end(kKinds)) fail(member_path(path, "kind"), "unknown kind '" + kind_name + "' for '" + item.name + "'");
  item.kind = info->kind;
  item.fixture = is_fixture(item.kind);
  if (item.kind == Kind::cabinet)
    json_detail::only_keys(o, path, {"name", "kind", "colour", "size", "mass", "friction", "drawers"});
  else if (item.kind == Kind::lamp)
    json_detail::only_keys(o, path, {"name", "kind", "colour", "size", "mass", "friction", "on"});
  else
    json_detail::only_keys(o, path, {"name", "kind", "colour", "size", "mass", "friction"});
  if (fixture_section != is_fixture(item.kind))
    fail(path, "'" + item.name + "': kind " + kind_name + " belongs in '" + (is_fixture(item.kind) ? "fixtures" : "objects") + "'");
  item.colour = json_detail::str_or(o, "colour", path, item.kind == Kind::cabinet ? "wood" : "grey");
  auto colour = palette().find(item.colour);
  if (colour == palette().end()) fail(member_path(path, "colour"), "unknown colour '" + item.colour + "' for '" + item.name + "'");
  item.rgba = {colour->second[0], colour->second[1], colour->second[2], 1.0f};
  item.size_min = item.size_max = info->default_size;
  if (const json* s = optional_field(o, "size")) {
    const std::string sp = member_path(path, "size");
    if (s->is_object()) {
      json_detail::only_keys(*s, sp, {"min", "max"});
      item.size_min = size_array(json_detail::field(*s, "min", sp), member_path(sp, "min"));
      item.size_max = size_array(json_detail::field(*s, "max", sp), member_path(sp, "max"));
    } else {
      item.size_min = item.size_max = size_array(*s, sp);
    }
    for (int i = 0; i < 3; ++i) {
      if (info->default_size[i] == 0.0) item.size_min[i] = item.size_max[i] = 0.0;
      else if (item.size_min[i] == 0.0) fail(sp, item.name + ".size needs all dimensions of a " + kind_name);
      if (item.size_min[i] > item.size_max[i]) fail(sp, item.name + ".size.min exceeds size.max");
    }
  }
  item.mass = info->default_mass;
  if (const json* m = optional_field(o, "mass")) item.mass = num_in(*m, member_path(path, "mass"), 0.001, 20.0, "kg");
  if (const json* f = optional_field(o, "friction")) {
    item.friction = json_detail::num(*f, member_path(path, "friction"));
    if (!(item.friction > 0.0) || item.friction > 3.0) fail(member_path(path, "friction"), "must be a number in (0, 3]");
  }
  if (item.kind == Kind::cabinet) {
    item.drawers = {"top drawer", "bottom drawer"};
    if (const json* d = optional_field(o, "drawers")) {
      if (!d->is_array() || d->size() != 2 || !(*d)[0].is_string() || !(*d)[1].is_string())
        fail(member_path(path, "drawers"), "must name two drawers, top first");
      item.drawers = {(*d)[0].get<std::string>(), (*d)[1].get<std::string>()};
    }
  }
  if (item.kind == Kind::lamp)
    if (const json* on = optional_field(o, "on")) item.initially_on = json_detail::boolean(*on, member_path(path, "on"));
  return item;
}

/// Fixtures first (other items may be placed on them), then objects.
void parse_items(const json& doc, TaskSpec& spec, std::set<std::string>& names) {
  for (const char* section : {"fixtures", "objects"}) {
    const json* list = optional_field(doc, section);
    if (!list) continue;
    const std::string sp = member_path("$", section);
    array(*list, sp);
    for (std::size_t k = 0; k < list->size(); ++k) {
      const std::string path = element_path(sp, k);
      ItemSpec item = parse_item((*list)[k], path, std::string_view(section) == "fixtures");
      std::vector<std::string> new_names{item.name};
      for (const auto& d : item.drawers) new_names.push_back(d);
      if (item.kind == Kind::lamp) new_names.push_back(item.name + " switch");
      for (const auto& n : new_names)
        if (!names.insert(n).second) fail(path, "duplicate name '" + n + "'");
      spec.items.push_back(std::move(item));
    }
  }
  if (spec.items.empty()) fail("$", "a task needs at least one object or fixture");
}

const json& empty_ranges() {
  static const json none = json::array();
  return none;
}

void parse_regions(const json& doc, TaskSpec& spec, const std::set<std::string>& names) {
  const json* regions = optional_field(doc, "regions");
  if (!regions) return;
  if (!regions->is_object()) fail("$.regions", "must be an object of name -> region");
  for (auto it = regions->begin(); it != regions->end(); ++it) {
    Region r;
    r.name = it.key();
    const std::string path = member_path("$.regions", r.name);
    const json& v = json_detail::object(it.value(), path);
    json_detail::only_keys(v, path, {"target", "site", "ranges", "yaw"});
    r.target = json_detail::str_or(v, "target", path, "table");
    if (!names.count(r.target)) fail(member_path(path, "target"), "region '" + r.name + "' targets unknown '" + r.target + "'");
    r.site = json_detail::str_or(v, "site", path);
    if (!r.site.empty()) {
      const auto target = std::find_if(spec.items.begin(), spec.items.end(), [&](const ItemSpec& i) { return i.name == r.target; });
      if (target == spec.items.end() || target->kind != Kind::asset || !target->model->find_site(r.site))
        fail(member_path(path, "site"), "region '" + r.name + "': '" + r.target + "' has no site '" + r.site + "'");
    }
    const json* ranges = optional_field(v, "ranges");
    if (!r.site.empty() && !ranges) ranges = &empty_ranges();
    else if (!ranges || !ranges->is_array() || ranges->empty())
      fail(path, "region '" + r.name + "' needs 'ranges': [[x_min, y_min, x_max, y_max], ...]");
    for (std::size_t k = 0; k < ranges->size(); ++k) {
      const std::string rp = element_path(member_path(path, "ranges"), k);
      const json& range = (*ranges)[k];
      if (!range.is_array() || range.size() != 4) fail(rp, "region '" + r.name + "' ranges hold 4 numbers");
      std::array<double, 4> a{};
      for (std::size_t i = 0; i < 4; ++i)
        a[i] = num_in(range[i], element_path(rp, i), -kMaxRegionOffset, kMaxRegionOffset, "metres");
      if (a[0] > a[2] || a[1] > a[3]) fail(rp, "region '" + r.name + "' range has min > max");
      r.ranges.push_back(a);
    }
    if (const json* y = optional_field(v, "yaw")) {
      const std::string yp = member_path(path, "yaw");
      if (!y->is_array() || y->size() != 2) fail(yp, "region '" + r.name + "' yaw is [min, max] in radians");
      r.yaw_min = num_in((*y)[0], element_path(yp, 0), -2 * kPi, 2 * kPi, "radians");
      r.yaw_max = num_in((*y)[1], element_path(yp, 1), -2 * kPi, 2 * kPi, "radians");
      if (r.yaw_min > r.yaw_max) fail(yp, "region '" + r.name + "' yaw is [min, max] in radians");
    }
    if (names.count(r.name)) fail(path, "region name '" + r.name + "' clashes with an item");
    spec.regions.push_back(std::move(r));
  }
}

bool region_or_item(const TaskSpec& spec, const std::set<std::string>& names, const std::string& n) {
  return names.count(n) ||
         std::any_of(spec.regions.begin(), spec.regions.end(), [&](const Region& r) { return r.name == n; });
}

void parse_placements(const json& doc, TaskSpec& spec, const std::set<std::string>& names) {
  const json* init = optional_field(doc, "init");
  if (!init || !init->is_array()) fail("$.init", "missing 'init' (placements)");
  std::set<std::string> placed;
  for (std::size_t k = 0; k < init->size(); ++k) {
    const std::string path = element_path("$.init", k);
    const json& p = (*init)[k];
    if (!p.is_array() || p.size() != 3 || !p[0].is_string() || !p[1].is_string() || !p[2].is_string())
      fail(path, "init entries are [\"On\"|\"In\", item, region-or-item]");
    Placement pl{p[0].get<std::string>(), p[1].get<std::string>(), p[2].get<std::string>()};
    if (pl.relation != "On" && pl.relation != "In") fail(path, "init relation must be On or In");
    const bool known = std::any_of(spec.items.begin(), spec.items.end(), [&](const ItemSpec& i) { return i.name == pl.item; });
    if (!known) fail(path, "init places unknown item '" + pl.item + "'");
    if (!region_or_item(spec, names, pl.target) || pl.target == "table")
      fail(path, "init target '" + pl.target + "' is not a region or item");
    if (!placed.insert(pl.item).second) fail(path, "'" + pl.item + "' is placed twice");
    // Targets must be placed before the items on them.
    const bool target_is_item =
        std::any_of(spec.items.begin(), spec.items.end(), [&](const ItemSpec& i) { return i.name == pl.target; });
    if (target_is_item && !placed.count(pl.target)) fail(path, "place '" + pl.target + "' before '" + pl.item + "'");
    spec.placements.push_back(std::move(pl));
  }
  for (const auto& i : spec.items)
    if (!placed.count(i.name)) fail("$.init", "'" + i.name + "' has no init placement");
}

void parse_joints(const json& doc, TaskSpec& spec, const std::set<std::string>& names) {
  const json* j = optional_field(doc, "init_joints");
  if (!j) return;
  if (!j->is_object()) fail("$.init_joints", "must be an object of part name -> value");
  for (auto it = j->begin(); it != j->end(); ++it) {
    const std::string path = member_path("$.init_joints", it.key());
    if (!names.count(it.key())) fail(path, "init_joints names unknown part '" + it.key() + "'");
    auto range = joint_range(spec.items, it.key());
    if (!range) fail(path, "init_joints: '" + it.key() + "' is not a drawer, button or lamp switch");
    try {
      spec.joints.emplace_back(it.key(), num_in(it.value(), path, range->first, range->second));
    } catch (const json_detail::ReadError& e) {
      fail(path, "init_joints: '" + it.key() + "' " + std::string(e.what()).substr(path.size() + 2));
    }
  }
}

void parse_goal_section(const json& doc, TaskSpec& spec, const std::set<std::string>& names) {
  spec.goal = parse_goal(json_detail::field(doc, "goal", "$"), "$.goal", 0);
  std::vector<const GoalNode*> leaves;
  collect_leaves(spec.goal, leaves);
  for (const auto* leaf : leaves)
    for (const auto& a : leaf->args)
      if (!region_or_item(spec, names, a)) fail("$.goal", "goal " + leaf->predicate + " names unknown '" + a + "'");
}

TaskSpec parse_document(const json& doc) {
  json_detail::object(doc, "$");
  TaskSpec spec;
  parse_header(doc, spec);
  std::set<std::string> names{"table"};
  parse_items(doc, spec, names);
  parse_regions(doc, spec, names);
  parse_placements(doc, spec, names);
  parse_joints(doc, spec, names);
  parse_goal_section(doc, spec, names);
  return spec;
}

}  // namespace

std::string_view to_string(Kind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k.name;
  return "unknown";
}

bool is_fixture(Kind kind) { return kind == Kind::cabinet || kind == Kind::button || kind == Kind::lamp; }  // asset: per item

Result<TaskSpec> parse_task_spec(std::string_view json_text) {
  const json doc = json::parse(json_text.begin(), json_text.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return make_error(ErrorCode::parse_error, "task: malformed JSON");
  // nlohmann-json keeps the last of two equal keys: a task file says one thing once.
  if (auto dup = json_detail::duplicate_key(json_text)) return make_error(ErrorCode::parse_error, "task: " + *dup + ": duplicate key");
  return json_detail::read([&]() -> Result<TaskSpec> { return parse_document(doc); }, "task");
}

std::string describe(const GoalNode& node) {
  std::string out;
  if (node.op == GoalNode::Op::leaf) {
    out = node.predicate + "(";
    for (std::size_t i = 0; i < node.args.size(); ++i) out += (i ? ", " : "") + node.args[i];
    return out + ")";
  }
  out = node.op == GoalNode::Op::all ? "And(" : node.op == GoalNode::Op::any ? "Or(" : "Not(";
  for (std::size_t i = 0; i < node.children.size(); ++i) out += (i ? ", " : "") + describe(node.children[i]);
  return out + ")";
}

void collect_leaves(const GoalNode& node, std::vector<const GoalNode*>& out) {
  if (node.op == GoalNode::Op::leaf) out.push_back(&node);
  for (const auto& c : node.children) collect_leaves(c, out);
}

}  // namespace vireskill::sim::detail
