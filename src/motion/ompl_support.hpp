#pragma once
// Private: what the motion module's OMPL planners share — OMPL's console
// output routed to the library's log once per process, and per-planner
// seeding (never the process-wide ompl::RNG::setSeed), so a plan is the same
// for the same seed in any thread.

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/datastructures/NearestNeighborsLinear.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/util/Console.h>

#include <cstdint>
#include <mutex>
#include <string>

#include "vireskill/core/encoding.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill::motion_detail {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// --- OMPL's console output goes to the library log sink, once per process. ---
class OmplLogBridge final : public ompl::msg::OutputHandler {
 public:
  void log(const std::string& text, ompl::msg::LogLevel level, const char* /*filename*/, int /*line*/) override {
    LogLevel l = LogLevel::debug;
    switch (level) {
      case ompl::msg::LOG_ERROR: l = LogLevel::error; break;
      case ompl::msg::LOG_WARN: l = LogLevel::warning; break;
      case ompl::msg::LOG_INFO: l = LogLevel::info; break;
      default: l = LogLevel::debug; break;
    }
    vireskill::log(l, "motion.ompl", text);
  }
};

inline void route_ompl_output_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    static OmplLogBridge bridge;
    ompl::msg::useOutputHandler(&bridge);
    // OMPL formats its info chatter eagerly; only warnings and errors are worth that.
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  });
}

// --- per-planner seeding (never the process-wide ompl::RNG::setSeed) ---
inline std::uint_fast32_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  // splitmix64: distinct, well-spread seeds for each segment and component.
  return static_cast<std::uint_fast32_t>(splitmix64_mix(seed + kSplitmix64Gamma * (stream + 1)) & 0xFFFFFFFFULL);
}

template <class Base>
class SeededSampler final : public Base {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed) : Base(space) { this->rng_.setLocalSeed(seed); }
};

template <class Planner>
class SeededPlanner final : public Planner {
 public:
  SeededPlanner(const ob::SpaceInformationPtr& si, std::uint_fast32_t seed) : Planner(si) {
    this->rng_.setLocalSeed(seed);
    // GNAT (OMPL's default) picks pivots with an unseeded generator; exact search is deterministic.
    this->template setNearestNeighbors<ompl::NearestNeighborsLinear>();
  }
};

class SeededSimplifier final : public og::PathSimplifier {
 public:
  SeededSimplifier(const ob::SpaceInformationPtr& si, std::uint_fast32_t seed) : PathSimplifier(si) {
    rng_.setLocalSeed(seed);
  }
};

}  // namespace vireskill::motion_detail
