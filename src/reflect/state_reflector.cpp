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

Result<Reflection> StateReflector::do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout,
                                              const CallControl& /*control: no model calls*/) {
  Reflection out;
  Diagnosis& d = out.diagnosis;
  const auto chunks = split_into_chunks(skill.plan, rollout.steps);
  std::map<int, const StepRecord*> record_of;
  for (const auto& r : rollout.steps) record_of[r.step_index] = &r;

  auto evidence = [&](const StepRecord& r) { return sample_frames(r.frame_begin, r.frame_end, options_.evidence_frames); };
  auto fail_at = [&](DiagnosisKind kind, const StepRecord& r, std::string why, FailureCause cause) {
    d.kind = kind;
    d.cause = cause;
    d.step_index = r.step_index;
    d.chunk_index = chunk_of_step(chunks, r.step_index);
    d.explanation = std::move(why);
    d.evidence_frames = evidence(r);
    return out;
  };

  // 1. The rollout ended on an error. The error is the diagnosis unless a
  // step before it already failed (the walk below finds that first): a bowl
  // that slipped during the lift makes the next carry's motion refused, and
  // repairing that carry would not help.
  auto terminal = detail::terminal_error_diagnosis(skill, rollout, chunks, options_.evidence_frames);
  auto error_step = [&]() {
    d = std::move(*terminal);
    return out;
  };

  // 2-4. Walk the chunks and check each step's expected effect, up to the error's step.
  std::optional<std::string> holding;  // what the plan expects to be held now
  const SceneState* last_state = nullptr;
  for (const auto& chunk : chunks) {
    std::optional<std::string> target;
    PlanLine::Relation relation = PlanLine::Relation::none;
    for (int s = chunk.first_step; s <= chunk.last_step; ++s) {
      if (terminal && s >= terminal->step_index) return error_step();
      auto it = record_of.find(s);
      if (it == record_of.end()) {
        d.kind = DiagnosisKind::execution_failure;
        d.step_index = s;
        d.chunk_index = chunk.index;
        d.explanation = "The rollout stopped before " + quoted_step(skill, s) + " ran.";
        return out;
      }
      const StepRecord& rec = *it->second;
      if (!rec.end_state && terminal) return error_step();  // nothing to check the earlier steps with
      if (!rec.end_state)
        return make_error(ErrorCode::unsupported,
                          "StateReflector needs each step's end state; this environment gives no privileged state()");
      const SceneState& st = *rec.end_state;
      last_state = &st;
      const PlanLine line = parse_plan_line(skill.plan.steps[static_cast<std::size_t>(s)].instruction);

      // Between a grasp and its release the object must stay in the gripper,
      // whatever the step (a move, a lift, back to default pose).
      const bool keeps_hold = line.kind != PlanLine::Kind::grasp && line.kind != PlanLine::Kind::release;
      if (keeps_hold && holding && st.held != holding) {
        const auto* obj = st.find(*holding);
        return fail_at(DiagnosisKind::execution_failure, rec,
                       "The " + *holding + " slipped out of the gripper during " + quoted_step(skill, s) + "." +
                           (obj ? " It is now at " + point(obj->aabb.center()) + "." : std::string()),
                       FailureCause::slipped);
      }

      switch (line.kind) {
        case PlanLine::Kind::grasp: {
          auto x = resolve_object(line.object, st);
          if (!x)
            return fail_at(DiagnosisKind::logic_error, rec,
                           "The " + quoted_step(skill, s) + " names '" + line.object + "', which is not in the scene.",
                           FailureCause::goal_unmet);
          if (holding && *holding != *x)
            return fail_at(DiagnosisKind::logic_error, rec,
                           "The " + quoted_step(skill, s) + " grasps the " + *x + " while the " + *holding +
                               " is still held: the gripper must be opened first.",
                           FailureCause::not_released);
          if (st.held != x) {
            const auto* obj = st.find(*x);
            const Eigen::Vector3d ee = st.end_effector.pose.position;
            std::string why = "The grasp of the " + *x + " failed: after " + quoted_step(skill, s) + " the gripper holds " +
                              (st.held ? "the " + *st.held : std::string("nothing")) + ".";
            if (obj) {
              why += " The " + describe(*obj) + "; the gripper closed at " + point(ee) + ", " +
                     cm((ee - obj->aabb.center()).norm()) + " from its centre and " +
                     cm(ee.z() - obj->aabb.min.z()) + " above its bottom.";
            }
            return fail_at(DiagnosisKind::execution_failure, rec, why, FailureCause::grasp_missed);
          }
          holding = x;
          break;
        }
        case PlanLine::Kind::move: {
          if (auto y = resolve_object(line.target, st)) {
            target = y;
            relation = line.relation;
          } else if (line.target == "table") {
            target = "table";
            relation = PlanLine::Relation::on;
          } else if (!line.target.empty()) {
            target.reset();  // somewhere the state cannot check: no stale target
          }
          break;
        }
        case PlanLine::Kind::release: {
          if (holding && target && *target == "table") {
            // On the table: resting as low as the lowest object in the scene.
            const auto* x = st.find(*holding);
            double table_top = x ? x->aabb.min.z() : 0.0;
            for (const auto& o : st.objects) table_top = std::min(table_top, o.aabb.min.z());
            if (x && x->aabb.min.z() > table_top + options_.on_tolerance)
              return fail_at(DiagnosisKind::execution_failure, rec,
                             "The " + *holding + " was released but is not on the table: its bottom is at z = " +
                                 cm(x->aabb.min.z()) + ", " + cm(x->aabb.min.z() - table_top) +
                                 " above the table; it rests on something. The " + describe(*x) + ".",
                             FailureCause::placed_off_target);
          } else if (holding && target) {
            const auto* x = st.find(*holding);
            const auto* y = st.find(*target);
            if (x && y) {
              const Eigen::Vector3d xc = x->aabb.center(), yc = y->aabb.center();
              const bool over = xc.x() >= y->aabb.min.x() && xc.x() <= y->aabb.max.x() &&
                                xc.y() >= y->aabb.min.y() && xc.y() <= y->aabb.max.y();
              bool met = true;
              std::string expected;
              if (relation == PlanLine::Relation::on) {
                met = over && std::abs(x->aabb.min.z() - y->aabb.max.z()) <= options_.on_tolerance;
                expected = "on";
              } else if (relation == PlanLine::Relation::in) {
                met = over && x->aabb.min.z() >= y->aabb.min.z() - options_.on_tolerance &&
                      x->aabb.min.z() < y->aabb.max.z();
                expected = "in";
              } else if (relation == PlanLine::Relation::near) {
                met = (xc - yc).head<2>().norm() <= options_.near_distance;
                expected = "next to";
              }
              if (!met) {
                const Eigen::Vector3d off = xc - yc;
                return fail_at(DiagnosisKind::execution_failure, rec,
                               "The " + *holding + " was released but is not " + expected + " the " + *target +
                                   ": its centre is " + cm(off.x()) + " (x) and " + cm(off.y()) +
                                   " (y) from the " + *target + "'s centre, and its bottom is at z = " +
                                   cm(x->aabb.min.z()) + ". The " + describe(*y) + "; its top is at z = " +
                                   cm(y->aabb.max.z()) + ". The " + describe(*x) + ".",
                               FailureCause::placed_off_target);
              }
            }
          }
          holding.reset();
          break;
        }
        case PlanLine::Kind::pull:
        case PlanLine::Kind::press: {
          // An articulated part must move: compare its joint with the step before.
          auto x = resolve_object(line.object, st);
          const StepRecord* before = s > 0 && record_of.count(s - 1) ? record_of.at(s - 1) : nullptr;
          if (!x || !before || !before->end_state) break;
          auto now = st.joints.find(*x);
          auto then = before->end_state->joints.find(*x);
          if (now == st.joints.end() || then == before->end_state->joints.end()) break;
          const double moved = now->second - then->second;
          const bool pull = line.kind == PlanLine::Kind::pull;
          const double asked = pull ? 0.01 * line.offset_cm : 0.0;
          char b[256];
          if (pull && moved < 0.6 * asked) {
            std::snprintf(b, sizeof b, "The %s moved out only %.1f cm of the %.0f cm asked in %s; it is now out %.1f cm.",
                          x->c_str(), 100 * moved, line.offset_cm, quoted_step(skill, s).c_str(), 100 * now->second);
            return fail_at(DiagnosisKind::execution_failure, rec, b, FailureCause::articulation);
          }
          if (!pull && std::abs(moved) < 1e-3) {
            std::snprintf(b, sizeof b, "The %s did not move during %s (its joint stayed at %.3f): the press did not reach it.",
                          x->c_str(), quoted_step(skill, s).c_str(), now->second);
            return fail_at(DiagnosisKind::execution_failure, rec, b, FailureCause::articulation);
          }
          break;
        }
        default:
          break;
      }
    }
  }

  if (terminal) return error_step();  // an error outside the steps (step_index -1)

  // 5. Every chunk did what its lines say, yet the task failed: a logic error.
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
  if (!rollout.steps.empty()) d.evidence_frames = evidence(rollout.steps.back());
  return out;
}

}  // namespace vireskill::reflect
