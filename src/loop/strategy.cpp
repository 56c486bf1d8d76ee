#include "vireskill/loop/strategy.hpp"

#include <cinttypes>

#include "vireskill/core/encoding.hpp"
#include "vireskill/loop/seeds.hpp"

namespace vireskill::loop {

const std::vector<std::string>& known_strategy_names() {
  static const std::vector<std::string> names{"voxposer", "retry", "reflexion", "reflect", "vireskill",
                                              "vireskill-no-transfer"};
  return names;
}

Result<void> validate(const Strategy& s) {
  if (s.name.empty()) return make_error(ErrorCode::invalid_argument, "strategy has no name");
  if (s.on_failure == FailureResponse::reflect_and_replan && !s.reflector)
    return make_error(ErrorCode::invalid_argument, "strategy '" + s.name + "' replans from reflection but has no reflector");
  return ok();
}

namespace {
std::uint64_t mix(std::uint64_t h, std::uint64_t v) {
  // splitmix64 finaliser over a running combination
  return splitmix64_mix(h ^ (v + kSplitmix64Gamma + (h << 6) + (h >> 2)));
}
// FNV-1a from a basis a digit short of FNV's own (1469598103934665603, not
// 14695981039346656037): every seeded result and measured baseline derives
// from these seeds, so the basis stays as it was first written.
constexpr std::uint64_t kSeedHashBasis = 1469598103934665603ULL;
std::uint64_t hash_text(std::string_view s) { return fnv1a64(s, kSeedHashBasis); }
constexpr std::uint64_t kTopBit = 1ULL << 63;
}  // namespace

std::uint64_t training_seed(std::uint64_t base, std::string_view task, int iteration) {
  return mix(mix(mix(base, hash_text(task)), 0x7261696eULL), static_cast<std::uint64_t>(iteration)) & ~kTopBit;
}

std::uint64_t evaluation_seed(std::uint64_t base, std::string_view task, int trial) {
  return mix(mix(mix(base, hash_text(task)), 0x6576616cULL), static_cast<std::uint64_t>(trial)) | kTopBit;
}

std::uint64_t planner_seed(std::uint64_t base, std::string_view task, int round, int attempt) {
  return mix(mix(mix(mix(base, hash_text(task)), 0x706c616eULL), static_cast<std::uint64_t>(round)),
             static_cast<std::uint64_t>(attempt));
}

}  // namespace vireskill::loop
