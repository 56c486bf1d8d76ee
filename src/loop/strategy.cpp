#include "vireskill/loop/strategy.hpp"

#include <cinttypes>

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
  h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  std::uint64_t z = h;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
std::uint64_t hash_text(std::string_view s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}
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
