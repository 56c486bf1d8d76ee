#include "vireskill/reflect/perception_reflector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>

#include "reflect/reflect_support.hpp"
#include "reflect/sight.hpp"
#include "vireskill/core/instruction.hpp"
#include "vireskill/core/plan_line.hpp"
#include "vireskill/reflect/chunking.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"

namespace vireskill::reflect {

using detail::cm;
using detail::point;
using detail::quoted_step;
using detail::describe;
using detail::held;
using detail::involved;
using detail::Sight;

Result<std::unique_ptr<PerceptionReflector>> PerceptionReflector::create(PerceptionReflectorOptions o) {
  if (auto v = validate(o.noise); !v) return v.error();
  if (o.frames < 1 || o.evidence_frames < 0 || o.memory_size < 1)
    return make_error(ErrorCode::invalid_argument,
                      "PerceptionReflectorOptions: frames and memory_size must be >= 1, evidence_frames >= 0");
  for (double d : {o.on_tolerance, o.footprint_margin, o.near_distance, o.hold_distance, o.min_held_opening, o.press_depth})
    if (!(d >= 0.0))
      return make_error(ErrorCode::invalid_argument, "PerceptionReflectorOptions: tolerances and distances must be >= 0");
  return std::unique_ptr<PerceptionReflector>(new PerceptionReflector(std::move(o)));
}

std::string PerceptionReflector::name() const {
  switch (options_.mode) {
    case PerceptionMode::hierarchical: return "perception";
    case PerceptionMode::step_summaries: return "perception_steps";
    case PerceptionMode::last_frame: return "perception_last_frame";
  }
  return "perception";
}

std::vector<std::string> PerceptionReflector::memory(const TaskId& task) const { return memory_.of(task); }

namespace {


struct Finding {
  DiagnosisKind kind;
  std::string why;
  FailureCause cause;
  /// The structured content of `why` (Diagnosis::expected / observed / measured).
  std::string expected;
  std::string observed;
  std::map<std::string, double> measured;
};

Finding finding(DiagnosisKind kind, std::string why, FailureCause cause, std::string expected, std::string observed,
                std::map<std::string, double> measured = {}) {
  return Finding{kind, std::move(why), cause, std::move(expected), std::move(observed), std::move(measured)};
}

/// Relations between perceived boxes, allowing for visible surfaces only.
struct Relations {
  const PerceptionReflectorOptions& o;
  [[nodiscard]] bool over(const PerceivedObject& x, const PerceivedObject& y) const {
    const Eigen::Vector3d c = x.box.center();
    const double m = o.footprint_margin;
    return c.x() >= y.box.min.x() - m && c.x() <= y.box.max.x() + m && c.y() >= y.box.min.y() - m &&
           c.y() <= y.box.max.y() + m;
  }
  [[nodiscard]] bool on(const PerceivedObject& x, const PerceivedObject& y) const {
    return over(x, y) && x.box.min.z() >= y.box.max.z() - o.on_tolerance && x.box.min.z() <= y.box.max.z() + o.on_tolerance;
  }
  [[nodiscard]] bool in(const PerceivedObject& x, const PerceivedObject& y) const {
    return over(x, y) && x.box.min.z() >= y.box.min.z() - o.on_tolerance && x.box.min.z() < y.box.max.z() + 0.5 * o.on_tolerance;
  }
  [[nodiscard]] bool near(const PerceivedObject& x, const PerceivedObject& y) const {
    return (x.box.center() - y.box.center()).head<2>().norm() <= o.near_distance;
  }
  /// Resting on the table: as low as the lowest thing seen.
  [[nodiscard]] bool on_table(const PerceivedObject& x, const PerceivedScene& s) const {
    double floor = x.box.min.z();
    for (const auto& other : s.objects) floor = std::min(floor, other.box.min.z());
    return x.box.min.z() <= floor + o.on_tolerance;
  }
};


/// Resolves a phrase of the plan against the names seen, positions from `scene`.
std::optional<std::string> resolve(const std::string& phrase, const PerceivedScene& scene, const std::vector<std::string>& labels) {
  if (auto r = resolve_object(phrase, to_scene_state(scene, std::nullopt))) return r;
  return resolve_object(phrase, labels);
}

struct Walk {
  const Skill& skill;
  const PerceptionReflectorOptions& o;
  Sight& sight;
  std::vector<std::string> labels;
  bool track_hold = true;
  std::optional<std::string> holding;
  std::optional<std::string> target;
  PlanLine::Relation relation = PlanLine::Relation::none;
  std::set<std::string> pressed;  ///< buttons a press reached deep enough
  const StepRecord* previous = nullptr;
  PerceivedScene previous_scene;

  std::optional<Finding> check_hold(const PlanLine& line, const PerceivedScene& s, const StepRecord& r, int step) {
    const bool keeps = line.kind != PlanLine::Kind::grasp && line.kind != PlanLine::Kind::release;
    if (!track_hold || !keeps || !holding || held(o, s.find(*holding), r.end_effector)) return std::nullopt;
    const auto* x = s.find(*holding);
    const std::string gripper = r.end_effector && r.end_effector->gripper_opening <= o.min_held_opening
                                    ? std::string("closed on nothing")
                                    : "away from it";
    return finding(DiagnosisKind::execution_failure,
                   "The " + *holding + " slipped out of the gripper during " + quoted_step(skill, step) +
                       ": the gripper is " + gripper + "." + (x ? " The camera sees the " + describe(*x) + "." : std::string()),
                   FailureCause::slipped, "the " + *holding + " stays between the fingers", "the gripper is " + gripper);
  }

  std::optional<Finding> check_grasp(const PlanLine& line, const PerceivedScene& s, const StepRecord& r, int step) {
    auto x = resolve(line.object, previous_scene.objects.empty() ? s : previous_scene, labels);
    if (!x)
      return finding(DiagnosisKind::logic_error,
                     "The " + quoted_step(skill, step) + " names '" + line.object + "', which the camera does not see.",
                     FailureCause::goal_unmet, "the camera sees the " + line.object, "no object of that name");
    if (track_hold && holding && *holding != *x)
      return finding(DiagnosisKind::logic_error,
                     "The " + quoted_step(skill, step) + " grasps the " + *x + " while the " + *holding +
                         " is still held: the gripper must be opened first.",
                     FailureCause::not_released, "an empty gripper before grasping the " + *x,
                     "the " + *holding + " is still held");
    const auto* seen = s.find(*x);
    if (!held(o, seen, r.end_effector)) {
      const std::string state = r.end_effector && r.end_effector->gripper_opening <= o.min_held_opening
                                    ? std::string("closed on nothing")
                                    : "not at the " + *x;
      std::string why = "The grasp of the " + *x + " failed: after " + quoted_step(skill, step) + " the gripper is " + state + ".";
      std::map<std::string, double> measured;
      if (seen && r.end_effector) {
        const Eigen::Vector3d ee = r.end_effector->pose.position;
        measured["grasp_offset"] = (ee - seen->box.center()).head<2>().norm();
        measured["grasp_offset_y"] = ee.y() - seen->box.center().y();  // signed: which side it closed at
        measured["grasp_height"] = ee.z() - seen->box.min.z();
        measured["object_height"] = seen->box.extent().z();
        why += " The camera sees the " + describe(*seen) + "; the gripper closed at " + point(ee) + ", " +
               cm(measured["grasp_offset"]) + " from its centre (horizontally) and " + cm(measured["grasp_height"]) +
               " above its lowest visible point.";
      }
      return finding(DiagnosisKind::execution_failure, why, FailureCause::grasp_missed,
                     "the " + *x + " between the closed fingers", "the gripper is " + state, std::move(measured));
    }
    holding = x;
    return std::nullopt;
  }

  void note_move(const PlanLine& line, const PerceivedScene& s) {
    if (auto y = resolve(line.target, s, labels)) {
      target = y;
      relation = line.relation;
    } else if (line.target == "table") {
      target = "table";
      relation = PlanLine::Relation::on;
    } else if (!line.target.empty()) {
      target.reset();
    }
  }

  std::optional<Finding> check_release(const PerceivedScene& s) {
    std::optional<Finding> f;
    const Relations rel{o};
    if (holding && target) {
      const auto* x = s.find(*holding);
      if (*target == "table") {
        if (x && !rel.on_table(*x, s))
          f = finding(DiagnosisKind::execution_failure,
                      "The " + *holding + " was released but is not on the table: the camera sees it resting higher, " +
                          "the " + describe(*x) + ".",
                      FailureCause::placed_off_target, "the " + *holding + " on the table",
                      "the " + *holding + " rests higher, its bottom at z = " + cm(x->box.min.z()));
      } else if (const auto* y = s.find(*target); x && y) {
        const bool met = relation == PlanLine::Relation::in     ? rel.in(*x, *y)
                         : relation == PlanLine::Relation::near ? rel.near(*x, *y)
                         : relation == PlanLine::Relation::on   ? rel.on(*x, *y)
                                                                : true;
        const char* word = relation == PlanLine::Relation::in ? "in" : relation == PlanLine::Relation::near ? "next to" : "on";
        if (!met) {
          const Eigen::Vector3d off = x->box.center() - y->box.center();
          const std::string seen_at = "its centre is " + cm(off.x()) + " (x) and " + cm(off.y()) + " (y) from the " +
                                      *target + "'s centre, and its lowest visible point is at z = " + cm(x->box.min.z());
          f = finding(DiagnosisKind::execution_failure,
                      "The " + *holding + " was released but is not " + word + " the " + *target + ": " + seen_at +
                          ". The camera sees the " + describe(*y) + "; its top is at z = " + cm(y->box.max.z()) +
                          ", and the " + describe(*x) + ".",
                      FailureCause::placed_off_target, "the " + *holding + " " + word + " the " + *target, seen_at,
                      {{"place_offset_x", off.x()},
                       {"place_offset_y", off.y()},
                       {"place_bottom", x->box.min.z()},
                       {"target_top", y->box.max.z()}});
        }
      } else if (!x) {
        f = finding(DiagnosisKind::execution_failure,
                    "The " + *holding + " was released, but the camera no longer sees it (it may have fallen off the table "
                    "or behind something).",
                    FailureCause::placed_off_target, "the " + *holding + " at the " + *target, "the " + *holding + " is not in view");
      }
    }
    holding.reset();
    return f;
  }

  std::optional<Finding> check_articulation(const PlanLine& line, const PerceivedScene& s, const StepRecord& r, int step) {
    auto x = resolve(line.object, s, labels);
    if (!x) return std::nullopt;
    const auto* now = s.find(*x);
    const auto* then = previous_scene.find(*x);
    char b[320];
    if (line.kind == PlanLine::Kind::pull) {
      if (!now || !then) return std::nullopt;
      const double moved = now->box.max.x() - then->box.max.x();
      if (moved >= 0.6 * 0.01 * line.offset_cm) return std::nullopt;
      std::snprintf(b, sizeof b, "The %s moved out only %.1f cm of the %.0f cm asked in %s (its front, as the camera sees it).",
                    x->c_str(), 100 * moved, line.offset_cm, quoted_step(skill, step).c_str());
      return finding(DiagnosisKind::execution_failure, b, FailureCause::articulation,
                     "the " + *x + " out by " + cm(0.01 * line.offset_cm), "it moved out " + cm(moved),
                     {{"pull_moved", moved}, {"pull_asked", 0.01 * line.offset_cm}});
    }
    // A press: a lamp's light must change; a button's top must be reached deep enough by the pads.
    const bool lamp = line.object.find("switch") != std::string::npos || object_kind(*x) == "lamp";
    if (lamp) {
      std::string owner = *x;
      if (owner.ends_with(" switch")) owner = owner.substr(0, owner.size() - 7);
      const int from = previous ? previous->frame_begin : 0;
      const auto before = sight.lit(owner, from, r.frame_begin);
      const auto after = sight.lit(owner, r.frame_begin, r.frame_end);
      if (!before || !after || *before != *after) return std::nullopt;
      std::snprintf(b, sizeof b, "The %s did not change during %s: the %s is still %s.", x->c_str(),
                    quoted_step(skill, step).c_str(), owner.c_str(), *after ? "lit" : "dark");
      return finding(DiagnosisKind::execution_failure, b, FailureCause::articulation,
                     "the " + owner + " turns " + (*after ? "dark" : "lit"), "it is still " + std::string(*after ? "lit" : "dark"));
    }
    if (!then || !r.end_effector) return std::nullopt;
    const double pads = r.end_effector->pose.position.z() - 0.02;  // the pads reach 2 cm below the gripper point
    const double depth = then->box.max.z() - pads;
    if (depth >= o.press_depth) {
      pressed.insert(*x);
      return std::nullopt;
    }
    std::snprintf(b, sizeof b,
                  "The press of %s did not reach the %s: the pads stopped %.1f cm %s its top (they must go %.1f cm below it).",
                  quoted_step(skill, step).c_str(), x->c_str(), 100 * std::abs(depth), depth >= 0 ? "below" : "above",
                  100 * o.press_depth);
    return finding(DiagnosisKind::execution_failure, b, FailureCause::articulation,
                   "the pads " + cm(o.press_depth) + " below the top of the " + *x,
                   "they stopped " + cm(std::abs(depth)) + (depth >= 0 ? " below" : " above") + " it",
                   {{"press_depth", depth}, {"press_needed", o.press_depth}});
  }

  std::optional<Finding> check(const PlanLine& line, const PerceivedScene& s, const StepRecord& r, int step) {
    if (auto f = check_hold(line, s, r, step)) return f;
    switch (line.kind) {
      case PlanLine::Kind::grasp: return check_grasp(line, s, r, step);
      case PlanLine::Kind::move: note_move(line, s); return std::nullopt;
      case PlanLine::Kind::release: return check_release(s);
      case PlanLine::Kind::pull:
      case PlanLine::Kind::press: return check_articulation(line, s, r, step);
      default: return std::nullopt;
    }
  }
};

/// The instruction's goals checked against the final perceived scene; the unmet ones, in words.
struct GoalCheck {
  std::vector<std::string> unmet;
  std::vector<std::string> objects;  ///< the scene names the goals are about
  FailureCause first_cause = FailureCause::goal_unmet;
  bool parsed = true;
};

GoalCheck check_goals(const Task& task, const PerceptionReflectorOptions& o, const PerceivedScene& start,
                      const PerceivedScene& end, const std::vector<std::string>& labels, const std::set<std::string>& pressed,
                      const std::optional<EndEffectorState>& last_ee, Sight& sight, int begin, int frames,
                      bool start_seen = true) {
  GoalCheck out;
  auto goals = parse_instruction(task.description, labels);
  if (!goals) {
    out.parsed = false;
    return out;
  }
  const Relations rel{o};
  auto unmet = [&](std::string what, FailureCause c) {
    if (out.unmet.empty()) out.first_cause = c;
    out.unmet.push_back(std::move(what));
  };
  for (const auto& g : *goals) {
    // References ("the bowl to the left of the plate") mean what they meant when the task began.
    const auto x_name = resolve(g.object, start, labels);
    const PerceivedObject* x = x_name ? end.find(*x_name) : nullptr;
    const PerceivedObject* x0 = x_name ? start.find(*x_name) : nullptr;
    const std::string xn = x_name.value_or(g.object);
    if (x_name) out.objects.push_back(*x_name);
    if (auto t = resolve(g.target, start, labels)) out.objects.push_back(*t);
    switch (g.kind) {
      case InstructionGoal::Kind::place: {
        const auto y_name = resolve(g.target, start, labels);
        const PerceivedObject* y = y_name ? end.find(*y_name) : nullptr;
        if (!x || !y) {
          unmet("the camera does not see " + std::string(!x ? "the " + xn : "the " + g.target) + " at the end",
                FailureCause::placed_off_target);
        } else if (g.onto_table) {
          if (rel.on(*x, *y) || !rel.on_table(*x, end)) unmet("the " + xn + " is not on the table beside the " + *y_name, FailureCause::placed_off_target);
        } else if (!(g.inside ? rel.in(*x, *y) : rel.on(*x, *y))) {
          unmet("the " + xn + " is not " + (g.inside ? "in" : "on") + " the " + *y_name + " (the camera sees the " +
                    describe(*x) + " and the " + describe(*y) + ")",
                start_seen && x0 && (x->box.center() - x0->box.center()).norm() < 0.02 ? FailureCause::grasp_missed
                                                                           : FailureCause::placed_off_target);
        }
        break;
      }
      case InstructionGoal::Kind::pick_up:
        if (!(x && x0 && x->box.min.z() > x0->box.min.z() + 0.05) && !held(o, x, last_ee))
          unmet("the " + xn + " is not lifted", FailureCause::grasp_missed);
        break;
      case InstructionGoal::Kind::open:
      case InstructionGoal::Kind::close: {
        if (!x) {
          unmet("the camera does not see the " + xn, FailureCause::articulation);
          break;
        }
        // Closed drawers line up with the cabinet's other closed drawers; an open one sticks out.
        double closed_front = 1e9;
        for (const auto& other : end.objects)
          if (other.label != x->label && object_kind(other.label) == object_kind(x->label))
            closed_front = std::min(closed_front, other.box.max.x());
        const double out_by = closed_front < 1e8 ? x->box.max.x() - closed_front
                              : x0                ? x->box.max.x() - x0->box.max.x()
                                                  : 0.0;
        const bool open_now = out_by > 0.04;
        if (g.kind == InstructionGoal::Kind::open && !open_now)
          unmet("the " + xn + " is not open (it sticks out " + cm(out_by) + ")", FailureCause::articulation);
        if (g.kind == InstructionGoal::Kind::close && out_by > 0.015)
          unmet("the " + xn + " is not closed (it sticks out " + cm(out_by) + ")", FailureCause::articulation);
        break;
      }
      case InstructionGoal::Kind::press: {
        std::string owner = xn;
        if (owner.ends_with(" switch")) owner = owner.substr(0, owner.size() - 7);
        if (g.target == "on" || g.target == "off") {
          const auto lit = sight.lit(owner, begin, frames);
          if (!lit) unmet("the camera does not see the " + owner, FailureCause::articulation);
          else if (*lit != (g.target == "on")) unmet("the " + owner + " is still " + (*lit ? "on" : "off"), FailureCause::articulation);
        } else if (!pressed.count(xn)) {
          unmet("no press reached the " + xn, FailureCause::articulation);
        }
        break;
      }
      case InstructionGoal::Kind::push: {
        if (!x || !x0) {
          unmet("the camera does not see the " + xn, FailureCause::unknown);
          break;
        }
        // Towards the table's edge, or towards that side of the object it is pushed beside.
        const std::string& way = g.side.empty() ? g.target : g.side;
        const Eigen::Vector3d d = x->box.center() - x0->box.center();
        const double along = way == "front" ? d.x() : way == "back" ? -d.x() : way == "right" ? d.y() : -d.y();
        if (along < 0.05) unmet("the " + xn + " moved only " + cm(along) + " towards the " + way, FailureCause::articulation);
        break;
      }
    }
  }
  return out;
}


std::string joined(const std::vector<std::string>& v, const char* sep = "; ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

}  // namespace

Result<Reflection> PerceptionReflector::do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout,
                                                    const CallControl& /*control: no model calls*/) {
  if (options_.mode == PerceptionMode::last_frame) return reflect_on_last_frame(task, skill, rollout);
  Reflection out;
  const auto chunks = split_into_chunks(skill.plan, rollout.steps);
  auto terminal = detail::terminal_error_diagnosis(skill, rollout, chunks, options_.evidence_frames);
  Sight sight(rollout, options_.noise);
  if (!sight.any_perception()) {
    if (terminal) {
      out.diagnosis = *terminal;
      return out;
    }
    return make_error(ErrorCode::unsupported,
                      "PerceptionReflector needs frames with depth, instance masks and the camera pose; this rollout has " +
                          std::to_string(rollout.frames.size()) + " frames and none carries them");
  }
  auto diagnosed = [&](Diagnosis d) {
    out.diagnosis = std::move(d);
    return out;
  };
  // The objects a failing line names (and their neighbours) as seen at that
  // step: the object-property grounding the paper gives the repair, for
  // failures that ended on an error too.
  auto grounded = [&](Diagnosis d, const PerceivedScene& seen, const std::vector<std::string>& labels) {
    if (options_.mode != PerceptionMode::hierarchical || d.step_index < 0 ||
        d.step_index >= static_cast<int>(skill.plan.steps.size()))
      return d;
    const PlanLine line = parse_plan_line(skill.plan.steps[static_cast<std::size_t>(d.step_index)].instruction);
    std::vector<std::string> names;
    for (const auto& phrase : {line.object, line.target})
      if (auto n = resolve(phrase, seen, labels)) names.push_back(*n);
    d.objects = involved(seen, names, options_.near_distance);
    if (!names.empty())
      if (const auto* o = seen.find(names.front())) d.measured["object_height"] = o->box.extent().z();
    return d;
  };

  Walk w{skill, options_, sight, sight.labels()};
  w.track_hold = options_.mode == PerceptionMode::hierarchical;
  w.previous_scene = sight.starting();
  std::vector<std::string> summaries;
  for (const auto& chunk : chunks) {
    w.target.reset();
    w.relation = PlanLine::Relation::none;
    for (int s = chunk.first_step; s <= chunk.last_step; ++s) {
      if (terminal && s >= terminal->step_index) return diagnosed(grounded(*terminal, w.previous_scene, w.labels));
      const StepRecord* found = detail::record_of(rollout, s);
      if (!found) {
        Diagnosis d;
        d.step_index = s;
        d.chunk_index = chunk.index;
        d.explanation = "The rollout stopped before " + quoted_step(skill, s) + " ran.";
        return diagnosed(d);
      }
      const StepRecord& rec = *found;
      const PerceivedScene scene = sight.ending(rec.frame_begin, rec.frame_end);
      const PerceivedScene& seen = scene.frame >= 0 ? scene : w.previous_scene;  // a step without frames: as before it
      if (options_.mode == PerceptionMode::step_summaries)
        summaries.push_back("After " + quoted_step(skill, s) + ": " + describe_scene(to_scene_state(seen, rec.end_effector)));
      const PlanLine line = parse_plan_line(skill.plan.steps[static_cast<std::size_t>(s)].instruction);
      if (auto f = w.check(line, seen, rec, s)) {
        Diagnosis d;
        d.kind = f->kind;
        d.cause = f->cause;
        d.step_index = s;
        d.chunk_index = chunk_of_step(chunks, s);
        d.explanation = options_.mode == PerceptionMode::step_summaries
                            ? "First failed subgoal: " + quoted_step(skill, s) + ". " + f->why + " Scene: " + summaries.back()
                            : std::move(f->why);
        d.evidence_frames = sample_frames(rec.frame_begin, rec.frame_end, options_.evidence_frames);
        if (options_.mode == PerceptionMode::hierarchical) {  // object-property grounding (the paper's)
          d.expected = std::move(f->expected);
          d.observed = std::move(f->observed);
          d.measured = std::move(f->measured);
          std::vector<std::string> names;
          for (const auto& phrase : {line.object, line.target, w.holding.value_or(""), w.target.value_or("")})
            if (auto n = resolve(phrase, seen, w.labels)) names.push_back(*n);
          d.objects = involved(seen, names, options_.near_distance);
        }
        return diagnosed(d);
      }
      w.previous = &rec;
      if (scene.frame >= 0) w.previous_scene = scene;
    }
  }
  if (terminal) return diagnosed(*terminal);

  // Every chunk did its part: the plan-level logic check against the instruction.
  const int n = static_cast<int>(rollout.frames.size());
  const PerceivedScene end = sight.ending(0, n, 3);
  const std::optional<EndEffectorState> last_ee = rollout.steps.empty() ? std::nullopt : rollout.steps.back().end_effector;
  const GoalCheck goals = check_goals(task, options_, sight.starting(), end, w.labels, w.pressed, last_ee, sight, 0, n);
  Diagnosis d;
  d.kind = DiagnosisKind::logic_error;
  d.cause = FailureCause::goal_unmet;
  d.explanation = "Every chunk of the plan achieved what its lines describe, but the task '" + task.description + "' is not done" +
                  (!goals.parsed        ? std::string(".")
                   : goals.unmet.empty() ? std::string(", although the camera sees no unmet part of it.")
                                         : ": " + joined(goals.unmet) + ".") +
                  " The plan is missing or misordering steps.";
  d.objects = involved(end, goals.objects, options_.near_distance);
  d.expected = task.description;
  d.observed = goals.unmet.empty() ? std::string("no unmet part of the task in view") : joined(goals.unmet);
  const auto sampled = sample_frames(0, n, options_.frames);
  const auto take = std::min<std::size_t>(sampled.size(), static_cast<std::size_t>(options_.evidence_frames));
  d.evidence_frames.assign(sampled.end() - static_cast<long>(take), sampled.end());
  return diagnosed(d);
}

Result<Reflection> PerceptionReflector::reflect_on_last_frame(const Task& task, const Skill& skill, const Rollout& rollout) {
  Reflection out;
  const auto chunks = split_into_chunks(skill.plan, rollout.steps);
  if (auto e = detail::terminal_error_diagnosis(skill, rollout, chunks, options_.evidence_frames)) {
    out.diagnosis = *e;
    out.diagnosis.earlier_reflections = memory_.add(task.id, e->explanation);  // Reflexion remembers every failure
    return out;
  }
  Sight sight(rollout, options_.noise);
  const int n = static_cast<int>(rollout.frames.size());
  int last = n - 1;
  while (last >= 0 && !rollout.frames[static_cast<std::size_t>(last)].has_perception()) --last;
  if (last < 0)
    return make_error(ErrorCode::unsupported,
                      "PerceptionReflector (last frame) needs a final frame with depth, instance masks and the camera pose");
  // Reflexion sees only the last frame: the start is not compared, a missed detection is not filled in.
  PerceivedScene end;
  if (const PerceivedScene* s = sight.at(last)) end = *s;
  const std::optional<EndEffectorState> last_ee = rollout.steps.empty() ? std::nullopt : rollout.steps.back().end_effector;
  const GoalCheck goals =
      check_goals(task, options_, end, end, sight.labels(), {}, last_ee, sight, last, last + 1, /*start_seen=*/false);
  Diagnosis d;
  d.kind = DiagnosisKind::execution_failure;
  d.cause = goals.unmet.empty() ? FailureCause::unknown : goals.first_cause;
  const std::string now = "In the last frame " +
                          (goals.unmet.empty() ? std::string("nothing looks wrong, yet the task '") + task.description + "' failed"
                                               : joined(goals.unmet)) +
                          ".";
  d.explanation = now;
  d.earlier_reflections = memory_.add(task.id, now);
  d.evidence_frames = {last};
  out.diagnosis = std::move(d);
  return out;
}

}  // namespace vireskill::reflect
