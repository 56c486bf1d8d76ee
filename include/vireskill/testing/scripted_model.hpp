#pragma once
// ScriptedModel: a LanguageModel that answers from a script. Rules are tried
// in the order they were added; the first whose matcher accepts the request
// answers. Every request is recorded. Thread-safe; never sleeps.
//
//   ScriptedModel model;
//   model.when_contains("# Query: grasp", "movable = parse_query_obj('gripper')\n...")
//        .otherwise("# done");

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vireskill/core/language_model.hpp"

namespace vireskill::testing {

class VIRESKILL_EXPORT ScriptedModel final : public LanguageModel {
 public:
  using Matcher = std::function<bool(const ChatRequest&)>;

  ScriptedModel();
  ~ScriptedModel() override;

  /// Answers with `replies` in turn (the last one repeats) whenever `matcher` accepts.
  ScriptedModel& when(Matcher matcher, std::vector<std::string> replies);
  /// Matches when any message's text contains `needle`.
  ScriptedModel& when_contains(std::string needle, std::string reply);
  ScriptedModel& when_contains(std::string needle, std::vector<std::string> replies);
  /// Fails with `error` whenever `matcher` accepts.
  ScriptedModel& fail_when(Matcher matcher, Error error);
  /// The reply when no rule matches. Without one, an unmatched request is a
  /// bad_response error naming the request's phase.
  ScriptedModel& otherwise(std::string reply);

  [[nodiscard]] std::vector<ChatRequest> requests() const;
  [[nodiscard]] int call_count() const;
  /// Calls whose phase equals `phase`.
  [[nodiscard]] int call_count(std::string_view phase) const;
  void clear_requests();
  [[nodiscard]] std::string name() const override { return "scripted"; }

  /// True when any message's text contains `needle`.
  [[nodiscard]] static bool contains(const ChatRequest& request, std::string_view needle);

 protected:
  Result<Completion> do_complete(const ChatRequest& request) override;

 private:
  struct Rule {
    Matcher matcher;
    std::vector<std::string> replies;
    std::optional<Error> error;
    std::size_t used = 0;
  };
  struct State;  // the rules, the fallback and the requests seen, under a lock
  std::unique_ptr<State> state_;
  std::vector<ChatRequest> requests_;
};

}  // namespace vireskill::testing
