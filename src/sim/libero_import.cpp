// BDDL problems -> vireskill task documents (include/vireskill/sim/libero.hpp).
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "sim/libero_registry.hpp"
#include "sim/task_files.hpp"
#include "vireskill/sim/libero.hpp"

namespace vireskill::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using detail::LiberoCategory;
using detail::LiberoRegistry;

struct ImportError {
  Error error;
};

[[noreturn]] void fail_at(const BddlProblem& p, const BddlLocation& at, const std::string& what) {
  throw ImportError{Error{ErrorCode::parse_error,
                          p.source + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": " + what}};
}

std::string words(std::string s) {
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

/// The instance number LIBERO's names end with ("akita_black_bowl_2" -> "2"), or "".
std::string instance_number(const std::string& name) {
  const auto us = name.rfind('_');
  if (us == std::string::npos || us + 1 == name.size()) return "";
  const std::string tail = name.substr(us + 1);
  return std::all_of(tail.begin(), tail.end(), [](char c) { return c >= '0' && c <= '9'; }) ? tail : "";
}

struct Converter {
  const BddlProblem& problem;
  const LiberoRegistry& registry;
  const detail::LiberoProblemClass* problem_class = nullptr;
  std::map<std::string, std::string> display;                     // BDDL thing -> shown name ("table" for surfaces)
  std::map<std::string, const LiberoCategory*> category_of;       // BDDL thing -> category
  std::map<std::string, std::shared_ptr<const detail::AssetModel>> model_of;
  std::map<std::string, std::map<std::string, std::string>> parts_of;  // thing -> joint -> part name
  std::set<std::string> used_regions;

  bool is_surface(const std::string& thing) const {
    return std::find(problem_class->surfaces.begin(), problem_class->surfaces.end(), thing) != problem_class->surfaces.end();
  }

  void resolve_things() {
    problem_class = registry.problem(problem.problem_class);
    if (!problem_class) fail_at(problem, {1, 1}, "unknown LIBERO problem class '" + problem.problem_class + "'");
    std::map<std::string, int> per_category;
    for (const auto* list : {&problem.fixtures, &problem.objects})
      for (const auto& t : *list) ++per_category[t.category];
    std::set<std::string> shown;
    for (const auto* list : {&problem.fixtures, &problem.objects})
      for (const auto& t : *list) {
        if (list == &problem.fixtures && is_surface(t.name)) {
          display[t.name] = "table";
          continue;
        }
        const LiberoCategory* c = registry.category(t.category);
        if (!c) fail_at(problem, t.at, "unknown object category '" + t.category + "' for '" + t.name + "'");
        auto model = registry.model(*c);
        if (!model) throw ImportError{model.error()};
        category_of[t.name] = c;
        model_of[t.name] = *model;
        std::string name = c->display_name;
        if (per_category[t.category] > 1) {
          const std::string n = instance_number(t.name);
          name += " " + (n.empty() ? words(t.name) : n);
        }
        if (!shown.insert(name).second) name = words(t.name);
        display[t.name] = name;
        shown.insert(name);
      }
    // Part names: the category's ("top drawer"), owned by the item's name where two would clash.
    std::map<std::string, int> part_count;
    for (const auto& [thing, c] : category_of)
      for (const auto& [joint, part] : c->parts) ++part_count[part];
    for (const auto& [thing, c] : category_of)
      for (const auto& [joint, part] : c->parts)
        parts_of[thing][joint] = part_count[part] > 1 || shown.count(part) ? display[thing] + " " + part : part;
  }

  /// Surface ranges are relative to LIBERO's workspace offset (the study's is x -0.2).
  std::array<double, 4> on_surface(const std::array<double, 4>& r) const {
    const auto& o = problem_class->region_offset;
    return {r[0] + o[0], r[1] + o[1], r[2] + o[0], r[3] + o[1]};
  }

  json regions_json() {
    json out = json::object();
    for (const auto& r : problem.regions) {
      const bool dangling = std::find(problem.dangling_regions.begin(), problem.dangling_regions.end(), r.key()) !=
                            problem.dangling_regions.end();
      if (dangling) continue;
      json j = json::object();
      if (is_surface(r.target)) {
        if (r.ranges.empty()) fail_at(problem, r.at, "region '" + r.name + "' on '" + r.target + "' has no ranges");
        // LIBERO's table sampler keeps a movable object's horizontal radius
        // inside each side of the range; a range narrower than that becomes
        // centre +- (radius - half width), as numpy samples the swapped bounds.
        double shrink = 0.0;
        if (problem_class->shrink_ranges)
          for (const auto& p : problem.init)
            if (p.args.size() == 2 && p.args[1] == r.key() && model_of.count(p.args[0]) &&
                std::find_if(problem.objects.begin(), problem.objects.end(),
                             [&](const BddlThing& t) { return t.name == p.args[0]; }) != problem.objects.end())
              if (auto site = model_of.at(p.args[0])->find_site("horizontal_radius_site")) shrink = site->pose.translation().x();
        json ranges = json::array();
        for (const auto& range : r.ranges) {
          auto m = on_surface(range);
          m[0] += shrink, m[2] -= shrink, m[1] += shrink, m[3] -= shrink;
          if (m[0] > m[2]) std::swap(m[0], m[2]);
          if (m[1] > m[3]) std::swap(m[1], m[3]);
          ranges.push_back({m[0], m[1], m[2], m[3]});
        }
        j["ranges"] = ranges;
        if (r.yaw_rotation.first != 0.0 || r.yaw_rotation.second != 0.0) j["yaw"] = {r.yaw_rotation.first, r.yaw_rotation.second};
      } else {
        j["target"] = display.at(r.target);
        if (!r.ranges.empty()) {
          json ranges = json::array();
          for (const auto& range : r.ranges) ranges.push_back({range[0], range[1], range[2], range[3]});
          j["ranges"] = ranges;
        } else {
          if (!model_of.at(r.target)->find_site(r.name)) {
            if (used_regions.count(r.key()))
              fail_at(problem, r.at, "region '" + r.name + "': '" + category_of.at(r.target)->name + "' has no site '" + r.name + "'");
            continue;
          }
          j["site"] = r.name;
        }
        if (r.yaw_rotation.first != 0.0 || r.yaw_rotation.second != 0.0) j["yaw"] = {r.yaw_rotation.first, r.yaw_rotation.second};
      }
      out[r.key()] = j;
    }
    return out;
  }

  /// A predicate argument: a thing's shown name or a region's key.
  std::string argument(const BddlPredicate& p, const std::string& arg) {
    if (auto it = display.find(arg); it != display.end()) return it->second;
    if (problem.region(arg)) {
      used_regions.insert(arg);
      return arg;
    }
    fail_at(problem, p.at, "'" + arg + "' is neither an object, a fixture nor a region");
  }

  static std::string predicate_name(const std::string& lower) {
    static const std::map<std::string, std::string> names = {{"on", "On"},         {"in", "In"},           {"open", "Open"},
                                                             {"close", "Close"},   {"turnon", "TurnOn"},   {"turnoff", "TurnOff"},
                                                             {"up", "Up"}};
    auto it = names.find(lower);
    return it == names.end() ? "" : it->second;
  }

  json goal_json(const BddlCondition& c) {
    switch (c.kind) {
      case BddlCondition::Kind::predicate: {
        const std::string name = predicate_name(c.predicate.name);
        if (name.empty()) fail_at(problem, c.predicate.at, "the goal predicate '" + c.predicate.name + "' is not checked by vireskill");
        json leaf = json::array({name});
        for (const auto& a : c.predicate.args) leaf.push_back(argument(c.predicate, a));
        return leaf;
      }
      case BddlCondition::Kind::all:
      case BddlCondition::Kind::any: {
        json node = json::array({c.kind == BddlCondition::Kind::all ? "And" : "Or"});
        for (const auto& child : c.children) node.push_back(goal_json(child));
        if (node.size() == 1) fail_at(problem, c.at, "an empty goal");
        return node;
      }
      case BddlCondition::Kind::negation: return json::array({"Not", goal_json(c.children.at(0))});
    }
    return json::array();
  }

  /// The part whose joint moves a region's site (a drawer's inside), for init (Open ...).
  std::pair<std::string, const detail::AssetJoint*> part_of_region(const BddlPredicate& p, const std::string& key) {
    const BddlRegion* r = problem.region(key);
    if (!r || !model_of.count(r->target)) fail_at(problem, p.at, "'" + key + "' is not a region of an articulated object");
    auto site = model_of.at(r->target)->find_site(r->name);
    if (site)
      for (auto b = site->path.rbegin(); b != site->path.rend(); ++b)
        for (const auto& j : (*b)->joints)
          if (auto part = parts_of[r->target].find(j.name); part != parts_of[r->target].end()) return {part->second, &j};
    fail_at(problem, p.at, "'" + key + "' has no joint vireskill can set");
  }

  json document(const std::string& group, const std::string& stem) {
    resolve_things();
    json doc = json::object();
    doc["id"] = group + "/" + stem;
    doc["suite"] = "libero";
    doc["group"] = group;
    doc["language"] = problem.language;
    doc["semantics"] = "libero";
    doc["robot"] = "panda";  // LIBERO's robot, mounted where LIBERO mounts it
    doc["libero_source"] = group + "/" + stem + ".bddl";
    doc["table"] = {{"half_extents", {problem_class->table_half[0], problem_class->table_half[1]}},
                    {"zone_z", problem_class->zone_z},
                    {"rgba", {problem_class->surface_rgba[0], problem_class->surface_rgba[1], problem_class->surface_rgba[2]}}};
    // LIBERO's agentview (the paper's camera) becomes the front camera.
    if (const auto& a = problem_class->agentview)
      doc["camera"] = {{"position", {(*a)[0], (*a)[1], (*a)[2]}}, {"quaternion", {(*a)[3], (*a)[4], (*a)[5], (*a)[6]}},
                       {"fovy_degrees", 45.0}};

    // Goal and init first: they decide which regions must exist.
    json goal = goal_json(problem.goal);
    if (goal.is_array() && !goal.empty() && goal[0] != "And" && goal[0] != "Or" && goal[0] != "Not")
      goal = json::array({"And", goal});

    json init = json::array();
    json joints = json::object();
    std::vector<std::pair<std::string, std::string>> placements;  // thing, target (shown / key)
    std::vector<std::string> relations;
    for (const auto& p : problem.init) {
      const std::string name = predicate_name(p.name);
      if ((name == "On" || name == "In") && p.args.size() == 2) {
        if (!display.count(p.args[0]) || display[p.args[0]] == "table")
          fail_at(problem, p.at, "init places '" + p.args[0] + "', which is not an object or fixture");
        placements.emplace_back(display[p.args[0]], argument(p, p.args[1]));
        relations.push_back(name);
      } else if ((name == "Open" || name == "Close") && p.args.size() == 1 && category_of.count(p.args[0])) {
        // An object: every joint of it (a microwave's door).
        const auto& art = category_of.at(p.args[0])->articulation;
        const auto range = name == "Open" ? (art ? art->open : std::nullopt) : (art ? art->close : std::nullopt);
        if (!range || parts_of[p.args[0]].empty()) fail_at(problem, p.at, "'" + p.args[0] + "' cannot be opened or closed");
        for (const auto& [joint, part] : parts_of[p.args[0]]) joints[part] = 0.5 * (range->first + range->second);
      } else if ((name == "Open" || name == "Close") && p.args.size() == 1) {
        auto [part, joint] = part_of_region(p, p.args[0]);
        const auto* r = problem.region(p.args[0]);
        const auto& art = category_of.at(r->target)->articulation;
        const auto range = name == "Open" ? (art ? art->open : std::nullopt) : (art ? art->close : std::nullopt);
        if (!range) fail_at(problem, p.at, "'" + category_of.at(r->target)->name + "' has no " + name + " range");
        joints[part] = 0.5 * (range->first + range->second);
        used_regions.insert(p.args[0]);
      } else if ((name == "TurnOn" || name == "TurnOff") && p.args.size() == 1 && category_of.count(p.args[0])) {
        const auto& art = category_of.at(p.args[0])->articulation;
        const auto range = name == "TurnOn" ? (art ? art->turn_on : std::nullopt) : (art ? art->turn_off : std::nullopt);
        if (!range || parts_of[p.args[0]].empty()) fail_at(problem, p.at, "'" + p.args[0] + "' cannot be turned on or off");
        joints[parts_of[p.args[0]].begin()->second] = 0.5 * (range->first + range->second);
      } else {
        fail_at(problem, p.at, "the init predicate '" + p.name + "' is not supported");
      }
    }
    // Targets before what stands on them (LIBERO lists them in any order).
    auto target_item = [&](const std::string& target) -> std::string {
      if (const BddlRegion* r = problem.region(target)) return is_surface(r->target) ? "" : display.at(r->target);
      return target == "table" ? "" : target;
    };
    std::vector<bool> done(placements.size(), false);
    std::set<std::string> placed;
    for (std::size_t round = 0; round < placements.size(); ++round)
      for (std::size_t k = 0; k < placements.size(); ++k) {
        if (done[k]) continue;
        const std::string t = target_item(placements[k].second);
        if (!t.empty() && !placed.count(t)) continue;
        init.push_back({relations[k], placements[k].first, placements[k].second});
        placed.insert(placements[k].first);
        done[k] = true;
      }
    for (std::size_t k = 0; k < placements.size(); ++k)
      if (!done[k]) fail_at(problem, problem.init.front().at, "the init placements of '" + placements[k].first + "' form a cycle");

    json fixtures = json::array(), objects = json::array();
    for (const auto* list : {&problem.fixtures, &problem.objects})
      for (const auto& t : *list) {
        if (display[t.name] == "table") continue;
        json item = {{"name", display[t.name]}, {"kind", "asset"}, {"asset", t.category}, {"libero_name", t.name}};
        json parts = json::object();
        for (const auto& [joint, part] : parts_of[t.name])
          if (part != category_of.at(t.name)->parts.at(joint)) parts[joint] = part;
        if (!parts.empty()) item["parts"] = parts;
        (list == &problem.fixtures ? fixtures : objects).push_back(item);
        if (!placed.count(display[t.name])) fail_at(problem, t.at, "'" + t.name + "' has no init placement");
      }
    doc["regions"] = regions_json();
    doc["fixtures"] = fixtures;
    doc["objects"] = objects;
    doc["init"] = init;
    if (!joints.empty()) doc["init_joints"] = joints;
    doc["goal"] = goal;
    return doc;
  }
};

}  // namespace

Result<TaskDefinition> import_bddl(const BddlProblem& problem, const std::string& group, const std::string& stem) {
  auto registry = LiberoRegistry::shared();
  if (!registry) return registry.error();
  try {
    Converter c{problem, **registry};
    const json doc = c.document(group, stem);
    // Invalid UTF-8 in the file's words becomes U+FFFD rather than an exception.
    auto def = parse_task(doc.dump(2, ' ', false, json::error_handler_t::replace), problem.source);
    if (!def) return make_error(def.error().code, problem.source + ": the imported task is invalid: " + def.error().message);
    return def;
  } catch (const ImportError& e) {
    return e.error;
  }
}

Result<TaskDefinition> import_bddl_file(const std::filesystem::path& file) {
  auto problem = read_bddl_file(file);
  if (!problem) return problem.error();
  const fs::path absolute = fs::absolute(file);
  return import_bddl(*problem, absolute.parent_path().filename().string(), file.stem().string());
}

Result<std::vector<TaskDefinition>> load_libero_directory(const std::string& directory) {
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) return make_error(ErrorCode::io_error, "libero: '" + directory + "' is not a directory");
  auto files = detail::files_below(directory, ".bddl", "libero");
  if (!files) return files.error();
  if (files->empty()) return make_error(ErrorCode::io_error, "libero: no .bddl file below '" + directory + "'");
  std::vector<TaskDefinition> out;
  for (const auto& f : *files) {
    auto def = import_bddl_file(f);
    if (!def) return def.error();
    out.push_back(std::move(*def));
  }
  return detail::sorted_by_id(std::move(out), directory);
}

Result<std::vector<TaskDefinition>> load_task_sources(const std::string& tasks_directory, const std::string& libero_directory) {
  if (libero_directory.empty()) return tasks_directory.empty() ? load_builtin_suite() : load_task_directory(tasks_directory);
  auto libero = load_libero_directory(libero_directory);
  if (!libero || tasks_directory.empty()) return libero;
  auto own = load_task_directory(tasks_directory);
  if (!own) return own.error();
  std::vector<TaskDefinition> out = std::move(*own);
  for (auto& d : *libero) out.push_back(std::move(d));
  return detail::sorted_by_id(std::move(out), tasks_directory + " and " + libero_directory);
}

Result<std::string> libero_assets_directory() { return detail::libero_assets_directory(); }

Result<std::vector<LiberoAssetProblem>> check_libero_assets() {
  auto registry = LiberoRegistry::shared();
  if (!registry) return registry.error();
  std::vector<LiberoAssetProblem> problems;
  for (const auto& name : (*registry)->category_names())
    if (auto model = (*registry)->model(*(*registry)->category(name)); !model) problems.push_back({name, model.error()});
  return problems;
}

Result<std::vector<std::string>> libero_categories() {
  auto registry = LiberoRegistry::shared();
  if (!registry) return registry.error();
  return (*registry)->category_names();
}

}  // namespace vireskill::sim
