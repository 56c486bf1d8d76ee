// LanguageModel conformance: the checks every implementation inherits from
// LanguageModel::complete(), and the shape of a good completion.
#include <catch2/catch.hpp>
#include <cmath>

#include "conformance/fixtures.hpp"

using namespace vireskill;

namespace {
ChatRequest ping() {
  ChatRequest r;
  r.messages = {{"system", "You answer pings."}, {"user", "ping"}};
  r.phase = "test";
  return r;
}
}  // namespace

TEMPLATE_LIST_TEST_CASE("LanguageModel: a valid request completes", "[conformance][language_model]",
                        conformance::LanguageModelFixtures) {
  TestType fx;
  auto model = fx.make();
  auto c = model->complete(ping());
  REQUIRE(c.ok());
  CHECK(c->text == "pong");
  CHECK(c->prompt_tokens >= 0);
  CHECK(c->completion_tokens >= 0);
  CHECK_FALSE(model->name().empty());
}

TEMPLATE_LIST_TEST_CASE("LanguageModel: invalid requests never reach the implementation",
                        "[conformance][language_model]", conformance::LanguageModelFixtures) {
  TestType fx;
  auto model = fx.make();
  ChatRequest empty;
  CHECK(model->complete(empty).error().code == ErrorCode::invalid_argument);
  auto bad_role = ping();
  bad_role.messages[0].role = "robot";
  CHECK(model->complete(bad_role).error().code == ErrorCode::invalid_argument);
  auto nan_temp = ping();
  nan_temp.temperature = std::nan("");
  CHECK(model->complete(nan_temp).error().code == ErrorCode::invalid_argument);
  auto zero_tokens = ping();
  zero_tokens.max_tokens = 0;
  CHECK(model->complete(zero_tokens).error().code == ErrorCode::invalid_argument);
  auto bad_image = ping();
  bad_image.messages[1].images.push_back(Image{"image/gif", {1, 2, 3}});
  CHECK(model->complete(bad_image).error().code == ErrorCode::invalid_argument);
  auto unnamed_schema = ping();
  unnamed_schema.response_format = ResponseSchema{"", "{}"};
  CHECK(model->complete(unnamed_schema).error().code == ErrorCode::invalid_argument);
}

TEMPLATE_LIST_TEST_CASE("LanguageModel: a cancelled or expired call does not start",
                        "[conformance][language_model]", conformance::LanguageModelFixtures) {
  TestType fx;
  auto model = fx.make();
  std::stop_source src;
  src.request_stop();
  auto r = ping();
  r.control.stop = src.get_token();
  CHECK(model->complete(r).error().code == ErrorCode::cancelled);
  auto late = ping();
  late.control = CallControl{}.within(std::chrono::milliseconds(-1));
  CHECK(model->complete(late).error().code == ErrorCode::deadline_exceeded);
}
