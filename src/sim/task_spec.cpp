// Parsing and validation of task documents.
#include "sim/task_spec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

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
    {"InFrontOf", 2}, {"Behind", 2}, {"InRegion", 2}, {"TurnOn", 1}, {"TurnOff", 1},
};

Error bad(const std::string& what) { return make_error(ErrorCode::parse_error, "task: " + what); }

constexpr double kMaxRegionOffset = 2.0;
constexpr double kPi = 3.14159265358979323846;

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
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
    if (i.kind == Kind::lamp && part == i.name + " switch") return std::pair{-0.3, 0.3};
  }
  return std::nullopt;
}

Result<std::array<double, 3>> size_array(const json& j, const std::string& where) {
  if (!j.is_array() || j.empty() || j.size() > 3) return bad(where + " must be an array of 1-3 numbers");
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number()) return bad(where + " must hold numbers");
    out[i] = j[i].get<double>();
    // From 2 mm (thinner is below MuJoCo's contact margins) to the 2 m scene.
    if (!(out[i] >= 0.002) || out[i] > 2.0) return bad(where + " values must lie in [0.002, 2] metres");
  }
  return out;
}

Result<GoalNode> parse_goal(const json& j, int depth) {
  if (depth > 16) return bad("goal nesting deeper than 16");
  if (!j.is_array() || j.empty() || !j[0].is_string()) return bad("a goal is [\"Op\", args...]");
  GoalNode node;
  const auto op = j[0].get<std::string>();
  if (op == "And" || op == "Or" || op == "Not") {
    node.op = op == "And" ? GoalNode::Op::all : op == "Or" ? GoalNode::Op::any : GoalNode::Op::negate;
    if (j.size() < 2) return bad(op + " needs at least one operand");
    if (op == "Not" && j.size() != 2) return bad("Not takes exactly one operand");
    for (std::size_t i = 1; i < j.size(); ++i) {
      auto child = parse_goal(j[i], depth + 1);
      if (!child) return child.error();
      node.children.push_back(std::move(*child));
    }
    return node;
  }
  const auto* pred = std::find_if(std::begin(kPredicates), std::end(kPredicates),
                                  [&](const Arity& a) { return a.name == op; });
  if (pred == std::end(kPredicates)) return bad("unknown predicate '" + op + "'");
  if (static_cast<int>(j.size()) - 1 != pred->args)
    return bad(op + " takes " + std::to_string(pred->args) + " argument(s)");
  node.predicate = op;
  for (std::size_t i = 1; i < j.size(); ++i) {
    if (!j[i].is_string()) return bad(op + " arguments must be names");
    node.args.push_back(j[i].get<std::string>());
  }
  return node;
}

Result<TaskSpec> parse_impl(const json& doc) {
  if (!doc.is_object()) return bad("the document must be a JSON object");
  TaskSpec spec;
  auto str = [&](const char* key, bool required) -> Result<std::string> {
    if (!doc.contains(key)) {
      if (required) return bad(std::string("missing '") + key + "'");
      return std::string();
    }
    if (!doc[key].is_string()) return bad(std::string("'") + key + "' must be a string");
    return doc[key].get<std::string>();
  };
  auto id = str("id", true);
  if (!id) return id.error();
  if (id->empty()) return bad("'id' must not be empty");
  auto language = str("language", true);
  if (!language) return language.error();
  auto suite = str("suite", false);
  auto group = str("group", false);
  if (!suite) return suite.error();
  if (!group) return group.error();
  spec.task.id = *id;
  spec.task.description = *language;
  spec.task.suite = suite->empty() ? "builtin" : *suite;
  spec.task.group = *group;
  if (doc.contains("libero_source")) {
    if (!doc["libero_source"].is_string()) return bad("'libero_source' must be a string");
    spec.task.metadata["libero_source"] = doc["libero_source"].get<std::string>();
  }

  std::set<std::string> names{"table"};
  // Items: fixtures first (other items may be placed on them), then objects.
  for (const char* section : {"fixtures", "objects"}) {
    if (!doc.contains(section)) continue;
    const auto& list = doc[section];
    if (!list.is_array()) return bad(std::string("'") + section + "' must be an array");
    for (const auto& o : list) {
      if (!o.is_object() || !o.contains("name") || !o["name"].is_string() || !o.contains("kind") ||
          !o["kind"].is_string())
        return bad(std::string(section) + " entries need string 'name' and 'kind'");
      ItemSpec item;
      item.name = o["name"].get<std::string>();
      if (item.name.empty() || item.name == "table") return bad("invalid item name '" + item.name + "'");
      const auto kind_name = o["kind"].get<std::string>();
      const auto* info = std::find_if(std::begin(kKinds), std::end(kKinds),
                                      [&](const KindInfo& k) { return k.name == kind_name; });
      if (info == std::end(kKinds)) return bad("unknown kind '" + kind_name + "' for '" + item.name + "'");
      item.kind = info->kind;
      const bool fixture_section = std::string_view(section) == "fixtures";
      if (fixture_section != is_fixture(item.kind))
        return bad("'" + item.name + "': kind " + kind_name + " belongs in '" +
                   (is_fixture(item.kind) ? "fixtures" : "objects") + "'");
      item.colour = o.value("colour", std::string(item.kind == Kind::cabinet ? "wood" : "grey"));
      auto colour = palette().find(item.colour);
      if (colour == palette().end()) return bad("unknown colour '" + item.colour + "' for '" + item.name + "'");
      item.rgba = {colour->second[0], colour->second[1], colour->second[2], 1.0f};
      item.size_min = item.size_max = info->default_size;
      if (o.contains("size")) {
        const auto& s = o["size"];
        if (s.is_object()) {
          if (!s.contains("min") || !s.contains("max")) return bad("'size' object needs 'min' and 'max'");
          auto lo = size_array(s["min"], item.name + ".size.min");
          auto hi = size_array(s["max"], item.name + ".size.max");
          if (!lo) return lo.error();
          if (!hi) return hi.error();
          item.size_min = *lo;
          item.size_max = *hi;
        } else {
          auto fixed = size_array(s, item.name + ".size");
          if (!fixed) return fixed.error();
          item.size_min = item.size_max = *fixed;
        }
        for (int i = 0; i < 3; ++i) {
          if (info->default_size[i] == 0.0) item.size_min[i] = item.size_max[i] = 0.0;
          else if (item.size_min[i] == 0.0) return bad(item.name + ".size needs all dimensions of a " + kind_name);
          if (item.size_min[i] > item.size_max[i]) return bad(item.name + ".size.min exceeds size.max");
        }
      }
      item.mass = info->default_mass;
      if (o.contains("mass")) {
        if (!o["mass"].is_number() || !(o["mass"].get<double>() >= 0.001) || o["mass"].get<double>() > 20.0)
          return bad(item.name + ".mass must be a number in [0.001, 20] kg");
        item.mass = o["mass"].get<double>();
      }
      if (o.contains("friction")) {
        if (!o["friction"].is_number() || !(o["friction"].get<double>() > 0.0) || o["friction"].get<double>() > 3.0)
          return bad(item.name + ".friction must be a number in (0, 3]");
        item.friction = o["friction"].get<double>();
      }
      if (item.kind == Kind::cabinet) {
        item.drawers = {"top drawer", "bottom drawer"};
        if (o.contains("drawers")) {
          const auto& d = o["drawers"];
          if (!d.is_array() || d.size() != 2 || !d[0].is_string() || !d[1].is_string())
            return bad(item.name + ".drawers must name two drawers, top first");
          item.drawers = {d[0].get<std::string>(), d[1].get<std::string>()};
        }
      }
      if (item.kind == Kind::lamp && o.contains("on")) {
        if (!o["on"].is_boolean()) return bad(item.name + ".on must be true or false");
        item.initially_on = o["on"].get<bool>();
      }
      std::vector<std::string> new_names{item.name};
      for (const auto& d : item.drawers) new_names.push_back(d);
      if (item.kind == Kind::lamp) new_names.push_back(item.name + " switch");
      for (const auto& n : new_names)
        if (!names.insert(n).second) return bad("duplicate name '" + n + "'");
      spec.items.push_back(std::move(item));
    }
  }
  if (spec.items.empty()) return bad("a task needs at least one object or fixture");

  if (doc.contains("regions")) {
    const auto& regions = doc["regions"];
    if (!regions.is_object()) return bad("'regions' must be an object of name -> region");
    for (auto it = regions.begin(); it != regions.end(); ++it) {
      Region r;
      r.name = it.key();
      const auto& v = it.value();
      if (!v.is_object()) return bad("region '" + r.name + "' must be an object");
      r.target = v.value("target", std::string("table"));
      if (!names.count(r.target)) return bad("region '" + r.name + "' targets unknown '" + r.target + "'");
      if (!v.contains("ranges") || !v["ranges"].is_array() || v["ranges"].empty())
        return bad("region '" + r.name + "' needs 'ranges': [[x_min, y_min, x_max, y_max], ...]");
      for (const auto& range : v["ranges"]) {
        if (!range.is_array() || range.size() != 4) return bad("region '" + r.name + "' ranges hold 4 numbers");
        std::array<double, 4> a{};
        for (int i = 0; i < 4; ++i) {
          if (!range[i].is_number()) return bad("region '" + r.name + "' ranges hold numbers");
          a[i] = range[i].get<double>();
          // Offsets from the target in metres: the whole scene is well within 2 m.
          if (!std::isfinite(a[i]) || std::abs(a[i]) > kMaxRegionOffset)
            return bad("region '" + r.name + "' range values must lie in [-2, 2] metres");
        }
        if (a[0] > a[2] || a[1] > a[3]) return bad("region '" + r.name + "' range has min > max");
        r.ranges.push_back(a);
      }
      if (v.contains("yaw")) {
        const auto& y = v["yaw"];
        if (!y.is_array() || y.size() != 2 || !y[0].is_number() || !y[1].is_number() || y[0] > y[1] ||
            std::abs(y[0].get<double>()) > 2 * kPi || std::abs(y[1].get<double>()) > 2 * kPi)
          return bad("region '" + r.name + "' yaw is [min, max] in radians, within [-2 pi, 2 pi]");
        r.yaw_min = y[0].get<double>();
        r.yaw_max = y[1].get<double>();
      }
      if (names.count(r.name)) return bad("region name '" + r.name + "' clashes with an item");
      spec.regions.push_back(std::move(r));
    }
  }
  auto region_or_item = [&](const std::string& n) {
    return names.count(n) || std::any_of(spec.regions.begin(), spec.regions.end(),
                                         [&](const Region& r) { return r.name == n; });
  };

  if (!doc.contains("init") || !doc["init"].is_array()) return bad("missing 'init' (placements)");
  std::set<std::string> placed;
  for (const auto& p : doc["init"]) {
    if (!p.is_array() || p.size() != 3 || !p[0].is_string() || !p[1].is_string() || !p[2].is_string())
      return bad("init entries are [\"On\"|\"In\", item, region-or-item]");
    Placement pl{p[0].get<std::string>(), p[1].get<std::string>(), p[2].get<std::string>()};
    if (pl.relation != "On" && pl.relation != "In") return bad("init relation must be On or In");
    const auto* item = [&]() -> const ItemSpec* {
      for (const auto& i : spec.items)
        if (i.name == pl.item) return &i;
      return nullptr;
    }();
    if (!item) return bad("init places unknown item '" + pl.item + "'");
    if (!region_or_item(pl.target) || pl.target == "table")
      return bad("init target '" + pl.target + "' is not a region or item");
    if (!placed.insert(pl.item).second) return bad("'" + pl.item + "' is placed twice");
    // Targets must be placed before the items on them.
    const bool target_is_item = std::any_of(spec.items.begin(), spec.items.end(),
                                            [&](const ItemSpec& i) { return i.name == pl.target; });
    if (target_is_item && !placed.count(pl.target)) return bad("place '" + pl.target + "' before '" + pl.item + "'");
    spec.placements.push_back(std::move(pl));
  }
  for (const auto& i : spec.items)
    if (!placed.count(i.name)) return bad("'" + i.name + "' has no init placement");

  if (doc.contains("init_joints")) {
    const auto& j = doc["init_joints"];
    if (!j.is_object()) return bad("'init_joints' must be an object of part name -> value");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!names.count(it.key())) return bad("init_joints names unknown part '" + it.key() + "'");
      if (!it.value().is_number()) return bad("init_joints values must be numbers");
      const double value = it.value().get<double>();
      auto range = joint_range(spec.items, it.key());
      if (!range)
        return bad("init_joints: '" + it.key() + "' is not a drawer, button or lamp switch");
      if (!(value >= range->first && value <= range->second))
        return bad("init_joints: '" + it.key() + "' must lie in [" + number(range->first) + ", " +
                   number(range->second) + "], got " + number(value));
      spec.joints.emplace_back(it.key(), value);
    }
  }
  if (!doc.contains("goal")) return bad("missing 'goal'");
  auto goal = parse_goal(doc["goal"], 0);
  if (!goal) return goal.error();
  std::vector<const GoalNode*> leaves;
  collect_leaves(*goal, leaves);
  for (const auto* leaf : leaves)
    for (const auto& a : leaf->args)
      if (!region_or_item(a)) return bad("goal " + leaf->predicate + " names unknown '" + a + "'");
  spec.goal = std::move(*goal);
  return spec;
}

}  // namespace

std::string_view to_string(Kind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k.name;
  return "unknown";
}

bool is_fixture(Kind kind) { return kind == Kind::cabinet || kind == Kind::button || kind == Kind::lamp; }

Result<TaskSpec> parse_task_spec(std::string_view json_text) {
  json doc = json::parse(json_text.begin(), json_text.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return bad("malformed JSON");
  try {
    return parse_impl(doc);
  } catch (const std::exception& e) {  // nlohmann type errors on unexpected shapes
    return bad(e.what());
  }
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
