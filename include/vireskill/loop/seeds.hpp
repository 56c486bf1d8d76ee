#pragma once
// Seeds of the stochastic factor xi. Training and evaluation seeds come from
// disjoint halves of the 64-bit space (top bit 0 / 1), so no evaluation trial
// ever replays a training scene. Each seed depends only on (base seed, task,
// purpose, index): never on thread scheduling or task order.

#include <cstdint>
#include <string_view>

#include "vireskill/export.hpp"

namespace vireskill::loop {

/// The environment seed of training iteration `iteration` (1-based, global).
[[nodiscard]] VIRESKILL_EXPORT std::uint64_t training_seed(std::uint64_t base, std::string_view task, int iteration);
/// The environment seed of evaluation trial `trial` (1-based).
[[nodiscard]] VIRESKILL_EXPORT std::uint64_t evaluation_seed(std::uint64_t base, std::string_view task, int trial);
/// The planner's sampling seed for a round's n-th plan (attempt 0 = the first).
[[nodiscard]] VIRESKILL_EXPORT std::uint64_t planner_seed(std::uint64_t base, std::string_view task, int round,
                                                         int attempt);

}  // namespace vireskill::loop
