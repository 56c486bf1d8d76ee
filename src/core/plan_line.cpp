#include "vireskill/core/plan_line.hpp"

#include <cctype>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <initializer_list>

#include "vireskill/core/encoding.hpp"

namespace vireskill {
namespace {

std::string lower_trim(std::string_view s) {
  std::string out = ascii_lower(s);
  // composer("...") wrapper, quotes, trailing punctuation
  if (out.rfind("composer(", 0) == 0 && !out.empty() && out.back() == ')') out = out.substr(9, out.size() - 10);
  auto strip = [](char c) { return std::isspace(static_cast<unsigned char>(c)) || c == '"' || c == '\'' || c == '.' || c == ','; };
  while (!out.empty() && strip(out.back())) out.pop_back();
  std::size_t b = 0;
  while (b < out.size() && strip(out[b])) ++b;
  return out.substr(b);
}

bool starts(const std::string& s, std::string_view p) { return s.rfind(p, 0) == 0; }

// The text before the first of the markers.
std::string cut(const std::string& s, std::initializer_list<std::string_view> markers) {
  std::size_t at = s.size();
  for (auto m : markers) at = std::min(at, s.find(m));
  return s.substr(0, at);
}

std::string without_articles(std::string s) {
  for (std::string_view a : {"the ", "a ", "an "})
    if (starts(s, a)) s = s.substr(a.size());
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// "5cm on top of the tray" -> offset 5, rest "on top of the tray"
std::string take_offset(std::string s, double& offset) {
  std::size_t i = 0;
  while (i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.')) ++i;
  if (i > 0 && s.compare(i, 2, "cm") == 0) {
    offset = std::strtod(s.substr(0, i).c_str(), nullptr);
    s = s.substr(i + 2);
    while (!s.empty() && s.front() == ' ') s.erase(s.begin());
  }
  return s;
}

void parse_target(std::string rest, PlanLine& p) {
  rest = take_offset(std::move(rest), p.offset_cm);
  struct Phrase {
    std::string_view text;
    PlanLine::Relation rel;
  };
  static constexpr Phrase phrases[] = {
      {"on top of ", PlanLine::Relation::on}, {"the top of ", PlanLine::Relation::on}, {"above ", PlanLine::Relation::on},   {"onto ", PlanLine::Relation::on},
      {"on ", PlanLine::Relation::on},        {"into ", PlanLine::Relation::in},    {"inside ", PlanLine::Relation::in},
      {"in ", PlanLine::Relation::in},        {"the center of ", PlanLine::Relation::on},
      {"next to ", PlanLine::Relation::near}, {"the left of ", PlanLine::Relation::near},
      {"the right of ", PlanLine::Relation::near}, {"the front of ", PlanLine::Relation::near},
      {"the back of ", PlanLine::Relation::near},  {"behind ", PlanLine::Relation::near},
      {"near ", PlanLine::Relation::near},     {"from ", PlanLine::Relation::near},
  };
  for (const auto& ph : phrases) {
    if (!starts(rest, ph.text)) continue;
    p.relation = ph.rel;
    p.target = without_articles(rest.substr(ph.text.size()));
    return;
  }
  p.relation = PlanLine::Relation::near;
  p.target = without_articles(rest);
}

}  // namespace

PlanLine parse_plan_line(std::string_view raw) {
  const std::string s = lower_trim(raw);
  PlanLine p;
  if (s == "open gripper" || s == "open the gripper" || starts(s, "release")) {
    p.kind = PlanLine::Kind::release;
  } else if (s == "close gripper" || s == "close the gripper") {
    p.kind = PlanLine::Kind::close;
  } else if (starts(s, "back to default pose") || starts(s, "reset to default pose") || s == "back to default") {
    p.kind = PlanLine::Kind::reset;
  } else if (starts(s, "grasp ") || starts(s, "pick up ") || starts(s, "grab ")) {
    p.kind = PlanLine::Kind::grasp;
    p.object = without_articles(cut(s.substr(s.find(' ', starts(s, "pick up ") ? 5 : 0) + 1), {" at "}));
  } else if (starts(s, "move up by ") || starts(s, "move back by ") || starts(s, "lift ")) {
    p.kind = PlanLine::Kind::move;
    if (starts(s, "move up by ")) take_offset(s.substr(11), p.offset_cm);
    if (starts(s, "move back by ")) take_offset(s.substr(13), p.offset_cm);
  } else if (starts(s, "move the ") && (s.find(" into ") != std::string::npos || s.find(" onto ") != std::string::npos ||
                                        s.find(" to ") != std::string::npos)) {
    // "move the cup onto the tray, 3cm above its top, 2cm to the left of its center at 60% speed"
    p.kind = PlanLine::Kind::move;
    std::size_t at = std::string::npos;
    for (std::string_view w : {" into ", " onto ", " to "})
      at = std::min(at, s.find(w));
    p.object = without_articles(s.substr(9, at - 9));
    std::string rest = s.substr(at + 1);
    if (starts(rest, "to ")) rest = rest.substr(3);
    const auto comma = rest.find(',');
    std::string detail = comma == std::string::npos ? "" : rest.substr(comma + 1);
    parse_target(cut(rest, {",", " at "}), p);
    while (!detail.empty() && detail.front() == ' ') detail.erase(detail.begin());
    take_offset(detail, p.offset_cm);
  } else if (starts(s, "move to ") || starts(s, "move into ") || starts(s, "move onto ") || starts(s, "move above ")) {
    p.kind = PlanLine::Kind::move;
    parse_target(s.substr(starts(s, "move to ") ? 8 : 5), p);  // "move into the bin" keeps "into "
  } else if (starts(s, "push ")) {
    p.kind = PlanLine::Kind::push;
    p.object = without_articles(cut(s.substr(5), {" until ", " to ", " forward", " towards "}));
  } else if (starts(s, "pull ")) {
    p.kind = PlanLine::Kind::pull;
    const std::string rest = s.substr(5);
    p.object = without_articles(cut(rest, {" out by ", " by ", " out"}));
    if (const auto by = rest.find(" by "); by != std::string::npos) take_offset(rest.substr(by + 4), p.offset_cm);
  } else if (starts(s, "press ")) {
    p.kind = PlanLine::Kind::press;
    p.object = without_articles(cut(s.substr(6), {" to ", " down", " at "}));
  } else if (starts(s, "turn off ") || starts(s, "turn on ")) {
    p.kind = PlanLine::Kind::press;
    p.object = without_articles(s.substr(s.find(' ', 5) + 1));
  } else if (starts(s, "turn ")) {
    // "turn the stove knob counterclockwise by 90 degrees": a part worked by
    // the wrist; no reflector check reads it (the goal check does).
    p.object = without_articles(cut(s.substr(5), {" counterclockwise", " clockwise", " by "}));
  }
  return p;
}

std::optional<std::string> resolve_object(std::string_view phrase, const SceneState& state) {
  std::vector<std::string> names;
  for (const auto& o : state.objects) names.push_back(o.name);
  const std::string s = lower_trim(phrase);
  // "<head> <relation> the <anchor>": the object named <head>... nearest the relation.
  struct Rel {
    std::string_view words;
    int axis;      // 0 x, 1 y, -1 distance, -2 on top (near in xy, higher), -3 in (3-D distance)
    double sign;   // score = sign * (o - a)[axis]; smaller wins
  };
  static constexpr Rel rels[] = {{" to the left of the ", 1, 1.0}, {" to the right of the ", 1, -1.0},
                                 {" in front of the ", 0, -1.0},   {" behind the ", 0, 1.0},
                                 {" next to the ", -1, 1.0},       {" on top of the ", -2, 1.0},
                                 {" in the ", -3, 1.0}};
  // Of the objects named <head>..., the one with the smallest score.
  auto best_of = [&](const std::string& head, auto score) -> std::optional<std::string> {
    const SceneState::Object* best = nullptr;
    double best_score = 0;
    for (const auto& o : state.objects) {
      const std::string ln = ascii_lower(o.name);
      if (ln != head && !starts(ln, head + " ")) continue;
      const double sc = score(o);
      if (!best || sc < best_score) best = &o, best_score = sc;
    }
    if (best) return best->name;
    return std::nullopt;
  };
  if (const auto at = s.find(" between the "); at != std::string::npos) {
    const auto and_at = s.find(" and the ", at);
    const auto a = and_at == std::string::npos ? std::nullopt : resolve_object(s.substr(at + 13, and_at - at - 13), names);
    const auto b = and_at == std::string::npos ? std::nullopt : resolve_object(s.substr(and_at + 9), names);
    if (a && b && state.find(*a) && state.find(*b)) {
      const Eigen::Vector3d mid = 0.5 * (state.find(*a)->aabb.center() + state.find(*b)->aabb.center());
      if (auto r = best_of(without_articles(s.substr(0, at)),
                           [&](const SceneState::Object& o) { return (o.aabb.center() - mid).head<2>().norm(); }))
        return r;
    }
  }
  for (std::string_view centre : {" at the table centre"})
    if (s.size() > centre.size() && s.substr(s.size() - centre.size()) == centre)
      if (auto r = best_of(without_articles(s.substr(0, s.size() - centre.size())),
                           [](const SceneState::Object& o) { return o.aabb.center().head<2>().norm(); }))
        return r;
  for (std::string_view side : {" on the left side", " on the right side"})
    if (s.size() > side.size() && s.substr(s.size() - side.size()) == side) {
      const double sign = side == " on the left side" ? 1.0 : -1.0;
      if (auto r = best_of(without_articles(s.substr(0, s.size() - side.size())),
                           [&](const SceneState::Object& o) { return sign * o.aabb.center().y(); }))
        return r;
    }
  for (const auto& r : rels) {
    const auto at = s.find(r.words);
    if (at == std::string::npos) continue;
    std::string head = without_articles(s.substr(0, at));
    // "right end of the lamp switch" style prefixes are not references.
    const auto anchor_name = resolve_object(s.substr(at + r.words.size()), names);
    const SceneState::Object* anchor = anchor_name ? state.find(*anchor_name) : nullptr;
    if (!anchor) break;
    auto found = best_of(head, [&](const SceneState::Object& o) {
      const Eigen::Vector3d d = o.aabb.center() - anchor->aabb.center();
      return r.axis == -1 ? d.head<2>().norm() : r.axis == -2 ? d.head<2>().norm() - d.z() : r.axis == -3 ? d.norm()
                                                                                               : r.sign * d[r.axis];
    });
    if (found) return found;
    break;
  }
  return resolve_object(phrase, names);
}

std::optional<std::string> resolve_object(std::string_view phrase, const std::vector<std::string>& names) {
  const std::string s = " " + lower_trim(phrase) + " ";
  std::optional<std::string> best;
  std::size_t best_at = std::string::npos;
  for (const auto& n : names) {
    const std::string ln = ascii_lower(n);
    const auto at = s.find(" " + ln + " ");
    if (at == std::string::npos) continue;
    // Prefer the earliest mention (the head of the phrase), then the longest name.
    if (!best || at < best_at || (at == best_at && n.size() > best->size())) {
      best = n;
      best_at = at;
    }
  }
  return best;
}

}  // namespace vireskill
