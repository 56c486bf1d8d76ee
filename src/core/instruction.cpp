#include "vireskill/core/instruction.hpp"

#include <optional>

#include <algorithm>
#include <cctype>

namespace vireskill {
namespace {

using Goal = InstructionGoal;
std::string normalise(std::string_view text) { return normalise_instruction(text); }
std::string kind_of(const std::string& name) { return object_kind(name); }


bool starts(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

std::string strip_articles(std::string s) {
  for (bool again = true; again;) {
    again = false;
    for (std::string_view a : {"the ", "a ", "an "})
      if (starts(s, a)) {
        s.erase(0, a.size());
        again = true;
      }
  }
  return s;
}

bool contains_words(const std::string& haystack, const std::string& needle) {
  return (" " + haystack + " ").find(" " + needle + " ") != std::string::npos;
}

/// Splits "X <prep> Y" at the first of the prepositions; returns {X, prep, Y}.
struct Split {
  std::string before, prep, after;
};
std::optional<Split> split_at(const std::string& s, std::initializer_list<std::string_view> preps) {
  std::optional<Split> best;
  std::size_t best_at = std::string::npos;
  for (auto p : preps) {
    const std::string needle = " " + std::string(p) + " ";
    const auto at = (s + " ").find(needle);
    if (at == std::string::npos || at >= best_at) continue;
    best_at = at;
    const std::size_t after_at = std::min(s.size(), at + needle.size());
    best = Split{s.substr(0, at), std::string(p), s.substr(after_at)};
  }
  return best;
}

/// Spatial relations a reference may use, in the words of the instruction and
/// as the canonical phrase the parse_query_obj program understands.
struct RelationWords {
  std::string_view spoken;
  std::string_view canonical;
};
constexpr RelationWords kRelations[] = {
    {"to the left of ", "to the left of"}, {"on the left of ", "to the left of"}, {"left of ", "to the left of"},
    {"to the right of ", "to the right of"}, {"on the right of ", "to the right of"}, {"right of ", "to the right of"},
    {"in front of ", "in front of"}, {"behind ", "behind"}, {"at the back of ", "behind"},
    {"next to ", "next to"}, {"near ", "next to"}, {"beside ", "next to"}, {"closest to ", "next to"},
    {"on top of ", "on top of"}, {"on ", "on top of"}, {"in ", "in"}, {"inside ", "in"},
};

struct Resolver {
  const std::vector<std::string>& names;
  std::vector<std::string> lower;

  explicit Resolver(const std::vector<std::string>& n) : names(n) {
    for (const auto& s : n) lower.push_back(normalise(s));
  }

  /// Scene names a head phrase may mean: an exact name, the names it is a
  /// prefix of ("black bowl" -> "black bowl 1", "black bowl 2"), or the names
  /// of that kind ("bowl" -> "black bowl").
  [[nodiscard]] std::vector<std::string> candidates(const std::string& head) const {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < names.size(); ++i)
      if (lower[i] == head) return {names[i]};
    // A prefix of the same kind ("black bowl" -> "black bowl 1"); then a name of that kind
    // ("stove" -> "flat stove", not the part "stove knob"); then any longer name ("cream cheese"
    // -> "cream cheese box").
    for (std::size_t i = 0; i < names.size(); ++i)
      if (starts(lower[i], head + " ") && kind_of(lower[i]) == kind_of(head)) out.push_back(names[i]);
    if (!out.empty()) return out;
    for (std::size_t i = 0; i < names.size(); ++i)
      if (contains_words(lower[i], head) && kind_of(lower[i]) == kind_of(head)) out.push_back(names[i]);
    if (!out.empty()) return out;
    for (std::size_t i = 0; i < names.size(); ++i)
      if (starts(lower[i], head + " ")) out.push_back(names[i]);
    return out;
  }

  /// The longest prefix of `phrase` (in words) that names something.
  /// Returns {head, candidates, rest}.
  struct Head {
    std::string head;
    std::vector<std::string> names;
    std::string rest;
  };
  [[nodiscard]] std::optional<Head> head_of(const std::string& phrase) const {
    std::vector<std::size_t> cuts;
    for (std::size_t i = 0; i < phrase.size(); ++i)
      if (phrase[i] == ' ') cuts.push_back(i);
    cuts.push_back(phrase.size());
    for (auto it = cuts.rbegin(); it != cuts.rend(); ++it) {
      const std::string head = phrase.substr(0, *it);
      auto c = candidates(head);
      if (c.empty()) continue;
      std::string rest = *it < phrase.size() ? phrase.substr(*it + 1) : "";
      return Head{head, std::move(c), std::move(rest)};
    }
    return std::nullopt;
  }

  /// A reference phrase for the planner's lines: a unique scene name, or
  /// "<head> <relation> the <anchor>" for the program to resolve from detections.
  [[nodiscard]] Result<std::string> reference(std::string phrase, const std::string& whole) const {
    phrase = strip_articles(phrase);
    for (std::string_view lead : {"one of ", "some of "})
      if (starts(phrase, lead)) phrase = strip_articles(phrase.substr(lead.size()));
    // "the left plate", "the right plate": the one furthest that way, seen at run time.
    for (std::string_view side : {"left ", "right "})
      if (starts(phrase, side)) {
        auto h = head_of(phrase.substr(side.size()));
        if (h && h->rest.empty() && h->names.size() > 1) return h->head + " on the " + std::string(side.substr(0, side.size() - 1)) + " side";
      }
    auto h = head_of(phrase);
    // "the back compartment of the caddy": a part the scene does not name; its owner is the target.
    if (!h)
      if (const auto of = phrase.find(" of "); of != std::string::npos) return reference(phrase.substr(of + 4), whole);
    if (!h)
      return make_error(ErrorCode::unsupported_instruction,
                        "the instruction '" + whole + "' names '" + phrase + "', which is not one of the objects");
    // "the bottom drawer of the cabinet", "the back compartment of the caddy": the owner only qualifies.
    if (starts(h->rest, "of ")) {
      auto owner = head_of(strip_articles(h->rest.substr(3)));
      if (h->names.size() == 1 && owner) return h->names.front();
    }
    if (h->names.size() > 1) {
      // "the black bowl between the plate and the ramekin", "... from table center": seen at run time.
      if (starts(h->rest, "between ")) {
        auto s = split_at(h->rest.substr(8), {"and"});
        if (!s) return make_error(ErrorCode::unsupported_instruction, "the instruction '" + whole + "': 'between' needs 'X and Y'");
        auto a = reference(s->before, whole);
        if (!a) return a;
        auto b = reference(s->after, whole);
        if (!b) return b;
        return h->head + " between the " + *a + " and the " + *b;
      }
      for (std::string_view centre : {"from table center", "from the table center", "at the table center", "at table center",
                                      "in the middle of the table", "at the center of the table", "from the center of the table"})
        if (h->rest == centre) return h->head + " at the table centre";
    }
    if (h->names.size() == 1 && (h->rest.empty() || !relation_of(h->rest))) return h->names.front();
    if (h->names.size() > 1 && h->rest.empty()) {
      std::string all;
      for (const auto& n : h->names) all += (all.empty() ? "" : ", ") + n;
      return make_error(ErrorCode::unsupported_instruction, "the instruction '" + whole + "' says '" + phrase +
                                                                "', which could be any of: " + all +
                                                                "; say which (e.g. 'to the left of the ...')");
    }
    auto rel = relation_of(h->rest);
    if (!rel)
      return make_error(ErrorCode::unsupported_instruction,
                        "the instruction '" + whole + "': cannot understand '" + h->rest + "' after '" + h->head + "'");
    auto anchor = reference(rel->second, whole);
    if (!anchor) return anchor;
    if (h->names.size() == 1) return h->names.front();  // unique anyway; the relation only confirms it
    return h->head + " " + std::string(rel->first) + " the " + *anchor;
  }

  static std::optional<std::pair<std::string_view, std::string>> relation_of(const std::string& rest) {
    for (const auto& r : kRelations)
      if (starts(rest, r.spoken)) return std::pair{r.canonical, rest.substr(r.spoken.size())};
    return std::nullopt;
  }
};

std::vector<std::string> split_clauses(const std::string& s, const std::vector<std::string>& and_names) {
  // "and" separates clauses, except inside "both X and Y", "between X and Y"
  // and names that contain it ("yellow and white mug").
  std::vector<std::string> out;
  std::string cur;
  bool in_both = false;
  std::size_t i = 0;
  while (i < s.size()) {
    bool in_name = false;
    for (const auto& n : and_names)
      if (starts(std::string_view(s).substr(i), n) && (i == 0 || s[i - 1] == ' ')) {
        cur += n;
        i += n.size();
        in_name = true;
        break;
      }
    if (in_name) continue;
    if ((starts(std::string_view(s).substr(i), "both ") || starts(std::string_view(s).substr(i), "between ")) &&
        (i == 0 || s[i - 1] == ' '))
      in_both = true;
    if (starts(std::string_view(s).substr(i), " and ")) {
      if (in_both) {
        in_both = false;
        cur += " and ";
      } else {
        out.push_back(cur);
        cur.clear();
      }
      i += 5;
      continue;
    }
    if (starts(std::string_view(s).substr(i), ", then ") || starts(std::string_view(s).substr(i), " then ")) {
      out.push_back(cur);
      cur.clear();
      i += s[i] == ',' ? 7 : 6;
      continue;
    }
    cur += s[i++];
  }
  if (!cur.empty()) out.push_back(cur);
  for (auto& c : out) {
    while (!c.empty() && (c.back() == ' ' || c.back() == ',')) c.pop_back();
    while (!c.empty() && c.front() == ' ') c.erase(c.begin());
    if (starts(c, "then ")) c.erase(0, 5);
  }
  std::erase_if(out, [](const std::string& c) { return c.empty(); });
  return out;
}

/// LIBERO's words for drawers: "the top layer of the drawer", "the middle
/// layer of the wooden cabinet" -> "the top drawer", "the middle drawer".
std::string layers_as_drawers(std::string s) {
  for (std::string_view level : {"top", "middle", "bottom"}) {
    const std::string key = std::string(level) + " layer of the ";
    for (auto at = s.find(key); at != std::string::npos; at = s.find(key, at)) {
      // up to the next word that ends the noun phrase ("and", a preposition) or the end
      auto end = s.find(' ', at + key.size());
      while (end != std::string::npos) {
        const auto next = s.find(' ', end + 1);
        const std::string word = s.substr(end + 1, next == std::string::npos ? std::string::npos : next - end - 1);
        if (word == "and" || word == "then" || word == "on" || word == "in" || word == "into" || word == "onto") break;
        end = next;
      }
      s.replace(at, (end == std::string::npos ? s.size() : end) - at, std::string(level) + " drawer");
      at += level.size() + 7;
    }
  }
  return s;
}

}  // namespace

std::string normalise_instruction(std::string_view text) {
  std::string out;
  for (unsigned char c : text) {
    if (c == '.' || c == '!' || c == '?' || c == ';' || c == '"') continue;
    const char l = static_cast<char>(std::tolower(c));
    if (std::isspace(c)) {
      if (!out.empty() && out.back() != ' ') out.push_back(' ');
    } else {
      out.push_back(l);
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

std::string object_kind(const std::string& name) {
  std::string n = normalise(name);
  // drop a trailing number ("black bowl 1")
  auto sp = n.find_last_of(' ');
  if (sp != std::string::npos && std::all_of(n.begin() + static_cast<long>(sp) + 1, n.end(), ::isdigit))
    n = n.substr(0, sp);
  sp = n.find_last_of(' ');
  return sp == std::string::npos ? n : n.substr(sp + 1);
}

Result<std::vector<InstructionGoal>> parse_instruction(std::string_view instruction, const std::vector<std::string>& names) {
  const std::string whole = normalise(instruction);
  if (whole.empty()) return make_error(ErrorCode::invalid_argument, "empty instruction");
  const Resolver res(names);
  std::vector<Goal> goals;
  std::optional<std::string> last_object;  // what "it" means
  std::optional<std::string> last_opened;  // what "inside" alone means
  std::optional<std::string> last_target;  // what "close it" means after "put X in the drawer"
  std::vector<std::string> and_names;
  for (const auto& n : names)
    if (normalise(n).find(" and ") != std::string::npos) and_names.push_back(normalise(n));

  auto ref = [&](const std::string& phrase) -> Result<std::string> {
    const std::string p = strip_articles(phrase);
    if ((p == "it" || p == "them") && last_object) return *last_object;
    return res.reference(p, whole);
  };
  auto place = [&](const std::string& what, const std::string& prep, const std::string& where) -> Result<void> {
    std::vector<std::string> items;
    std::string w = strip_articles(what);
    if (starts(w, "both ")) {
      auto s = split_at(w.substr(5), {"and"});
      if (s) {
        items = {s->before, s->after};
      } else {
        // "both moka pots": the two of that kind.
        std::string one = w.substr(5);
        if (!one.empty() && one.back() == 's') one.pop_back();
        const auto h = res.head_of(one);
        if (!h || h->names.size() != 2 || !h->rest.empty())
          return make_error(ErrorCode::unsupported_instruction, "'" + whole + "': 'both' needs 'X and Y' or two of a kind");
        items = h->names;
      }
    } else {
      items = {w};
    }
    const bool inside = prep == "in" || prep == "into" || prep == "inside";
    std::string target;
    if (where.empty() || where == "it") {
      // "put the bowl inside" -> what was opened; "put the moka pot on it" -> what was just named.
      const auto& it = inside ? (last_opened ? last_opened : last_object) : (last_object ? last_object : last_opened);
      if (!it) return make_error(ErrorCode::unsupported_instruction, "'" + whole + "': '" + prep + "' of what?");
      target = *it;
    } else {
      std::string t = strip_articles(where);
      if (starts(t, "top of ")) {
        t = strip_articles(t.substr(7));
        // "the top of the drawer": of the cabinet the drawers belong to.
        if (kind_of(t) == "drawer")
          for (const auto& n : names)
            if (kind_of(n) == "cabinet") t = normalise(n);
      }
      auto r = ref(t);
      if (!r) return std::move(r).error();
      target = *r;
    }
    last_target = target;
    for (const auto& it : items) {
      auto o = ref(it);
      if (!o) return std::move(o).error();
      goals.push_back(Goal{Goal::Kind::place, *o, target, inside, false});
      last_object = *o;
    }
    return ok();
  };

  for (std::string c : split_clauses(layers_as_drawers(whole), and_names)) {
    if (starts(c, "please ")) c.erase(0, 7);
    const auto clause_error = [&](const std::string& why) {
      return make_error(ErrorCode::unsupported_instruction, "cannot plan '" + c + "' (in '" + whole + "'): " + why);
    };
    if (starts(c, "pick ") || starts(c, "grab ") || starts(c, "lift ")) {
      const std::string rest = c.substr(c.find(' ', starts(c, "pick up ") ? 5 : 0) + 1);
      auto o = ref(rest);
      if (!o) return std::move(o).error();
      goals.push_back(Goal{Goal::Kind::pick_up, *o, "", false, false});
      last_object = *o;
    } else if (starts(c, "put ") || starts(c, "place ") || starts(c, "move ") || starts(c, "stack ") ||
               starts(c, "drop ") || starts(c, "set ")) {
      const std::string rest = c.substr(c.find(' ') + 1);
      // "put the chocolate pudding to the right of the plate": on the table, on that side of it
      // (when no "on"/"in" target follows: "put the bowl to the left of the plate on the plate").
      const auto target_split = split_at(rest, {"into", "inside", "in", "onto", "on", "on top of"});
      if (auto beside = split_at(rest, {"to the right of", "to the left of", "in front of", "behind"}); beside && !target_split) {
        auto o = ref(beside->before);
        if (!o) return std::move(o).error();
        auto t = ref(beside->after);
        if (!t) return std::move(t).error();
        const std::string side = beside->prep == "to the right of" ? "right" : beside->prep == "to the left of" ? "left"
                                 : beside->prep == "in front of"   ? "front" : "back";
        goals.push_back(Goal{Goal::Kind::place, *o, *t, false, true, side});
        last_object = *o;
        continue;
      }
      auto s = split_at(rest, {"into", "inside", "in", "onto", "on", "on top of"});
      if (s && s->prep == "on" && starts(s->after, "top of ")) s->after = s->after.substr(7);
      if (!s) {
        // "put the bowl inside" (no object after the preposition)
        for (std::string_view p : {"inside", "in"})
          if (rest.size() > p.size() && rest.substr(rest.size() - p.size()) == p && rest[rest.size() - p.size() - 1] == ' ')
            s = Split{rest.substr(0, rest.size() - p.size() - 1), std::string(p), ""};
      }
      if (!s) return clause_error("where to? expected 'in', 'into', 'on' or 'onto' a target");
      // A goal that picked the object up first becomes this placement.
      if (!goals.empty() && goals.back().kind == Goal::Kind::pick_up && (s->before == "it" || s->before == "them"))
        goals.pop_back();
      if (auto r = place(s->before, s->prep, s->after); !r) return std::move(r).error();
    } else if (starts(c, "take ") || starts(c, "remove ")) {
      const std::string rest = c.substr(c.find(' ') + 1);
      auto s = split_at(rest, {"off", "out of", "from"});
      if (!s) return clause_error("expected 'take X off Y'");
      auto o = ref(s->before);
      auto t = ref(s->after);
      if (!o) return std::move(o).error();
      if (!t) return std::move(t).error();
      goals.push_back(Goal{Goal::Kind::place, *o, *t, false, true, ""});
      last_object = *o;
    } else if (starts(c, "open ") || starts(c, "close ") || starts(c, "shut ")) {
      const bool open = starts(c, "open ");
      std::string what = strip_articles(c.substr(c.find(' ') + 1));
      if ((what == "it" || what == "them") && (last_target || last_object)) what = normalise(last_target ? *last_target : *last_object);
      if (auto s = split_at(what, {"of"})) what = s->before;  // "the top drawer of the cabinet"
      std::string object;
      auto h = res.head_of(what);
      if (h && h->names.size() == 1) {
        object = h->names.front();
      } else if (!open && kind_of(what) == "drawer") {
        object = "open drawer";  // resolved at run time: the one that sticks out
      } else if (h && h->names.size() > 1) {
        std::string all;
        for (const auto& n : h->names) all += (all.empty() ? "" : ", ") + n;
        return clause_error("which one? '" + what + "' could be " + all);
      } else {
        return clause_error("'" + what + "' is not one of the objects");
      }
      goals.push_back(Goal{open ? Goal::Kind::open : Goal::Kind::close, object, "", false, false});
      if (open) last_opened = object;
      last_object = object;
    } else if (starts(c, "push ") || starts(c, "press ") || starts(c, "slide ")) {
      std::string rest = c.substr(c.find(' ') + 1);
      auto s = split_at(rest, {"to", "towards", "forward", "backward", "left", "right"});
      const std::string what = s ? s->before : rest;
      auto o = ref(what);
      if (!o) return std::move(o).error();
      const std::string k = kind_of(*o);
      if (starts(c, "press ") || k == "button" || k == "switch") {
        goals.push_back(Goal{Goal::Kind::press, *o, "", false, false});
        continue;
      }
      if (!s) return clause_error("push it where? e.g. 'to the front of the table'");
      std::string dir = s->prep == "to" || s->prep == "towards" ? s->after : s->prep;
      dir = strip_articles(dir);
      // "to the front of the stove": beside that object, on that side (not the table's edge).
      if (const auto of = dir.find(" of "); of != std::string::npos) {
        const std::string which = dir.substr(0, of), anchor_phrase = strip_articles(dir.substr(of + 4));
        const std::string side = which.substr(0, which.find(' '));
        const bool a_side = side == "front" || side == "back" || side == "left" || side == "right";
        if (a_side && (which == side || which == side + " side") && anchor_phrase != "table") {
          auto anchor = ref(anchor_phrase);
          if (!anchor) return std::move(anchor).error();
          goals.push_back(Goal{Goal::Kind::push, *o, *anchor, false, false, side});
          continue;
        }
      }
      if (starts(dir, "front")) dir = "front";
      else if (starts(dir, "back")) dir = "back";
      else if (starts(dir, "left")) dir = "left";
      else if (starts(dir, "right")) dir = "right";
      else if (dir == "forward") dir = "front";
      else if (dir == "backward") dir = "back";
      else return clause_error("push direction '" + dir + "' (expected front, back, left or right of the table)");
      goals.push_back(Goal{Goal::Kind::push, *o, dir, false, false});
    } else if (starts(c, "turn off ") || starts(c, "turn on ") || starts(c, "switch off ") || starts(c, "switch on ")) {
      const bool on = c.find(" on ") != std::string::npos && c.find(" on ") < 12;
      const std::string what = strip_articles(c.substr(c.find(on ? " on " : " off ") + (on ? 4 : 5)));
      auto o = ref(what);
      if (!o) return std::move(o).error();
      // A lamp is switched by its switch part when the scene names one.
      std::string sw = *o;
      for (const auto& n : names)
        if (normalise(n) == normalise(*o) + " switch") sw = n;
      goals.push_back(Goal{Goal::Kind::press, sw, on ? "on" : "off", false, false});
      last_object = *o;
    } else {
      return clause_error("no known verb (pick up, put/place, take ... off, open, close, push, press, turn on/off, stack)");
    }
  }
  if (goals.empty()) return make_error(ErrorCode::unsupported_instruction, "nothing to do in '" + whole + "'");
  return goals;
}

}  // namespace vireskill
