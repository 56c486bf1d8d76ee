#include "vireskill/planning/offline_planner.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <regex>
#include <sstream>

#include "offline_language.hpp"
#include "offline_programs.hpp"
#include "vireskill/core/encoding.hpp"

namespace vireskill::planning {
namespace {

using detail::Goal;
using detail::kCarry;
using detail::kind_of;

/// The choices of one goal's chunk, all integers (they are written into plan lines).
struct Choices {
  int approach = 10;  ///< cm above the object's top before descending
  int grasp = 50;     ///< % of the object's height
  int lift = 15;      ///< cm straight up after the grasp
  int speed = 100;    ///< % while carrying
  int release = 3;    ///< cm between the held object's bottom and the target's top
  int offset = 0;     ///< cm from the target's centre
  int away = 15;      ///< cm from what an object is taken off ("take X off Y")
  std::string dir = "left";
  std::string rim = "left";  ///< which rim a bowl is grasped by (its own choice: placement repairs must not move the grasp)
  /// Whether the plan names the rim: only when an example or a failed plan
  /// did; otherwise the grasp's program takes the wall with room beside it.
  bool rim_named = false;
  int pull = 12;      ///< cm a drawer is pulled
  int gap = 5;        ///< cm in front of the cabinet a closed drawer's handle ends
  int press = 1;      ///< cm above the top the press aims (the pads reach 2 cm lower)
  int edge = 15;      ///< cm from the table edge a push ends
  int turn = 90;      ///< degrees a knob is turned (LIBERO's stove is on from 29 degrees to 120)
};

std::uint64_t mix(std::uint64_t x) { return splitmix64_next(x); }

/// "left" <-> "right", "front" <-> "back" (a side named in a plan line).
std::string opposite_side(const std::string& side) {
  static const std::map<std::string, std::string> opposite = {
      {"left", "right"}, {"right", "left"}, {"front", "back"}, {"back", "front"}};
  return opposite.at(side);
}

class Sampler {
 public:
  explicit Sampler(std::uint64_t seed) : state_(mix(seed)) {}
  int sample(const Range& r) {
    state_ = mix(state_);
    const double u = static_cast<double>(state_ >> 11) * 0x1.0p-53;
    return static_cast<int>(std::lround(r.lo + u * (r.hi - r.lo)));
  }
  std::string direction() {
    static const char* dirs[] = {"left", "right", "front", "back"};
    state_ = mix(state_);
    return dirs[state_ % 4];
  }

 private:
  std::uint64_t state_;
};

int clampi(int v, const Range& r) { return std::clamp(v, static_cast<int>(std::floor(r.lo)), static_cast<int>(std::ceil(r.hi))); }
std::string n(int v) { return std::to_string(v); }

std::string speed_suffix(int s) { return s >= 100 ? "" : " at " + n(s) + "% speed"; }

/// The plan lines of one goal.
std::vector<std::string> render(const Goal& g, const Choices& c) {
  std::vector<std::string> out;
  const std::string& o = g.object;
  switch (g.kind) {
    case Goal::Kind::place:
    case Goal::Kind::pick_up: {
      out.push_back("move to " + n(c.approach) + "cm on top of the " + o);
      out.push_back("grasp the " + o + " at " + n(c.grasp) + "% of its height" +
                    (c.rim_named ? " by its " + c.rim + " rim" : ""));
      out.push_back("move up by " + n(c.lift) + "cm" + speed_suffix(std::min(100, c.speed + 20)));
      if (g.kind == Goal::Kind::pick_up) break;
      // "move the cup onto the tray, 3cm above its top, 2cm to the left of its center at 60% speed"
      std::string carry = "move the " + o + (g.inside ? " into the " : " onto the ");
      if (g.onto_table) {
        carry += "table, " + n(c.release) + "cm above its top, " + n(c.away) + "cm to the " + (g.side.empty() ? c.dir : g.side) +
                 " of the " + g.target;
      } else {
        carry += g.target + ", " + n(c.release) + "cm above its " + (g.inside ? "rim" : "top");
        if (c.offset > 0) carry += ", " + n(c.offset) + "cm to the " + c.dir + " of its center";
      }
      out.push_back(carry + speed_suffix(c.speed));
      out.push_back("open gripper");
      out.push_back("back to default pose");
      break;
    }
    case Goal::Kind::open:
    case Goal::Kind::close: {
      if (g.kind == Goal::Kind::open) {
        // Take the handle (pinched from the front, or hooked from above when
        // its bar leaves room for a finger: the programs read which from
        // perception), pull, let go, back off the way the fingers came.
        out.push_back("move to " + n(c.approach) + "cm from the handle of the " + o);
        out.push_back("move to the handle of the " + o);
        out.push_back("close gripper");
        out.push_back("pull the " + o + " out by " + n(c.pull) + "cm");
        out.push_back("release the handle of the " + o);
        out.push_back("move back by 10cm");
      } else {
        // Push the front back with the closed fingers, pointing down.
        out.push_back("close gripper");
        out.push_back("move to " + n(c.approach) + "cm on top of the front of the handle of the " + o);
        out.push_back("move to the front of the handle of the " + o);
        out.push_back("push the " + o + " until its handle is " + n(c.gap) + "cm in front of the other handles");
      }
      out.push_back("move up by " + n(c.lift) + "cm");
      out.push_back("back to default pose");
      break;
    }
    case Goal::Kind::press: {
      if (detail::kind_of(o) == "knob") {
        // A knob turns (counterclockwise seen from above to turn it on, as
        // most stove knobs do): taken by its top, turned by the wrist.
        out.push_back("move to " + n(c.approach) + "cm on top of the " + o);
        out.push_back("turn the " + o + (g.target == "off" ? " clockwise" : " counterclockwise") + " by " + n(c.turn) +
                      " degrees");
        out.push_back("move up by " + n(c.lift) + "cm");
        break;
      }
      // A switch turned on or off is a rocker: pressing its raised end flips it
      // (which end is raised is read from perception, not assumed).
      std::string what = o;
      if (g.target == "off" || g.target == "on") what = "raised end of the " + o;
      out.push_back("close gripper");
      out.push_back("move to " + n(c.approach) + "cm on top of the " + what);
      out.push_back("press the " + what + " to " + n(c.press) + "cm above its top");
      out.push_back("move up by " + n(c.lift) + "cm");
      break;
    }
    case Goal::Kind::push:
      if (!g.side.empty())  // beside an object, a hand's width (5 cm) clear of it
        out.push_back("push the " + o + " to 5cm " + detail::relation_phrase(g.side) + " the " + g.target);
      else
        out.push_back("push the " + o + " to " + n(c.edge) + "cm from the " + g.target + " edge of the table");
      out.push_back("back to default pose");
      break;
  }
  return out;
}

Choices sample(const OfflinePriors& p, std::uint64_t seed, std::size_t goal_index) {
  Sampler s(seed * 0x100000001b3ULL + goal_index);
  Choices c;
  c.approach = s.sample(p.approach_height_cm);
  c.grasp = s.sample(p.grasp_height_percent);
  c.lift = s.sample(p.lift_height_cm);
  c.speed = s.sample(p.transport_speed_percent);
  c.release = s.sample(p.release_height_cm);
  c.offset = s.sample(p.placement_offset_cm);
  c.away = s.sample(p.set_down_distance_cm);
  c.dir = s.direction();
  c.rim = c.dir == "left" || c.dir == "front" ? "left" : "right";
  c.pull = s.sample(p.drawer_pull_cm);
  c.gap = s.sample(p.drawer_close_gap_cm);
  c.press = s.sample(p.press_height_cm);
  c.edge = s.sample(p.push_edge_distance_cm);
  return c;
}

// ---- reading choices back from plan lines (replanning and transfer) --------

struct LineNumbers {
  std::optional<int> approach, grasp, lift, lift_speed, release, offset, away, speed, pull, gap, press, edge;
  std::optional<std::string> dir, rim;
};

/// Reads the numbers of every line about `object` (lines name the object).
LineNumbers read_numbers(const std::vector<std::string>& lines, const std::string& object) {
  LineNumbers r;
  std::smatch m;
  static const std::regex approach(detail::kApproach);
  static const std::regex handle_approach(detail::kHandleApproach);
  static const std::regex grasp(detail::kGrasp);
  static const std::regex up(detail::kUp);
  static const std::regex carry(kCarry);
  static const std::regex pull(detail::kPull);
  static const std::regex gap(detail::kPushClosed);
  static const std::regex press(detail::kPress);
  static const std::regex slide(detail::kSlide);
  bool mine = false;  // lines after a line about the object belong to it until the next object
  auto about = [&](const std::string& what) { return what == object || what.ends_with(" of the " + object); };
  for (const auto& raw : lines) {
    const std::string l = detail::normalise(raw);
    if (std::regex_match(l, m, approach) || std::regex_match(l, m, handle_approach)) {
      mine = about(m[2]);
      if (mine) r.approach = std::stoi(m[1]);
    } else if (std::regex_match(l, m, grasp)) {
      mine = m[1] == object;
      if (mine) r.grasp = std::stoi(m[2]);
      if (mine && m[3].matched) r.rim = std::string(m[3]);
    } else if (mine && std::regex_match(l, m, up)) {
      r.lift = std::stoi(m[1]);
      if (m[2].matched) r.lift_speed = std::stoi(m[2]);
    } else if (std::regex_match(l, m, carry)) {
      if (m[1] != object) continue;
      r.release = std::stoi(m[4]);
      if (m[3] == "table") {
        if (m[5].matched) r.away = std::stoi(m[5]);
      } else {
        r.offset = m[5].matched ? std::stoi(m[5]) : 0;
      }
      if (m[6].matched) r.dir = std::string(m[6]);
      r.speed = m[8].matched ? std::stoi(m[8]) : 100;
    } else if (std::regex_match(l, m, pull)) {
      if (m[1] == object) r.pull = std::stoi(m[2]);
    } else if (std::regex_match(l, m, gap)) {
      if (m[1] == object) r.gap = std::stoi(m[2]);
    } else if (std::regex_match(l, m, press)) {
      if (about(m[1]) || m[1] == object) r.press = std::stoi(m[2]);
    } else if (std::regex_match(l, m, slide)) {
      if (m[1] == object) r.edge = std::stoi(m[2]);
    }
  }
  return r;
}

void apply(const LineNumbers& r, Choices& c) {
  if (r.approach) c.approach = *r.approach;
  if (r.grasp) c.grasp = *r.grasp;
  if (r.lift) c.lift = *r.lift;
  if (r.release) c.release = *r.release;
  if (r.offset) c.offset = *r.offset;
  if (r.away) c.away = *r.away;
  if (r.dir) c.dir = *r.dir;
  if (r.rim) c.rim = *r.rim, c.rim_named = true;
  if (r.speed) c.speed = *r.speed;
  if (r.pull) c.pull = *r.pull;
  if (r.gap) c.gap = *r.gap;
  if (r.press) c.press = *r.press;
  if (r.edge) c.edge = *r.edge;
}

/// The kind of what a reference phrase names: "black bowl to the left of the
/// plate" is a bowl (kind_of alone would read its last word).
std::string referent_kind(const std::string& phrase) {
  std::string head = phrase;
  for (const char* rel : {" to the left of ", " to the right of ", " in front of ", " behind ", " next to "})
    if (const auto at = head.find(rel); at != std::string::npos) head = head.substr(0, at);
  return kind_of(head);
}

/// Transfer: the numbers a successful example used for the same kind of
/// object (and target), most similar example first.
void transfer_from(const std::vector<RetrievedExample>& examples, const Goal& g, Choices& c) {
  std::vector<const RetrievedExample*> sorted;
  for (const auto& e : examples) sorted.push_back(&e);
  std::stable_sort(sorted.begin(), sorted.end(), [](auto* a, auto* b) { return a->score > b->score; });
  const std::string kind = referent_kind(g.object);
  for (const auto* e : sorted) {
    std::vector<std::string> lines;
    for (const auto& s : e->skill.plan.steps) lines.push_back(s.instruction);
    // Objects of the same kind in the example: "red cup" for our "blue cup".
    std::smatch m;
    static const std::regex grasp(detail::kGrasp);
    static const std::regex opened(detail::kPull);
    static const std::regex pressed(detail::kPress);
    std::optional<std::string> same;
    for (const auto& raw : lines) {
      const std::string l = detail::normalise(raw);
      if ((std::regex_match(l, m, grasp) || std::regex_match(l, m, opened) || std::regex_match(l, m, pressed))) {
        std::string obj = m[1];
        if (const auto at = obj.rfind(" of the "); at != std::string::npos) obj = obj.substr(at + 8);
        if (referent_kind(obj) == kind) {
          same = obj;
          break;
        }
      }
    }
    if (!same) continue;
    LineNumbers r = read_numbers(lines, *same);
    // The placement numbers only carry over to the same kind of target.
    bool same_target = false;
    static const std::regex carry(kCarry);
    for (const auto& raw : lines) {
      const std::string l = detail::normalise(raw);
      if (std::regex_match(l, m, carry) && m[1] == *same && referent_kind(m[3]) == referent_kind(g.target)) same_target = true;
    }
    if (!same_target) r.release.reset(), r.offset.reset(), r.dir.reset();
    apply(r, c);
    return;
  }
}

/// "Turn on the stove": where the scene has a knob of the thing (a part
/// whose kind is "knob" and whose name shares a word with it: "stove knob"
/// of the "flat stove"), the knob is what is turned; a switch without one is
/// pressed.
void turn_by_knobs(std::vector<Goal>& goals, const std::vector<std::string>& names) {
  auto words = [](const std::string& s) {
    std::vector<std::string> out;
    std::istringstream in(detail::normalise(s));
    for (std::string w; in >> w;)
      if (w != "knob" && !std::all_of(w.begin(), w.end(), ::isdigit)) out.push_back(w);
    return out;
  };
  for (auto& g : goals) {
    if (g.kind != Goal::Kind::press || (g.target != "on" && g.target != "off") || detail::kind_of(g.object) == "knob")
      continue;
    const auto mine = words(g.object);
    for (const auto& name : names) {
      if (detail::kind_of(name) != "knob") continue;
      const auto theirs = words(name);
      if (std::any_of(theirs.begin(), theirs.end(),
                      [&](const std::string& w) { return std::find(mine.begin(), mine.end(), w) != mine.end(); })) {
        g.object = name;
        break;
      }
    }
  }
}

/// The instruction's goals in this scene, a thing with a knob turned by it.
Result<std::vector<Goal>> goals_of(const Task& task, const std::vector<std::string>& names) {
  auto goals = detail::parse_instruction(task.description, names);
  if (goals) turn_by_knobs(*goals, names);
  return goals;
}

struct Planned {
  std::vector<Goal> goals;
  std::vector<Choices> choices;
};

Plan to_plan(const Planned& p, std::vector<std::pair<int, int>>* ranges = nullptr) {
  Plan plan;
  for (std::size_t i = 0; i < p.goals.size(); ++i) {
    const int first = static_cast<int>(plan.steps.size());
    for (auto& l : render(p.goals[i], p.choices[i])) plan.steps.push_back({std::move(l)});
    if (ranges) ranges->emplace_back(first, static_cast<int>(plan.steps.size()) - 1);
  }
  return plan;
}

}  // namespace

Result<std::unique_ptr<OfflinePlanner>> OfflinePlanner::create(OfflinePlannerConfig config) {
  const OfflinePriors& p = config.priors;
  for (const Range* r : {&p.grasp_height_percent, &p.approach_height_cm, &p.lift_height_cm, &p.transport_speed_percent,
                         &p.release_height_cm, &p.placement_offset_cm, &p.set_down_distance_cm, &p.drawer_pull_cm, &p.drawer_close_gap_cm,
                         &p.press_height_cm, &p.push_edge_distance_cm})
    if (!(r->lo <= r->hi) || !std::isfinite(r->lo) || !std::isfinite(r->hi) || r->lo < 0)
      return make_error(ErrorCode::invalid_argument, "OfflinePriors: every range needs 0 <= lo <= hi");
  if (p.grasp_height_percent.hi > 100 || p.transport_speed_percent.lo < 5 || p.transport_speed_percent.hi > 100)
    return make_error(ErrorCode::invalid_argument, "OfflinePriors: percentages must lie in 0..100 (speed 5..100)");
  if (!(config.repair_step > 0 && config.repair_step <= 1))
    return make_error(ErrorCode::invalid_argument, "OfflinePlannerConfig::repair_step must be in (0, 1]");
  if (!(config.grasp_clearance_cm >= 0 && config.grasp_clearance_cm <= 10))
    return make_error(ErrorCode::invalid_argument, "OfflinePlannerConfig::grasp_clearance_cm must be in [0, 10]");
  return std::unique_ptr<OfflinePlanner>(new OfflinePlanner(std::move(config)));
}

Result<PlanResult> OfflinePlanner::do_plan(const Task& task, const PlanContext& context) {
  auto goals = goals_of(task, context.object_names);
  if (!goals) return std::move(goals).error();
  Planned p;
  p.goals = std::move(*goals);
  for (std::size_t i = 0; i < p.goals.size(); ++i) {
    Choices c = sample(config_.priors, context.seed ^ mix(static_cast<std::uint64_t>(context.attempt)), i);
    if (config_.transfer && !context.examples.empty()) transfer_from(context.examples, p.goals[i], c);
    p.choices.push_back(c);
  }
  // Two objects placed on one target must not land on the same spot.
  for (std::size_t i = 0; i < p.goals.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (p.goals[i].kind == Goal::Kind::place && p.goals[j].kind == Goal::Kind::place &&
          p.goals[i].target == p.goals[j].target && p.choices[i].dir == p.choices[j].dir &&
          p.choices[i].offset == p.choices[j].offset && p.choices[i].offset > 0) {
        p.choices[i].dir = opposite_side(p.choices[j].dir);
      }
  PlanResult out;
  out.plan = to_plan(p);
  return out;
}

Result<PlanResult> OfflinePlanner::do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                                             const PlanContext& context) {
  auto goals = goals_of(task, context.object_names);
  if (!goals) return std::move(goals).error();
  std::vector<std::string> lines;
  for (const auto& s : failed.steps) lines.push_back(s.instruction);

  Planned p;
  p.goals = std::move(*goals);
  for (std::size_t i = 0; i < p.goals.size(); ++i) {
    Choices c = sample(config_.priors, context.seed, i);
    apply(read_numbers(lines, p.goals[i].object), c);
    p.choices.push_back(c);
  }
  // Which goal failed: the one whose lines hold the failing step. If the failed
  // plan is not one this planner wrote, the repair is a fresh plan.
  std::vector<std::pair<int, int>> ranges;
  const Plan reread = to_plan(p, &ranges);
  if (reread != failed) {
    PlanContext fresh = context;
    fresh.attempt += 1000;
    return do_plan(task, fresh);
  }
  // What the diagnosis lets the repair target: the goal whose lines hold the
  // failing step; without a step, the goals the reflection names (a logic
  // check's unmet goals, a last-frame reflection); else every goal.
  std::vector<std::size_t> targets;
  for (std::size_t i = 0; i < ranges.size(); ++i)
    if (diagnosis.step_index >= ranges[i].first && diagnosis.step_index <= ranges[i].second) targets.push_back(i);
  if (targets.empty()) {
    const std::string said = detail::normalise(diagnosis.observed + " " + diagnosis.explanation);
    for (std::size_t i = 0; i < p.goals.size(); ++i)
      if (said.find("the " + detail::normalise(p.goals[i].object)) != std::string::npos) targets.push_back(i);
  }
  if (targets.empty())
    for (std::size_t i = 0; i < p.goals.size(); ++i) targets.push_back(i);
  const std::string failed_line =
      diagnosis.step_index >= 0 && diagnosis.step_index < static_cast<int>(lines.size())
          ? detail::normalise(lines[static_cast<std::size_t>(diagnosis.step_index)])
          : std::string();
  // Reflexion's memory: the same reflection came back after earlier repairs,
  // so the change those made did not help; try the next alternative.
  int variant = 0;
  if (!diagnosis.earlier_reflections.empty()) {
    const std::string now = detail::normalise(diagnosis.explanation);
    for (const auto& e : diagnosis.earlier_reflections)
      if (detail::normalise(e) == now) ++variant;
    variant %= 3;
  }
  auto measured = [&](const char* name) -> std::optional<double> {
    auto it = diagnosis.measured.find(name);
    return it == diagnosis.measured.end() ? std::nullopt : std::optional<double>(it->second);
  };
  // The height of a goal's object as the reflector saw it (measured, else its box).
  auto object_height = [&](const Goal& g) -> std::optional<double> {
    if (auto h = measured("object_height"); h && *h > 0.003) return h;
    for (const auto& o : diagnosis.objects)
      if (o.name == g.object && o.box.valid() && o.box.extent().z() > 0.003) return o.box.extent().z();
    return std::nullopt;
  };

  const OfflinePriors& pr = config_.priors;
  const double k = config_.repair_step;
  auto step_of = [&](const Range& r) { return std::max(1, static_cast<int>(std::lround(k * (r.hi - r.lo)))); };
  // The part of the target away from where another goal of this plan puts
  // its object on the same target; else the next side round.
  auto move_to_free_part = [&](Choices& c, const Goal& g) {
    const Choices* other = nullptr;
    for (std::size_t i = 0; i < p.goals.size(); ++i)
      if (&p.goals[i] != &g && p.goals[i].kind == Goal::Kind::place && p.goals[i].target == g.target)
        other = &p.choices[i];
    if (g.onto_table) {  // set down clear of what it came off
      c.away = clampi(c.away + step_of(pr.set_down_distance_cm), pr.set_down_distance_cm);
      c.dir = c.dir == "left" ? "right" : c.dir == "right" ? "front" : c.dir == "front" ? "back" : "left";
    } else if (other) {
      c.dir = other->offset > 0 ? opposite_side(other->dir) : (c.dir == other->dir ? opposite_side(c.dir) : c.dir);
      c.offset = std::max(c.offset, static_cast<int>(std::ceil(pr.placement_offset_cm.hi)));
    } else {
      c.dir = c.dir == "left" ? "right" : c.dir == "right" ? "front" : c.dir == "front" ? "back" : "left";
      c.offset = c.offset / 2;
    }
  };
  auto resample = [&](Choices& c, const Goal& g) {
    c = sample(pr, context.seed ^ mix(0xabcdefULL + static_cast<std::uint64_t>(context.attempt)),
               static_cast<std::size_t>(&g - p.goals.data()));
  };
  auto repair = [&](Choices& c, const Goal& g) {
    switch (diagnosis.cause) {
      case FailureCause::grasp_missed: {
        // Measured: the fingers closed on nothing at one side wall (3 cm or
        // more off the middle across y: a bowl or mug taken by its wall, the
        // program's choice). The other wall, named in the plan.
        if (const auto side = measured("grasp_offset_y"); side && std::abs(*side) >= 0.03) {
          const std::string other = *side < 0 ? "right" : "left";  // the left rim is the -y one
          if (!c.rim_named || c.rim != other) {
            c.rim_named = true;
            c.rim = other;
            break;
          }
        }
        if (variant == 1) {  // aiming lower did not help: higher
          c.grasp = std::clamp(c.grasp + step_of(pr.grasp_height_percent), 5, 95);
          break;
        }
        if (variant == 2) {  // nor higher: lower, from higher up
          c.grasp = std::clamp(c.grasp - step_of(pr.grasp_height_percent), 5, 95);
          c.approach = clampi(c.approach + step_of(pr.approach_height_cm), pr.approach_height_cm);
          break;
        }
        // Measured: where the gripper closed against where it aimed. Correct
        // by that bias so the fingers close at the object's middle (a
        // horizontal miss is not a height problem: the rule below).
        const auto h = measured("grasp_height");
        const auto H = object_height(g);
        if (h && H && measured("grasp_offset").value_or(0.0) < 0.02) {
          const double bias = *h - 0.01 * c.grasp * *H;
          const int aimed = std::clamp(static_cast<int>(std::lround(100.0 * (0.5 * *H - bias) / *H)), 10, 90);
          if (aimed != c.grasp) {
            c.grasp = aimed;
            break;
          }
        }
        // Nothing held: aim at the middle of the object, where the pads reach most of it.
        // Halve the distance to mid-height, so that alternating refusals
        // (too low) and misses (too high) converge instead of oscillating.
        c.grasp = c.grasp == 50 ? 45 : 50 + (c.grasp - 50) / 2;
        c.approach = clampi(c.approach + 2, pr.approach_height_cm);
        break;
      }
      case FailureCause::slipped:
        if (variant == 1) {
          c.grasp = std::clamp(c.grasp - step_of(pr.grasp_height_percent), 5, 100);
          break;
        }
        if (variant == 2) {
          c.speed = clampi(static_cast<int>(pr.transport_speed_percent.lo), pr.transport_speed_percent);
          c.lift = clampi(c.lift - step_of(pr.lift_height_cm), pr.lift_height_cm);
          break;
        }
        // A slip: carry slower and lift less; grasp lower (more of the object
        // between the pads) only once the carry is at its slowest. Lowering
        // first walked shallow objects (a bowl by its rim) into heights the
        // fingertips cannot reach, and the repairs alternated between the two.
        if (c.speed > static_cast<int>(std::lround(pr.transport_speed_percent.lo))) {
          c.speed = clampi(c.speed - step_of(pr.transport_speed_percent), pr.transport_speed_percent);
        } else {
          c.grasp = std::clamp(c.grasp - step_of(pr.grasp_height_percent), 5, 100);
        }
        c.lift = clampi(c.lift - step_of(pr.lift_height_cm) / 2, pr.lift_height_cm);
        break;
      case FailureCause::placed_off_target: {
        if (variant == 1) {
          move_to_free_part(c, g);
          break;
        }
        if (variant == 2) {
          c.release = clampi(static_cast<int>(pr.release_height_cm.lo), pr.release_height_cm);
          c.speed = clampi(c.speed - step_of(pr.transport_speed_percent), pr.transport_speed_percent);
          break;
        }
        // Measured: resting on something else on the target (its bottom well
        // above the target's top): another part of the target.
        if (const auto bottom = measured("place_bottom"), top = measured("target_top");
            bottom && top && *bottom > *top + 0.03 && !g.inside) {
          move_to_free_part(c, g);
          break;
        }
        // Closer to the centre and lower, so it cannot roll or bounce off;
        // when the reflector saw the target, well inside its footprint.
        c.offset = c.offset / 2;
        for (const auto& o : diagnosis.objects)
          if (o.name == g.target && o.box.valid()) {
            const double footprint_cm = 100.0 * std::min(o.box.extent().x(), o.box.extent().y());
            c.offset = std::min(c.offset, static_cast<int>(std::floor(0.2 * footprint_cm)));
          }
        c.release = clampi(c.release - step_of(pr.release_height_cm), pr.release_height_cm);
        c.speed = clampi(c.speed - step_of(pr.transport_speed_percent) / 2, pr.transport_speed_percent);
        // Measured: it ended much further off than the offset asked: it
        // bounced or rolled. Release from the lowest height.
        if (const auto x = measured("place_offset_x"), y = measured("place_offset_y");
            x && y && 100.0 * std::hypot(*x, *y) > c.offset + 3.0)
          c.release = clampi(static_cast<int>(pr.release_height_cm.lo), pr.release_height_cm);
        break;
      }
      case FailureCause::collision:
        if (variant == 1) {
          c.approach = clampi(c.approach + step_of(pr.approach_height_cm), pr.approach_height_cm);
          c.lift = clampi(c.lift + step_of(pr.lift_height_cm), pr.lift_height_cm);
          break;
        }
        if (variant == 2) {
          move_to_free_part(c, g);
          break;
        }
        // Something was hit on the way: go higher, and place on a free part of the target.
        if (failed_line.starts_with("grasp ")) {
          c.grasp = std::clamp(c.grasp + step_of(pr.grasp_height_percent), 5, 100);
        } else if (failed_line.starts_with("move the ")) {
          c.release = clampi(c.release + step_of(pr.release_height_cm), pr.release_height_cm);
          move_to_free_part(c, g);
        } else {
          c.approach = clampi(c.approach + step_of(pr.approach_height_cm), pr.approach_height_cm);
          c.lift = clampi(c.lift + step_of(pr.lift_height_cm), pr.lift_height_cm);
        }
        break;
      case FailureCause::unreachable:
        if (variant == 1) {
          c.grasp = std::clamp(c.grasp + step_of(pr.grasp_height_percent) / 2, 5, 100);
          c.release = clampi(c.release + 2, pr.release_height_cm);
          break;
        }
        if (variant == 2) {
          move_to_free_part(c, g);
          break;
        }
        // The motion was refused. At a grasp, the point was too low for the
        // fingertips (they reach below the gripper point): grasp higher; with
        // the object's height seen, high enough to clear what it stands on.
        if (failed_line.starts_with("grasp ")) {
          c.grasp = std::clamp(c.grasp + step_of(pr.grasp_height_percent) / 2, 5, 100);
          if (const auto H = object_height(g))
            c.grasp = std::clamp(std::max(c.grasp, static_cast<int>(std::ceil(config_.grasp_clearance_cm / (*H * 100.0) * 100.0))),
                                 5, 95);
          break;
        }
        if (failed_line.starts_with("move the ")) {
          // The placement point is blocked (often by what was placed there
          // first): another part of the target, a little higher.
          c.release = clampi(c.release + 2, pr.release_height_cm);
          move_to_free_part(c, g);
          break;
        }
        // Elsewhere: less extreme numbers for that line.
        c.offset = 0;
        c.lift = clampi(c.lift - step_of(pr.lift_height_cm), pr.lift_height_cm);
        c.approach = clampi(c.approach - step_of(pr.approach_height_cm) / 2, pr.approach_height_cm);
        c.pull = clampi(c.pull - step_of(pr.drawer_pull_cm) / 2, pr.drawer_pull_cm);
        break;
      case FailureCause::articulation:
      case FailureCause::goal_unmet: {
        if (variant == 2) {
          resample(c, g);
          break;
        }
        const int times = variant == 1 ? 2 : 1;  // the same shortfall again: a bigger change
        // Measured shortfalls: pull the rest of the way, press the missing depth.
        const auto moved = measured("pull_moved"), asked = measured("pull_asked");
        const auto depth = measured("press_depth"), needed = measured("press_needed");
        if (moved && asked && *asked > *moved) {
          c.pull = clampi(c.pull + times * static_cast<int>(std::ceil(100.0 * (*asked - *moved))), pr.drawer_pull_cm);
          break;
        }
        if (depth && needed && *needed > *depth) {
          c.press = clampi(c.press - times * static_cast<int>(std::ceil(100.0 * (*needed - *depth))), pr.press_height_cm);
          break;
        }
        // Not far enough: pull further, press deeper, push closer to the middle
        // of its range, place nearer the centre.
        for (int t = 0; t < times; ++t) {
          c.pull = clampi(c.pull + step_of(pr.drawer_pull_cm), pr.drawer_pull_cm);
          c.gap = clampi(c.gap - step_of(pr.drawer_close_gap_cm), pr.drawer_close_gap_cm);
          c.press = clampi(c.press - 1, pr.press_height_cm);
          c.edge = static_cast<int>(std::lround(0.5 * (c.edge + 0.5 * (pr.push_edge_distance_cm.lo + pr.push_edge_distance_cm.hi))));
          c.offset = c.offset / 2;
        }
        break;
      }
      case FailureCause::not_released:
        c.release = clampi(c.release + 1, pr.release_height_cm);
        break;
      case FailureCause::code:
      case FailureCause::unknown:
        // No physical hint: sample this goal's choices anew.
        resample(c, g);
        break;
    }
  };
  // Transfer first: a retrieved skill that succeeded with other numbers for
  // the same kind of object (and target) is verified knowledge; the rules
  // only guess. When the examples hold nothing different, the rules repair.
  auto transfer_or_repair = [&](std::size_t i) {
    if (config_.transfer && !context.examples.empty()) {
      Choices t = p.choices[i];
      transfer_from(context.examples, p.goals[i], t);
      if (render(p.goals[i], t) != render(p.goals[i], p.choices[i])) {
        p.choices[i] = t;
        return;
      }
    }
    repair(p.choices[i], p.goals[i]);
  };
  for (std::size_t i : targets) transfer_or_repair(i);
  PlanResult out;
  out.plan = to_plan(p);
  if (out.plan == failed) {
    // The rules had nothing left to change: a fresh sample keeps the loop moving.
    PlanContext fresh = context;
    fresh.attempt += 1000;
    return do_plan(task, fresh);
  }
  return out;
}

Result<LmpResult> OfflinePlanner::do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext&) {
  auto code = kind == LmpKind::composer ? detail::composer_program(query) : detail::low_level_program(kind, query);
  if (!code) return std::move(code).error();
  LmpResult out;
  out.code = std::move(*code);
  return out;
}

}  // namespace vireskill::planning
