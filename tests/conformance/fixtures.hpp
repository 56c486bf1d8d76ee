#pragma once
// Implementations each conformance suite runs over. When a real
// implementation lands, add its fixture to the list here: the same suite then
// checks it against the same contract.

#include <memory>
#include <tuple>

#include "vireskill/testing/testing.hpp"

namespace conformance {

struct InMemoryStoreFixture {
  static constexpr const char* name = "InMemorySkillStore";
  std::unique_ptr<vireskill::SkillStore> make() { return std::make_unique<vireskill::testing::InMemorySkillStore>(); }
};
using SkillStoreFixtures = std::tuple<InMemoryStoreFixture>;

struct ScriptedModelFixture {
  static constexpr const char* name = "ScriptedModel";
  // A model that answers "pong" to "ping" and echoes nothing else.
  std::unique_ptr<vireskill::LanguageModel> make() {
    auto m = std::make_unique<vireskill::testing::ScriptedModel>();
    m->when_contains("ping", "pong").otherwise("unmatched");
    return m;
  }
};
using LanguageModelFixtures = std::tuple<ScriptedModelFixture>;

}  // namespace conformance
