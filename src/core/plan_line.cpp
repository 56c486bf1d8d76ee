#include "vireskill/core/plan_line.hpp"

#include <cctype>
#include <cstdlib>

namespace vireskill {
namespace {

std::string lower_trim(std::string_view s) {
  std::string out;
  for (unsigned char c : s) out.push_back(static_cast<char>(std::tolower(c)));
  // composer("...") wrapper, quotes, trailing punctuation
  if (out.rfind("composer(", 0) == 0 && !out.empty() && out.back() == ')') out = out.substr(9, out.size() - 10);
  auto strip = [](char c) { return std::isspace(static_cast<unsigned char>(c)) || c == '"' || c == '\'' || c == '.' || c == ','; };
  while (!out.empty() && strip(out.back())) out.pop_back();
  std::size_t b = 0;
  while (b < out.size() && strip(out[b])) ++b;
  return out.substr(b);
}

bool starts(const std::string& s, std::string_view p) { return s.rfind(p, 0) == 0; }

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
      {"near ", PlanLine::Relation::near},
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
    p.object = without_articles(s.substr(s.find(' ', starts(s, "pick up ") ? 5 : 0) + 1));
  } else if (starts(s, "move to ") || starts(s, "move into ") || starts(s, "move onto ") || starts(s, "move above ")) {
    p.kind = PlanLine::Kind::move;
    parse_target(s.substr(starts(s, "move to ") ? 8 : 5), p);  // "move into the bin" keeps "into "
  } else if (starts(s, "push ")) {
    p.kind = PlanLine::Kind::push;
    p.object = without_articles(s.substr(5));
  } else if (starts(s, "pull ")) {
    p.kind = PlanLine::Kind::pull;
    p.object = without_articles(s.substr(5));
  } else if (starts(s, "press ")) {
    p.kind = PlanLine::Kind::press;
    p.object = without_articles(s.substr(6));
  } else if (starts(s, "turn off ") || starts(s, "turn on ")) {
    p.kind = PlanLine::Kind::press;
    p.object = without_articles(s.substr(s.find(' ', 5) + 1));
  }
  return p;
}

std::optional<std::string> resolve_object(std::string_view phrase, const std::vector<std::string>& names) {
  const std::string s = " " + lower_trim(phrase) + " ";
  std::optional<std::string> best;
  std::size_t best_at = std::string::npos;
  for (const auto& n : names) {
    std::string ln;
    for (unsigned char c : n) ln.push_back(static_cast<char>(std::tolower(c)));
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
