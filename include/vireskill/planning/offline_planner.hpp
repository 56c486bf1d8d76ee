#pragma once
// OfflinePlanner: a rule-based Planner that needs no model endpoint.
//
// It understands the instruction language of the built-in suite and anything
// composed from the same verbs and relations, writes VoxPoser-form plan lines
// and, for each line and each nested low-level query, the LMP program an LLM
// could have written (the sandboxed interpreter runs them). The choices that
// physics decides — grasp height, approach height, lift, transport speed,
// placement part and offset, release height, drawer pull, push overshoot —
// are written into the plan lines as numbers sampled from documented priors
// with the context's seed, so a first attempt can fail for a real physical
// reason, and a repair changes exactly the numbers the diagnosis points at.
//
// It never reads goal predicates or privileged state: objects are resolved
// at run time by the parse_query_obj programs from detections (e.g. which
// black bowl is "to the left of the plate").

#include <memory>
#include <string_view>
#include <string>

#include "vireskill/core/planner.hpp"
#include "vireskill/export.hpp"

namespace vireskill::planning {

/// A closed interval a choice is sampled from, uniformly.
struct Range {
  double lo = 0.0;
  double hi = 0.0;
};

/// The priors of the physical choices (see docs/planning.md for why these values).
struct OfflinePriors {
  Range grasp_height_percent{25, 75};      ///< grasp point, % of the object's height above its bottom
  Range approach_height_cm{6, 14};         ///< pre-grasp point above the object's top
  Range lift_height_cm{10, 22};            ///< straight lift after the grasp
  Range transport_speed_percent{40, 100};  ///< speed while carrying
  Range release_height_cm{1, 8};           ///< held object's bottom above the target's top when released
  Range placement_offset_cm{0, 5};         ///< horizontal offset of the placement from the target's centre
  /// "take X off Y", "put X to the right of Y": X is set down this far clear
  /// of Y (between their facing sides).
  Range set_down_distance_cm{2, 8};
  Range drawer_pull_cm{7, 16};             ///< how far a drawer is pulled
  Range drawer_close_gap_cm{0, 4};         ///< a closing drawer's handle stops this far in front of the closed ones
  Range press_height_cm{0, 3};             ///< the press aims this far above the top (the pads reach 2 cm lower)
  Range push_edge_distance_cm{4, 26};      ///< a push ends this far from the table's edge
};

struct OfflinePlannerConfig {
  OfflinePriors priors;
  /// Skill transfer: retrieved examples seed the choices of a fresh plan, and
  /// a replan adopts a successful example's numbers for the failing goal
  /// before its repair rules guess (numbers of a line for the same kind of
  /// object, and for placements the same kind of target).
  /// numbers of a successful line for the same kind of object are reused.
  bool transfer = true;
  /// Replans change one choice by this fraction of its prior's width.
  double repair_step = 0.35;
  /// A grasp the motion layer refused is raised at least this far above the
  /// object's bottom when the diagnosis gives the object's height (the
  /// fingertips reach below the grasp point).
  double grasp_clearance_cm = 1.2;
};

class VIRESKILL_EXPORT OfflinePlanner final : public Planner {
 public:
  static Result<std::unique_ptr<OfflinePlanner>> create(OfflinePlannerConfig config = {});
  [[nodiscard]] std::string name() const override { return "offline"; }
  [[nodiscard]] const OfflinePlannerConfig& config() const noexcept { return config_; }

 protected:
  Result<PlanResult> do_plan(const Task& task, const PlanContext& context) override;
  Result<PlanResult> do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                               const PlanContext& context) override;
  Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) override;

 private:
  explicit OfflinePlanner(OfflinePlannerConfig config) : config_(std::move(config)) {}
  OfflinePlannerConfig config_;
};

}  // namespace vireskill::planning
