#include "vireskill/reflect/state_reflector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "reflect/reflect_support.hpp"
#include "vireskill/core/plan_line.hpp"
#include "vireskill/reflect/chunking.hpp"

namespace vireskill::reflect {

using detail::cm;
using detail::describe;
using detail::point;
using detail::quoted_step;

Result<std::unique_ptr<StateReflector>> StateReflector::create(StateReflectorOptions options) {
  if (!(options.on_tolerance >= 0.0) || !(options.near_distance >= 0.0) || options.evidence_frames < 0)
    return make_error(ErrorCode::invalid_argument,
                      "StateReflectorOptions: on_tolerance and near_distance must be >= 0, evidence_frames >= 0");
  return std::unique_ptr<StateReflector>(new StateReflector(options));
}

namespace {

/// A failed check: what the diagnosis says about the step it failed at.
struct Finding {
  DiagnosisKind kind;
  std::string why;
  FailureCause cause;
};

/// What the walk over the plan knows so far, and what the rules need.
struct Walk {
  const Skill& skill;
  const StateReflectorOptions& options;
  std::map<int, const StepRecord*> record_of;
  std::optional<std::string> holding;  ///< what the plan expects to be held now
  std::optional<std::string> target;   ///< where the current chunk carries it
  PlanLine::Relation relation = PlanLine::Relation::none;
};

// Between a grasp and its release the object must stay in the gripper,
// whatever the step (a move, a lift, back to default pose).
std::optional<Finding> check_hold(const Walk& w, const PlanLine& line, const SceneState& st, int s) {
  const bool keeps_hold = line.kind != PlanLine::Kind::grasp && line.kind != PlanLine::Kind::release;
  if (!keeps_hold || !w.holding || st.held == w.holding) return std::nullopt;
  const auto* obj = st.find(*w.holding);
  return Finding{DiagnosisKind::execution_failure,
                 "The " + *w.holding + " slipped out of the gripper during " + quoted_step(w.skill, s) + "." +
                     (obj ? " It is now at " + point(obj->aabb.center()) + "." : std::string()),
                 FailureCause::slipped};
}

// A grasp names an object in the scene, happens with an empty gripper, and holds it.
std::optional<Finding> check_grasp(Walk& w, const PlanLine& line, const SceneState& st, int s) {
  auto x = resolve_object(line.object, st);
  if (!x)
    return Finding{DiagnosisKind::logic_error,
                   "The " + quoted_step(w.skill, s) + " names '" + line.object + "', which is not in the scene.",
                   FailureCause::goal_unmet};
  if (w.holding && *w.holding != *x)
    return Finding{DiagnosisKind::logic_error,
                   "The " + quoted_step(w.skill, s) + " grasps the " + *x + " while the " + *w.holding +
                       " is still held: the gripper must be opened first.",
                   FailureCause::not_released};
  if (st.held != x) {
    const auto* obj = st.find(*x);
    const Eigen::Vector3d ee = st.end_effector.pose.position;
    std::string why = "The grasp of the " + *x + " failed: after " + quoted_step(w.skill, s) + " the gripper holds " +
                      (st.held ? "the " + *st.held : std::string("nothing")) + ".";
    if (obj)
      why += " The " + describe(*obj) + "; the gripper closed at " + point(ee) + ", " +
             cm((ee - obj->aabb.center()).norm()) + " from its centre and " + cm(ee.z() - obj->aabb.min.z()) +
             " above its bottom.";
    return Finding{DiagnosisKind::execution_failure, why, FailureCause::grasp_missed};
  }
  w.holding = x;
  return std::nullopt;
}

// A move sets where the held object is going (checked at its release).
void note_move(Walk& w, const PlanLine& line, const SceneState& st) {
  if (auto y = resolve_object(line.target, st)) {
    w.target = y;
    w.relation = line.relation;
  } else if (line.target == "table") {
    w.target = "table";
    w.relation = PlanLine::Relation::on;
  } else if (!line.target.empty()) {
    w.target.reset();  // somewhere the state cannot check: no stale target
  }
}

// On the table: resting as low as the lowest object in the scene.
std::optional<Finding> check_on_table(const Walk& w, const SceneState& st) {
  const auto* x = st.find(*w.holding);
  double table_top = x ? x->aabb.min.z() : 0.0;
  for (const auto& o : st.objects) table_top = std::min(table_top, o.aabb.min.z());
  if (!x || x->aabb.min.z() <= table_top + w.options.on_tolerance) return std::nullopt;
  return Finding{DiagnosisKind::execution_failure,
                 "The " + *w.holding + " was released but is not on the table: its bottom is at z = " +
                     cm(x->aabb.min.z()) + ", " + cm(x->aabb.min.z() - table_top) +
                     " above the table; it rests on something. The " + describe(*x) + ".",
                 FailureCause::placed_off_target};
}

// On / in / next to the move's target, from the two boxes.
std::optional<Finding> check_placement(const Walk& w, const SceneState& st) {
  const auto* x = st.find(*w.holding);
  const auto* y = st.find(*w.target);
  if (!x || !y) return std::nullopt;
  const Eigen::Vector3d xc = x->aabb.center(), yc = y->aabb.center();
  const bool over = xc.x() >= y->aabb.min.x() && xc.x() <= y->aabb.max.x() && xc.y() >= y->aabb.min.y() &&
                    xc.y() <= y->aabb.max.y();
  bool met = true;
  std::string expected;
  const double tol = w.options.on_tolerance;
  if (w.relation == PlanLine::Relation::on) {
    met = over && std::abs(x->aabb.min.z() - y->aabb.max.z()) <= tol;
    expected = "on";
  } else if (w.relation == PlanLine::Relation::in) {
    met = over && x->aabb.min.z() >= y->aabb.min.z() - tol && x->aabb.min.z() < y->aabb.max.z();
    expected = "in";
  } else if (w.relation == PlanLine::Relation::near) {
    met = (xc - yc).head<2>().norm() <= w.options.near_distance;
    expected = "next to";
  }
  if (met) return std::nullopt;
  const Eigen::Vector3d off = xc - yc;
  return Finding{DiagnosisKind::execution_failure,
                 "The " + *w.holding + " was released but is not " + expected + " the " + *w.target +
                     ": its centre is " + cm(off.x()) + " (x) and " + cm(off.y()) + " (y) from the " + *w.target +
                     "'s centre, and its bottom is at z = " + cm(x->aabb.min.z()) + ". The " + describe(*y) +
                     "; its top is at z = " + cm(y->aabb.max.z()) + ". The " + describe(*x) + ".",
                 FailureCause::placed_off_target};
}

std::optional<Finding> check_release(Walk& w, const SceneState& st) {
  std::optional<Finding> f;
  if (w.holding && w.target) f = *w.target == "table" ? check_on_table(w, st) : check_placement(w, st);
  w.holding.reset();
  return f;
}

// An articulated part must move: compare its joint with the step before.
std::optional<Finding> check_articulation(const Walk& w, const PlanLine& line, const SceneState& st, int s) {
  auto x = resolve_object(line.object, st);
  const StepRecord* before = s > 0 && w.record_of.count(s - 1) ? w.record_of.at(s - 1) : nullptr;
  if (!x || !before || !before->end_state) return std::nullopt;
  auto now = st.joints.find(*x);
  auto then = before->end_state->joints.find(*x);
  if (now == st.joints.end() || then == before->end_state->joints.end()) return std::nullopt;
  const double moved = now->second - then->second;
  const bool pull = line.kind == PlanLine::Kind::pull;
  const double asked = pull ? 0.01 * line.offset_cm : 0.0;
  char b[256];
  if (pull && moved < 0.6 * asked) {
    std::snprintf(b, sizeof b, "The %s moved out only %.1f cm of the %.0f cm asked in %s; it is now out %.1f cm.",
                  x->c_str(), 100 * moved, line.offset_cm, quoted_step(w.skill, s).c_str(), 100 * now->second);
    return Finding{DiagnosisKind::execution_failure, b, FailureCause::articulation};
  }
  if (!pull && std::abs(moved) < 1e-3) {
    std::snprintf(b, sizeof b, "The %s did not move during %s (its joint stayed at %.3f): the press did not reach it.",
                  x->c_str(), quoted_step(w.skill, s).c_str(), now->second);
    return Finding{DiagnosisKind::execution_failure, b, FailureCause::articulation};
  }
  return std::nullopt;
}

/// The rules for one executed step, in order.
std::optional<Finding> check_step(Walk& w, const PlanLine& line, const SceneState& st, int s) {
  if (auto f = check_hold(w, line, st, s)) return f;
  switch (line.kind) {
    case PlanLine::Kind::grasp: return check_grasp(w, line, st, s);
    case PlanLine::Kind::move: note_move(w, line, st); return std::nullopt;
    case PlanLine::Kind::release: return check_release(w, st);
    case PlanLine::Kind::pull:
    case PlanLine::Kind::press: return check_articulation(w, line, st, s);
    default: return std::nullopt;
  }
}

/// Every chunk did what its lines say, yet the task failed: the plan's logic.
Diagnosis logic_error(const Task& task, const SceneState* last_state) {
  Diagnosis d;
  d.kind = DiagnosisKind::logic_error;
  d.cause = FailureCause::goal_unmet;
  d.chunk_index = -1;
  d.step_index = -1;
  std::string unmet;
  if (last_state)
    for (const auto& [pred, holds] : last_state->predicates)
      if (!holds) unmet += (unmet.empty() ? "" : ", ") + pred;
  d.explanation = "Every chunk of the plan achieved what its lines describe, but the task '" + task.description +
                  "' is not done" + (unmet.empty() ? std::string(".") : ": these goal parts do not hold: " + unmet + ".") +
                  " The plan is missing or misordering steps.";
  return d;
}

}  // namespace

Result<Reflection> StateReflector::do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout,
                                              const CallControl& /*control: no model calls*/) {
  Reflection out;
  const auto chunks = split_into_chunks(skill.plan, rollout.steps);
  Walk w{skill, options_, {}, std::nullopt, std::nullopt, PlanLine::Relation::none};
  for (const auto& r : rollout.steps) w.record_of[r.step_index] = &r;
  auto evidence = [&](const StepRecord& r) { return sample_frames(r.frame_begin, r.frame_end, options_.evidence_frames); };

  // 1. The rollout ended on an error. The error is the diagnosis unless a
  // step before it already failed (the walk below finds that first): a bowl
  // that slipped during the lift makes the next carry's motion refused, and
  // repairing that carry would not help.
  auto terminal = detail::terminal_error_diagnosis(skill, rollout, chunks, options_.evidence_frames);
  auto diagnosed = [&](Diagnosis d) {
    out.diagnosis = std::move(d);
    return out;
  };

  // 2-4. Walk the chunks and check each step's expected effect, up to the error's step.
  const SceneState* last_state = nullptr;
  for (const auto& chunk : chunks) {
    w.target.reset();
    w.relation = PlanLine::Relation::none;
    for (int s = chunk.first_step; s <= chunk.last_step; ++s) {
      if (terminal && s >= terminal->step_index) return diagnosed(*terminal);
      auto it = w.record_of.find(s);
      if (it == w.record_of.end()) {
        Diagnosis d;
        d.kind = DiagnosisKind::execution_failure;
        d.step_index = s;
        d.chunk_index = chunk.index;
        d.explanation = "The rollout stopped before " + quoted_step(skill, s) + " ran.";
        return diagnosed(d);
      }
      const StepRecord& rec = *it->second;
      if (!rec.end_state && terminal) return diagnosed(*terminal);  // nothing to check the earlier steps with
      if (!rec.end_state)
        return make_error(ErrorCode::unsupported,
                          "StateReflector needs each step's end state; this environment gives no privileged state()");
      last_state = &*rec.end_state;
      const PlanLine line = parse_plan_line(skill.plan.steps[static_cast<std::size_t>(s)].instruction);
      if (auto f = check_step(w, line, *rec.end_state, s)) {
        Diagnosis d;
        d.kind = f->kind;
        d.cause = f->cause;
        d.step_index = rec.step_index;
        d.chunk_index = chunk_of_step(chunks, rec.step_index);
        d.explanation = std::move(f->why);
        d.evidence_frames = evidence(rec);
        return diagnosed(d);
      }
    }
  }
  if (terminal) return diagnosed(*terminal);  // an error outside the steps (step_index -1)

  // 5. A logic error.
  Diagnosis d = logic_error(task, last_state);
  if (!rollout.steps.empty()) d.evidence_frames = evidence(rollout.steps.back());
  return diagnosed(d);
}

}  // namespace vireskill::reflect
