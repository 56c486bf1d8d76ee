// Models: the OpenAI-compatible endpoint (chat and embeddings), the lexical
// embedder, and the call log with its replay model.
#include <pybind11/stl.h>

#include "python/src/bindings.hpp"
#include "vireskill/models/call_log.hpp"
#include "vireskill/models/lexical_embedder.hpp"
#include "vireskill/models/model_config.hpp"
#include "vireskill/models/openai_client.hpp"

namespace vireskill::python {

void define_models(py::module_& m) {
  py::class_<ModelConfig>(m, "ModelConfig", "The endpoint's settings (docs/models.md).")
      .def(py::init<>())
      .def_static("from_json", [](const std::string& text) { return unwrap(model_config_from_json(text)); }, py::arg("text"))
      .def_static("from_file", [](const std::string& path) { return unwrap(model_config_from_file(path)); }, py::arg("path"))
      .def_static("from_env", [] { return model_config_from_env(); }, "VIRESKILL_* / OPENAI_* environment variables.")
      .def_readwrite("base_url", &ModelConfig::base_url,
                     "The API root up to and including the version segment (http or https), e.g. "
                     "'https://api.openai.com/v1', 'http://host:8000/v1' (vLLM), 'http://host:11434/v1' (Ollama).")
      .def_readwrite("api_key", &ModelConfig::api_key,
                     "Sent as 'Authorization: Bearer <key>'; '' = no Authorization header. Never logged (describe() "
                     "masks it).")
      .def_readwrite("code_model", &ModelConfig::code_model,
                     "The model for text-only chat requests (planner, composer, LMPs), e.g. 'gpt-4.1-mini'; not "
                     "empty.")
      .def_readwrite("vision_model", &ModelConfig::vision_model,
                     "The model for chat requests that carry images (reflection), e.g. 'gpt-4o-mini'; not empty.")
      .def_readwrite("embedding_model", &ModelConfig::embedding_model,
                     "The model for /embeddings, e.g. 'text-embedding-3-small'; not empty.")
      .def_readwrite("embedding_dimension", &ModelConfig::embedding_dimension,
                     "The expected embedding length, >= 0; 0 = learn it from the first reply (every later reply must "
                     "match).")
      .def_readwrite("max_retries", &ModelConfig::max_retries,
                     "Retries after the first attempt for 408/409/429/5xx replies and connection failures, >= 0 "
                     "(default 3).")
      .def_readwrite("call_log_path", &ModelConfig::call_log_path,
                     "When not '', every call is appended to this JSON-lines file (see CallLog); '' = no log.")
      .def("describe", &ModelConfig::describe, "One line for logs and reports, with the API key masked.")
      .def("__repr__", [](const ModelConfig& c) { return "ModelConfig(" + c.describe() + ")"; });

  py::class_<OpenAiEndpoint, std::shared_ptr<OpenAiEndpoint>>(m, "OpenAiEndpoint",
                                                             "An OpenAI-compatible server (OpenAI, vLLM, Ollama, llama.cpp).")
      .def(py::init([](const ModelConfig& c) {
             unwrap(validate(c));
             return unwrap(OpenAiEndpoint::create(c));
           }),
           py::arg("config"));
  py::class_<OpenAiClient, LanguageModel, std::shared_ptr<OpenAiClient>>(m, "OpenAiClient", "Chat over an endpoint.")
      .def(py::init<std::shared_ptr<OpenAiEndpoint>>(), py::arg("endpoint"));
  py::class_<OpenAiEmbedder, Embedder, std::shared_ptr<OpenAiEmbedder>>(m, "OpenAiEmbedder", "Embeddings over an endpoint.")
      .def(py::init<std::shared_ptr<OpenAiEndpoint>>(), py::arg("endpoint"));

  py::class_<LexicalEmbedder, Embedder, std::shared_ptr<LexicalEmbedder>>(
      m, "LexicalEmbedder", "Hashed words, word pairs and character trigrams: no model, deterministic.")
      .def(py::init([](int dimension) {
             LexicalEmbedderOptions o;
             o.dimension = dimension;
             return std::shared_ptr<LexicalEmbedder>(unwrap(LexicalEmbedder::create(o)));
           }),
           py::arg("dimension") = 256);

  py::class_<CallLog, std::shared_ptr<CallLog>>(m, "CallLog", "Model calls as JSON lines (a file, or in memory).")
      .def(py::init([](std::optional<std::string> path, bool append) {
             return path ? unwrap(CallLog::open(*path, append)) : CallLog::in_memory();
           }),
           py::arg("path") = std::nullopt, py::arg("append") = true)
      .def_property_readonly("lines", &CallLog::lines,
                             "The JSON lines written so far by this object, one per call (a list of str).")
      .def_property_readonly("path", &CallLog::path, "The file the log appends to; '' for an in-memory log.")
      .def("__len__", &CallLog::size);
  // RecordingModel borrows its inner model: keep_alive ties the Python objects.
  py::class_<RecordingModel, LanguageModel, std::shared_ptr<RecordingModel>>(
      m, "RecordingModel", "Any model, every call recorded into a CallLog (replay it later with ReplayModel).")
      .def(py::init([](LanguageModel& inner, std::shared_ptr<CallLog> log) {
             return std::make_shared<RecordingModel>(inner, std::move(log));
           }),
           py::arg("model"), py::arg("log"), py::keep_alive<1, 2>());
  py::class_<ReplayModel, LanguageModel, std::shared_ptr<ReplayModel>>(
      m, "ReplayModel", "Answers from a call log (JSON lines) recorded earlier: a run replayed with no network.")
      .def(py::init([](const std::string& path) { return std::shared_ptr<ReplayModel>(unwrap(ReplayModel::open(path))); }),
           py::arg("path"));
}

}  // namespace vireskill::python
