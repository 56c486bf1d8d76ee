#include "planning/prompt_templates.hpp"

#include <algorithm>

namespace vireskill::planning_detail {
namespace {

bool is_name_char(char c) { return (c >= 'a' && c <= 'z') || c == '_'; }

// Calls on_text(literal) and on_placeholder(name) over `text`.
template <class Text, class Placeholder>
void scan(std::string_view text, Text on_text, Placeholder on_placeholder) {
  std::size_t pos = 0, literal = 0;
  while ((pos = text.find("{{", pos)) != std::string_view::npos) {
    std::size_t end = pos + 2;
    while (end < text.size() && is_name_char(text[end])) ++end;
    if (end > pos + 2 && text.substr(end, 2) == "}}") {
      on_text(text.substr(literal, pos - literal));
      on_placeholder(text.substr(pos + 2, end - pos - 2));
      pos = literal = end + 2;
    } else {
      pos += 2;
    }
  }
  on_text(text.substr(literal));
}

std::string join(const std::vector<std::string_view>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "{{" : ", {{") + std::string(x) + "}}";
  return s.empty() ? "none" : s;
}

}  // namespace

const std::vector<TemplateSpec>& template_specs() {
  static const std::vector<TemplateSpec> specs = [] {
    const std::vector<std::string_view> lmp_required{"objects", "query"};
    std::vector<TemplateSpec> s;
    s.push_back({"planner", {"objects", "query"}, {"examples"}});
    for (std::string_view n : {"composer", "parse_query_obj", "get_affordance_map", "get_avoidance_map",
                               "get_rotation_map", "get_velocity_map", "get_gripper_map"})
      s.push_back({n, lmp_required, {}});
    s.push_back({"repair_execution",
                 {"objects", "task", "plan", "explanation"},
                 {"examples", "chunk", "step", "kind", "cause", "error", "properties"}});
    s.push_back({"repair_logic", {"objects", "task", "plan", "explanation"}, {"examples", "cause", "properties"}});
    s.push_back({"repair_code", {"error"}, {"kind", "query", "code"}});
    return s;
  }();
  return specs;
}

const TemplateSpec* find_spec(std::string_view name) {
  for (const auto& s : template_specs())
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> placeholders_of(std::string_view text) {
  std::vector<std::string> out;
  scan(text, [](std::string_view) {}, [&](std::string_view name) { out.emplace_back(name); });
  return out;
}

Result<void> check_template(const TemplateSpec& spec, std::string_view text, std::string_view source) {
  const std::string where = "prompt template '" + std::string(spec.name) + "' (" + std::string(source) + ")";
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos)
    return make_error(ErrorCode::invalid_argument, where + " is empty");
  const auto used = placeholders_of(text);
  auto known = [&](std::string_view n) {
    return std::find(spec.required.begin(), spec.required.end(), n) != spec.required.end() ||
           std::find(spec.optional.begin(), spec.optional.end(), n) != spec.optional.end();
  };
  for (const auto& n : used)
    if (!known(n))
      return make_error(ErrorCode::invalid_argument, where + " uses the unknown placeholder {{" + n +
                                                         "}}; it may use " + join(spec.required) +
                                                         (spec.optional.empty() ? "" : " and " + join(spec.optional)));
  for (const auto& r : spec.required)
    if (std::find(used.begin(), used.end(), r) == used.end())
      return make_error(ErrorCode::invalid_argument,
                        where + " lacks the placeholder {{" + std::string(r) + "}}; it needs " + join(spec.required));
  return ok();
}

std::string fill(std::string_view text, const std::map<std::string, std::string, std::less<>>& values) {
  std::string out;
  out.reserve(text.size() + 1024);
  scan(
      text, [&](std::string_view literal) { out += literal; },
      [&](std::string_view name) {
        if (auto it = values.find(name); it != values.end()) out += it->second;
      });
  return out;
}

}  // namespace vireskill::planning_detail
