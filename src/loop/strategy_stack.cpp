#include "vireskill/loop/strategy_stack.hpp"

#include <algorithm>
#include <thread>

#include "vireskill/loop/retrieval_source.hpp"
#include "vireskill/models/lexical_embedder.hpp"
#include "vireskill/planning/llm_planner.hpp"
#include "vireskill/planning/offline_planner.hpp"
#include "vireskill/reflect/last_frame_reflector.hpp"
#include "vireskill/reflect/perception_reflector.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/reflect/video_reflector.hpp"

namespace vireskill::loop {

Result<void> check_strategy(const std::string& strategy, bool /*have_model: every strategy runs offline*/) {
  const auto& known = known_strategy_names();
  if (std::find(known.begin(), known.end(), strategy) == known.end()) {
    std::string all;
    for (const auto& n : known) all += (all.empty() ? "" : ", ") + n;
    return make_error(ErrorCode::invalid_argument, "unknown strategy '" + strategy + "' (known: " + all + ")");
  }
  return ok();
}

namespace {

Result<void> add_planner(StrategyStack& s, const StrategyStackOptions& o, std::shared_ptr<LanguageModel>& llm) {
  llm = o.model;
  std::string where = "a host model";
  if (o.planner) {
    s.planner = o.planner;
    s.planner_note = "Planner: the host's " + s.planner->name() + ".";
  }
  if (!llm && o.models) {
    ModelConfig cfg = *o.models;
    if (cfg.call_log_path.empty())
      cfg.call_log_path = (o.database.parent_path() / (o.strategy + ".calls.jsonl")).string();
    auto endpoint = OpenAiEndpoint::create(cfg);
    if (!endpoint) return std::move(endpoint).error();
    s.endpoint = *endpoint;
    llm = std::make_shared<OpenAiClient>(s.endpoint);
    where = cfg.base_url + ". Calls logged to " + cfg.call_log_path;
  }
  if (o.planner) return ok();
  if (llm) {
    auto planner = planning::LlmPlanner::create(llm);
    if (!planner) return std::move(planner).error();
    s.planner = std::move(*planner);
    s.planner_note = "Planner: " + s.planner->name() + " at " + where + ".";
    return ok();
  }
  auto planner = planning::OfflinePlanner::create();
  if (!planner) return std::move(planner).error();
  s.planner = std::move(*planner);
  s.planner_note = "Planner: OfflinePlanner (rule-based, sampled physical choices).";
  return ok();
}

Result<void> add_memory(StrategyStack& s, const StrategyStackOptions& o) {
  auto emb = LexicalEmbedder::create();
  if (!emb) return std::move(emb).error();
  s.embedder = std::move(*emb);
  if (o.skill_store) {
    s.store = o.skill_store;
    auto ret = Retriever::create(*s.store, *s.embedder);
    if (!ret) return make_error(ret.error().code, "the host's skill store: " + ret.error().message);
    s.retriever = std::move(*ret);
    return ok();
  }
  const std::string locator = o.store.empty() ? o.database.string() : o.store;
  auto parsed = parse_store_locator(locator);
  if (!parsed) return std::move(parsed).error();
  if (parsed->kind == StoreLocator::Kind::sqlite && !o.read_only) {
    const std::filesystem::path file(parsed->path);
    std::error_code ec;
    if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  }
  auto store = open_skill_memory(locator, {.read_only = o.read_only});
  if (!store)
    return make_error(store.error().code, "cannot open the skill database '" + locator + "': " + store.error().message);
  std::shared_ptr<SkillMemory> memory = std::move(*store);
  s.memory = memory.get();
  s.store = std::move(memory);
  // The store's change sequence keeps the index current (other hosts' skills
  // included) without a reload per query.
  // Stored texts' vectors live in the store too, for every later process.
  RetrieverOptions ro;
  ro.changes = s.memory;
  if (!o.read_only) ro.cache = s.memory;
  auto ret = Retriever::create(*s.store, *s.embedder, ro);
  if (!ret) return std::move(ret).error();
  s.retriever = std::move(*ret);
  return ok();
}

}  // namespace

Result<std::unique_ptr<StrategyStack>> make_strategy_stack(const StrategyStackOptions& o) {
  if (o.database.empty() && o.store.empty() && !o.skill_store)
    return make_error(ErrorCode::invalid_argument, "the strategy stack needs a database path or a store");
  if (o.jobs < 1) return make_error(ErrorCode::invalid_argument, "jobs must be >= 1");
  if (auto r = check_strategy(o.strategy, o.model || o.models); !r) return std::move(r).error();
  auto s = std::make_unique<StrategyStack>();
  std::shared_ptr<LanguageModel> llm;
  if (auto r = add_planner(*s, o, llm); !r) return std::move(r).error();
  s->notes = s->planner_note;

  auto config = o.executor;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  config.optimiser.threads = std::max(1, cores / o.jobs);
  auto ex = lmp::VoxelExecutor::create(config);
  if (!ex) return std::move(ex).error();
  s->executor = std::move(*ex);
  if (auto r = add_memory(*s, o); !r) return std::move(r).error();

  Strategy& st = s->strategy;
  st.name = o.strategy;
  auto contract = information_contract(o.strategy);
  if (!contract) return std::move(contract).error();
  st.contract = *contract;
  const std::string planner_label = o.planner ? "host planner " + o.planner->name()
                                    : llm       ? "LLM planner"
                                                : "offline planner";
  if (o.strategy == "voxposer") {
    st.on_failure = FailureResponse::keep;
    st.plan_once = true;
    s->label = planner_label + ", one plan per task";
    return s;
  }
  if (o.strategy == "retry") {
    st.on_failure = FailureResponse::regenerate;
    s->label = planner_label + ", a fresh plan after each failure";
    return s;
  }
  if (o.offline_reflector != "perception" && o.offline_reflector != "oracle")
    return make_error(ErrorCode::invalid_argument,
                      "unknown offline reflector '" + o.offline_reflector + "' (known: perception, oracle)");
  const bool oracle = o.offline_reflector == "oracle";
  st.on_failure = FailureResponse::reflect_and_replan;
  Result<std::unique_ptr<Reflector>> reflector = make_error(ErrorCode::internal, "no reflector");
  auto as_reflector = [](auto made) -> Result<std::unique_ptr<Reflector>> {
    if (!made) return std::move(made).error();
    return std::unique_ptr<Reflector>(std::move(*made));
  };
  auto offline = [&](reflect::PerceptionMode mode) -> Result<std::unique_ptr<Reflector>> {
    if (oracle) return as_reflector(reflect::StateReflector::create());
    reflect::PerceptionReflectorOptions po;
    po.mode = mode;
    return as_reflector(reflect::PerceptionReflector::create(po));
  };
  std::string reflector_label;
  const bool hierarchical = o.strategy != "reflexion" && o.strategy != "reflect";
  if (o.reflector) {
    reflector = std::unique_ptr<Reflector>();  // the host's, set below
    reflector_label = "host reflector " + o.reflector->name();
  } else if (o.strategy == "reflexion") {
    reflector = llm ? as_reflector(reflect::LastFrameReflector::create(llm)) : offline(reflect::PerceptionMode::last_frame);
    reflector_label = llm ? "VLM last-frame reflection" : "perceived last frame";
  } else if (o.strategy == "reflect") {
    reflector = llm ? as_reflector(reflect::SceneSummaryReflector::create(llm)) : offline(reflect::PerceptionMode::step_summaries);
    reflector_label = llm ? "LLM over scene summaries" : "perceived step summaries";
  } else {  // vireskill, vireskill-no-transfer: hierarchical reflection + retrieval
    reflector = llm ? as_reflector(reflect::VideoReflector::create(llm, llm)) : offline(reflect::PerceptionMode::hierarchical);
    reflector_label = llm ? "VLM video reflection" : "perception reflector";
  }
  if (hierarchical) {
    st.transfer = o.strategy == "vireskill";
    st.examples = retriever_examples(*s->retriever);
  }
  if (!reflector) return std::move(reflector).error();
  s->reflector = o.reflector ? o.reflector : std::shared_ptr<Reflector>(std::move(*reflector));
  st.reflector = s->reflector.get();
  if (!llm && oracle && !o.reflector) reflector_label = "oracle (privileged state)";
  s->label = planner_label + " + " + reflector_label + (st.examples ? (st.transfer ? ", skill transfer" : ", own skills only") : "");
  s->reflector_note = s->reflector->name() +
                      (o.reflector ? " (the host's)."
                       : llm       ? "."
                       : oracle    ? " (oracle: privileged simulator state stands in for the VLM)."
                                   : " (perception from the frames' depth and instance masks stands in for the VLM).");
  s->notes += " Reflector for " + o.strategy + ": " + s->reflector_note;
  if (auto v = validate(st); !v) return std::move(v).error();
  return s;
}

}  // namespace vireskill::loop
