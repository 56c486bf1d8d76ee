// vsk_language_model: a host's model behind the C++ LanguageModel interface.
#include "capi/src/json_forms.hpp"
#include "vireskill/core/encoding.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/models/openai_client.hpp"
#include "vireskill/planning/llm_planner.hpp"

namespace vireskill::capi {
namespace {

json request_value(const ChatRequest& r) {
  json messages = json::array();
  for (const auto& m : r.messages) {
    json images = json::array();
    for (const auto& img : m.images) images.push_back({{"mime_type", img.mime_type}, {"base64", base64_encode(img.bytes)}});
    messages.push_back({{"role", m.role}, {"content", m.content}, {"images", images}});
  }
  json j = {{"messages", messages}, {"model", r.model}, {"temperature", r.temperature}, {"max_tokens", r.max_tokens},
            {"stop", r.stop}, {"phase", r.phase}};
  j["seed"] = r.seed ? json(*r.seed) : json(nullptr);
  j["response_format"] = r.response_format
                             ? json{{"name", r.response_format->name}, {"schema", r.response_format->schema_json}}
                             : json(nullptr);
  return j;
}

class HostModel final : public LanguageModel {
 public:
  explicit HostModel(const vsk_language_model_vtable& v)
      : v_(v), name_(v.name && *v.name ? v.name : "host-model") {}
  ~HostModel() override {
    if (v_.destroy) v_.destroy(v_.user_data);
  }
  [[nodiscard]] std::string name() const override { return name_; }

 protected:
  Result<Completion> do_complete(const ChatRequest& request) override {
    const std::string text = dump(request_value(request));
    const char* reply = nullptr;
    const auto t0 = Clock::now();
    if (int rc = v_.complete(v_.user_data, text.c_str(), &reply))
      return host_failure("host model '" + name_ + "'", rc, v_.last_error ? v_.last_error(v_.user_data) : nullptr);
    if (!reply) return make_error(ErrorCode::user, "host model '" + name_ + "' returned no reply");
    auto j = jd::parse(reply);
    if (!j) return make_error(ErrorCode::bad_response, "host model '" + name_ + "': " + j.error().message);
    auto c = jd::read([&]() -> Result<Completion> {
      Completion out;
      out.text = jd::str_field(*j, "text", "$");
      out.model = jd::str_or(*j, "model", "$", name_);
      out.finish_reason = jd::str_or(*j, "finish_reason", "$", "stop");
      out.prompt_tokens = jd::int_or<long long>(*j, "prompt_tokens", "$", 0);
      out.completion_tokens = jd::int_or<long long>(*j, "completion_tokens", "$", 0);
      return out;
    }, "host model '" + name_ + "' reply");
    if (!c) return make_error(ErrorCode::bad_response, c.error().message);
    c->latency_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return c;
  }

 private:
  vsk_language_model_vtable v_;
  std::string name_;
};

}  // namespace
}  // namespace vireskill::capi

using namespace vireskill;
using namespace vireskill::capi;

extern "C" {

int vsk_language_model_create(vsk_language_model** out, const vsk_language_model_vtable* vtable) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    if (int rc = check_size(vtable, "vtable")) return rc;
    if (!vtable->complete) return set_error(ErrorCode::invalid_argument, "vtable->complete is NULL (required)");
    *out = new vsk_language_model{std::make_shared<HostModel>(*vtable)};
    return VSK_OK;
  });
}

int vsk_language_model_create_openai(vsk_language_model** out, const char* config_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    auto endpoint = endpoint_of(config_json);
    if (!endpoint) return set_error(endpoint.error());
    *out = new vsk_language_model{std::make_shared<OpenAiClient>(std::move(*endpoint))};
    return VSK_OK;
  });
}

void vsk_language_model_destroy(vsk_language_model* model) { delete model; }

int vsk_planner_create_llm(vsk_planner** out, vsk_language_model* model) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(model);
    auto p = planning::LlmPlanner::create(model->model);
    if (!p) return set_error(p.error());
    *out = new vsk_planner{std::move(*p)};
    return VSK_OK;
  });
}

}  // extern "C"
