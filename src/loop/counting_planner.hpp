#pragma once
// Private: a Planner that forwards to another and counts its invocations, so
// a study can report planner use per phase even for planners that make no
// model calls (evaluation must replay: its count must stay 0).

#include <atomic>

#include "vireskill/core/planner.hpp"

namespace vireskill::loop::detail {

class CountingPlanner final : public Planner {
 public:
  explicit CountingPlanner(Planner& inner) : inner_(inner) {}
  [[nodiscard]] std::string name() const override { return inner_.name(); }
  [[nodiscard]] std::string prompt_version() const override { return inner_.prompt_version(); }
  /// Invocations since the last take(), which resets the count.
  int take() { return calls_.exchange(0); }

 protected:
  Result<PlanResult> do_plan(const Task& task, const PlanContext& context) override {
    ++calls_;
    return inner_.plan(task, context);
  }
  Result<PlanResult> do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                               const PlanContext& context) override {
    ++calls_;
    return inner_.replan(task, failed, diagnosis, context);
  }
  Result<LmpResult> do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) override {
    ++calls_;
    return inner_.generate_lmp(kind, query, context);
  }

 private:
  Planner& inner_;
  std::atomic<int> calls_{0};
};

}  // namespace vireskill::loop::detail
