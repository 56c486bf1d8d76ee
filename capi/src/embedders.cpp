// vsk_embedder (a host's, the lexical one, the OpenAI-compatible endpoint's)
// and vsk_retriever (formula R over a store).
#include <mutex>

#include "capi/src/json_forms.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/memory/retriever.hpp"
#include "vireskill/models/lexical_embedder.hpp"
#include "vireskill/models/model_config.hpp"
#include "vireskill/models/openai_client.hpp"

struct vsk_retriever {
  // The retriever borrows these: the handle keeps them alive.
  std::shared_ptr<vireskill::SkillStore> store;
  std::shared_ptr<vireskill::Embedder> embedder;
  std::unique_ptr<vireskill::Retriever> retriever;
};

namespace vireskill::capi {

Result<ModelConfig> model_config_of(const char* config_json) {
  if (!config_json) return model_config_from_env();
  auto c = model_config_from_json(config_json);
  if (!c) return std::move(c).error();
  if (auto v = validate(*c); !v) return std::move(v).error();
  return c;
}

Result<std::shared_ptr<OpenAiEndpoint>> endpoint_of(const char* config_json) {
  auto config = model_config_of(config_json);
  if (!config) return std::move(config).error();
  return OpenAiEndpoint::create(*config);
}

namespace {

class HostEmbedder final : public Embedder {
 public:
  explicit HostEmbedder(const vsk_embedder_vtable& v) : v_(v), name_(v.name) {}
  ~HostEmbedder() override {
    if (v_.destroy) v_.destroy(v_.user_data);
  }
  [[nodiscard]] std::string name() const override { return name_; }
  [[nodiscard]] int dimension() const override { return v_.dimension; }

 protected:
  Result<std::vector<Embedding>> do_embed(std::span<const std::string> texts) override {
    std::vector<const char*> pointers;
    pointers.reserve(texts.size());
    for (const auto& t : texts) pointers.push_back(t.c_str());
    const auto d = static_cast<std::size_t>(v_.dimension);
    std::vector<float> flat(texts.size() * d);
    if (int rc = v_.embed(v_.user_data, pointers.data(), pointers.size(), flat.data()))
      return host_failure("host embedder '" + name_ + "'", rc, v_.last_error ? v_.last_error(v_.user_data) : nullptr);
    std::vector<Embedding> out(texts.size());
    for (std::size_t i = 0; i < texts.size(); ++i) {
      out[i].assign(flat.begin() + static_cast<std::ptrdiff_t>(i * d), flat.begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
      for (float x : out[i])
        if (!std::isfinite(x))
          return make_error(ErrorCode::bad_response,
                            "host embedder '" + name_ + "' returned a non-finite value for text " + std::to_string(i));
    }
    return out;
  }

 private:
  vsk_embedder_vtable v_;
  std::string name_;
};

Result<RetrievalQuery> query_from(const json& j) {
  return jd::read([&]() -> Result<RetrievalQuery> {
    RetrievalQuery q;
    read_members(j, "$",
                 "task_id, task_description, failed_plan, k, task_threshold, exclude_current_task, skill_transfer, "
                 "other_tasks_as_of",
                 [&](const std::string& key, const json& v, const std::string& p) {
                   if (key == "task_id") q.task_id = jd::str(v, p);
                   else if (key == "task_description") q.task_description = jd::str(v, p);
                   else if (key == "failed_plan") {
                     if (!v.is_null()) {
                       auto plan = jd::plan_from_value(v);
                       if (!plan) jd::fail(p, plan.error().message);
                       q.failed_plan = std::move(*plan);
                     }
                   } else if (key == "k") q.k = static_cast<int>(jd::num_in(v, p, 0, 1000));
                   else if (key == "task_threshold") q.task_threshold = jd::num_in(v, p, -1, 1);
                   else if (key == "exclude_current_task") q.exclude_current_task = jd::boolean(v, p);
                   else if (key == "skill_transfer") q.skill_transfer = jd::boolean(v, p);
                   else if (key == "other_tasks_as_of") {
                     if (!v.is_null()) q.other_tasks_as_of = static_cast<int>(jd::num_in(v, p, 0, 1e9));
                   } else return false;
                   return true;
                 });
    return q;
  }, "retrieval query");
}

}  // namespace
}  // namespace vireskill::capi

using namespace vireskill;
using namespace vireskill::capi;

extern "C" {

int vsk_embedder_create(vsk_embedder** out, const vsk_embedder_vtable* vtable) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    if (int rc = check_size(vtable, "vtable")) return rc;
    if (!vtable->embed) return set_error(ErrorCode::invalid_argument, "vtable->embed is NULL (required)");
    if (!vtable->name || !*vtable->name)
      return set_error(ErrorCode::invalid_argument, "vtable->name is empty (it identifies the vectors in a store)");
    if (vtable->dimension < 1 || vtable->dimension > 65536)
      return set_error(ErrorCode::invalid_argument,
                       "vtable->dimension is " + std::to_string(vtable->dimension) + " (expected 1..65536)");
    *out = new vsk_embedder{std::make_shared<HostEmbedder>(*vtable)};
    return VSK_OK;
  });
}

int vsk_embedder_create_lexical(vsk_embedder** out, int32_t dimension) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    LexicalEmbedderOptions o;
    if (dimension != 0) o.dimension = dimension;
    auto e = LexicalEmbedder::create(o);
    if (!e) return set_error(e.error());
    *out = new vsk_embedder{std::shared_ptr<Embedder>(std::move(*e))};
    return VSK_OK;
  });
}

int vsk_embedder_create_openai(vsk_embedder** out, const char* config_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    auto endpoint = endpoint_of(config_json);
    if (!endpoint) return set_error(endpoint.error());
    *out = new vsk_embedder{std::make_shared<OpenAiEmbedder>(std::move(*endpoint))};
    return VSK_OK;
  });
}

void vsk_embedder_destroy(vsk_embedder* embedder) { delete embedder; }

int vsk_embedder_dimension(int32_t* out_dimension, vsk_embedder* embedder) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_dimension);
    VSK_REQUIRE(embedder);
    *out_dimension = embedder->embedder->dimension();
    return VSK_OK;
  });
}

int vsk_embedder_embed(float* out_vectors, size_t capacity, vsk_embedder* embedder, const char* const* texts,
                       size_t count) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_vectors);
    VSK_REQUIRE(embedder);
    VSK_REQUIRE(texts);
    if (count == 0) return set_error(ErrorCode::invalid_argument, "count is 0 (nothing to embed)");
    std::vector<std::string> copies;
    copies.reserve(count);
    for (size_t i = 0; i < count; ++i) {
      if (!texts[i]) return set_error(ErrorCode::invalid_argument, "texts[" + std::to_string(i) + "] is NULL");
      copies.emplace_back(texts[i]);
    }
    // The dimension an endpoint learns from its first reply is only known
    // after the call, so the size is checked before and after.
    const auto known = static_cast<size_t>(std::max(0, embedder->embedder->dimension()));
    if (known > 0 && capacity / known < count)
      return set_error(ErrorCode::out_of_range, "capacity is " + std::to_string(capacity) + " floats; " +
                                                    std::to_string(count) + " vectors of " + std::to_string(known) +
                                                    " need " + std::to_string(count * known));
    auto vectors = embedder->embedder->embed(copies);
    if (!vectors) return set_error(vectors.error());
    const size_t d = vectors->empty() ? 0 : vectors->front().size();
    if (capacity / std::max<size_t>(d, 1) < count)
      return set_error(ErrorCode::out_of_range, "capacity is " + std::to_string(capacity) + " floats; " +
                                                    std::to_string(count) + " vectors of " + std::to_string(d) +
                                                    " need " + std::to_string(count * d));
    for (size_t i = 0; i < count; ++i) std::copy((*vectors)[i].begin(), (*vectors)[i].end(), out_vectors + i * d);
    return VSK_OK;
  });
}

int vsk_retriever_create(vsk_retriever** out, vsk_skill_store* store, vsk_embedder* embedder) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(store);
    VSK_REQUIRE(embedder);
    auto handle = std::make_unique<vsk_retriever>();
    handle->store = store->store;
    handle->embedder = embedder->embedder;
    auto r = Retriever::create(*handle->store, *handle->embedder);
    if (!r) return set_error(r.error());
    handle->retriever = std::move(*r);
    *out = handle.release();
    return VSK_OK;
  });
}

void vsk_retriever_destroy(vsk_retriever* retriever) { delete retriever; }

int vsk_retriever_refresh(vsk_retriever* retriever, const char* task_id) {
  return guarded([&]() -> int {
    VSK_REQUIRE(retriever);
    auto r = task_id ? retriever->retriever->refresh_task(task_id) : retriever->retriever->refresh();
    if (!r) return set_error(r.error());
    return VSK_OK;
  });
}

int vsk_retriever_retrieve(char** out_hits_json, vsk_retriever* retriever, const char* query_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_hits_json);
    *out_hits_json = nullptr;
    VSK_REQUIRE(retriever);
    VSK_REQUIRE(query_json);
    auto doc = jd::parse(query_json);
    if (!doc) return set_error(doc.error());
    auto query = query_from(*doc);
    if (!query) return set_error(query.error());
    auto hits = retriever->retriever->retrieve(*query);
    if (!hits) return set_error(hits.error());
    json a = json::array();
    for (const auto& h : *hits)
      a.push_back({{"rule", h.rule == RetrievalRule::task_similarity ? "task_similarity" : "line_similarity"},
                   {"score", h.score},
                   {"task_score", h.task_score},
                   {"line_score", h.line_score},
                   {"skill", jd::to_value(*h.skill)}});
    *out_hits_json = duplicate(dump(a));
    return VSK_OK;
  });
}

}  // extern "C"
