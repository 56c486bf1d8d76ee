#include "vireskill/planning/llm_planner.hpp"

#include <algorithm>
#include <cstdio>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "planning/prompt_templates.hpp"
#include "planning/reply_parsing.hpp"
#include "vireskill/core/plan_line.hpp"
#include "vireskill/models/call_log.hpp"

namespace vireskill::planning {
namespace pd = vireskill::planning_detail;

namespace {

using Values = std::map<std::string, std::string, std::less<>>;

constexpr std::array<std::string_view, 11> kTemplateNames{
    "planner",          "composer",         "parse_query_obj",  "get_affordance_map",
    "get_avoidance_map", "get_rotation_map", "get_velocity_map", "get_gripper_map",
    "repair_execution", "repair_logic",     "repair_code"};

// Sent as the system message of every call (part of the prompt version).
constexpr std::string_view kSystemPrompt =
    "You write plans and Python code for a robot arm working at a table. Follow the format of the examples "
    "exactly and reply with code only: no explanations.";

std::string_view template_of(LmpKind kind) {
  return kind == LmpKind::composer ? std::string_view("composer") : to_string(kind);
}

std::string phase_of(LmpKind kind) { return kind == LmpKind::composer ? "compose" : std::string(to_string(kind)); }

Error invalid(std::string m) { return make_error(ErrorCode::invalid_argument, std::move(m)); }

Result<std::string> read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "cannot read the prompt template '" + p.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return make_error(ErrorCode::io_error, "error reading the prompt template '" + p.string() + "'");
  return s.str();
}

// The retrieved examples, most similar first, as `# Query:` blocks; "" if none fit.
std::string render_examples(const std::vector<RetrievedExample>& examples, const LlmPlannerConfig& cfg) {
  std::vector<const RetrievedExample*> sorted;
  for (const auto& e : examples)
    if (!e.skill.plan.steps.empty() && !pd::one_line(e.skill.task_description).empty()) sorted.push_back(&e);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const RetrievedExample* a, const RetrievedExample* b) { return a->score > b->score; });
  std::string blocks;
  int used = 0;
  for (const RetrievedExample* e : sorted) {
    if (used >= cfg.max_examples) break;
    std::string block = "# Query: " + pd::one_line(e->skill.task_description) + ".\n";
    for (const auto& s : e->skill.plan.steps) block += pd::composer_call(s.instruction) + "\n";
    block += "# done\n";
    if (!blocks.empty()) block.insert(0, "\n");
    if (blocks.size() + block.size() > cfg.max_example_chars) continue;  // too long: try a shorter one
    blocks += block;
    ++used;
  }
  if (blocks.empty()) return {};
  return "\n# Plans that worked before for similar tasks (from the skill memory, most similar first):\n" + blocks;
}

std::string render_plan(const Plan& plan, int first = 0, int last = -1) {
  if (last < 0) last = static_cast<int>(plan.steps.size()) - 1;
  std::string out;
  for (int i = first; i <= last; ++i) {
    if (!out.empty()) out += '\n';
    // Steps are numbered as step_index counts them, from [0], everywhere (explanations, diagnoses, prompts).
    out += "# [" + std::to_string(i) + "] " + pd::composer_call(plan.steps[static_cast<std::size_t>(i)].instruction);
  }
  return out.empty() ? "# (an empty plan)" : out;
}

struct ChunkRange {
  int first = 0, last = -1;
};

// The plan split at every release line ("open gripper"), as in the reflectors' chunking.
std::vector<ChunkRange> chunks_of(const Plan& plan) {
  std::vector<ChunkRange> out;
  int first = 0;
  const int n = static_cast<int>(plan.steps.size());
  for (int i = 0; i < n; ++i) {
    if (parse_plan_line(plan.steps[static_cast<std::size_t>(i)].instruction).kind == PlanLine::Kind::release ||
        i == n - 1) {
      out.push_back({first, i});
      first = i + 1;
    }
  }
  return out;
}

// The failing chunk of `plan`: diagnosis.chunk_index when valid, else the chunk holding step_index.
std::optional<ChunkRange> failing_chunk(const Plan& plan, const Diagnosis& d) {
  const auto chunks = chunks_of(plan);
  if (d.chunk_index >= 0 && d.chunk_index < static_cast<int>(chunks.size()))
    return chunks[static_cast<std::size_t>(d.chunk_index)];
  for (const auto& c : chunks)
    if (d.step_index >= c.first && d.step_index <= c.last) return c;
  return std::nullopt;
}

Values failure_values(const Task& task, const Plan& failed, const Diagnosis& d, const PlanContext& ctx,
                      const LlmPlannerConfig& cfg) {
  Values v;
  v["examples"] = render_examples(ctx.examples, cfg);
  v["objects"] = pd::python_list(ctx.object_names);
  v["task"] = pd::one_line(task.description);
  v["plan"] = render_plan(failed);
  if (auto c = failing_chunk(failed, d))
    v["chunk"] = "# The failing chunk (steps [" + std::to_string(c->first) + "] to [" + std::to_string(c->last) +
                 "]):\n" + render_plan(failed, c->first, c->last);
  else
    v["chunk"] = "# The failing chunk: not known";
  const int n = static_cast<int>(failed.steps.size());
  v["step"] = d.step_index >= 0 && d.step_index < n
                  ? "[" + std::to_string(d.step_index) + "] " +
                        pd::composer_call(failed.steps[static_cast<std::size_t>(d.step_index)].instruction)
                  : std::string("not known");
  v["kind"] = std::string(to_string(d.kind));
  v["cause"] = std::string(to_string(d.cause));
  v["error"] = d.error_code ? std::string(to_string(*d.error_code)) : std::string("none");
  if (d.error_code && !d.error_message.empty()) v["error"] += " (" + pd::one_line(d.error_message) + ")";
  const std::string why = d.explanation.find_first_not_of(" \t\r\n") == std::string::npos ? "none given" : d.explanation;
  // Whatever else the strategy's information contract let through.
  std::string more;
  if (!d.expected.empty()) more += "\nExpected: " + d.expected;
  if (!d.observed.empty()) more += "\nObserved: " + d.observed;
  if (!d.measured.empty()) {
    more += "\nMeasured:";
    for (const auto& [name, value] : d.measured) {
      char b[96];
      std::snprintf(b, sizeof b, " %s = %.1f cm;", name.c_str(), 100.0 * value);
      more += b;
    }
  }
  if (!d.earlier_reflections.empty()) {
    more += "\nEarlier reflections on this task (newest first): don't repeat a change that already failed.";
    for (const auto& r : d.earlier_reflections) more += "\n- " + pd::one_line(r);
  }
  v["explanation"] = pd::as_comment("Explanation: " + why + more);
  // Object properties (the paper grounds replanning on them): sizes and
  // positions of the objects the failure involves, as the reflector saw them.
  std::string props;
  for (const auto& o : d.objects) {
    const Eigen::Vector3d e = o.box.extent(), c = o.box.center();
    char b[200];
    std::snprintf(b, sizeof b, "%s: size %.1f x %.1f x %.1f cm, centre (%.3f, %.3f, %.3f) m, top at z = %.3f m",
                  o.name.c_str(), 100 * e.x(), 100 * e.y(), 100 * e.z(), c.x(), c.y(), c.z(), o.box.max.z());
    props += (props.empty() ? "" : "; ") + std::string(b);
  }
  v["properties"] = pd::as_comment("Object properties: " + (props.empty() ? std::string("none observed") : props));
  return v;
}

// Why `code` cannot be returned, in the interpreter's words; nullopt when it compiles.
std::optional<std::string> code_problem(const std::string& code, const lmp::Budgets& budgets) {
  if (pd::has_no_statement(code)) return std::string("the reply contains no code (only blank lines or comments)");
  auto p = lmp::compile(code, budgets);
  if (!p) return p.error().message;
  return std::nullopt;
}

}  // namespace

// ------------------------------------------------------------------ create

std::span<const std::string_view> LlmPlanner::template_names() noexcept { return kTemplateNames; }

std::string_view LlmPlanner::builtin_template(std::string_view name) noexcept {
  if (std::find(kTemplateNames.begin(), kTemplateNames.end(), name) == kTemplateNames.end()) return {};
  return pd::prompt_resource(name);
}

std::string_view LlmPlanner::template_text(std::string_view name) const noexcept {
  auto it = templates_.find(name);
  return it == templates_.end() ? std::string_view{} : std::string_view(it->second);
}

Result<std::unique_ptr<LlmPlanner>> LlmPlanner::create(std::shared_ptr<LanguageModel> model, LlmPlannerConfig config) {
  if (!model) return invalid("LlmPlanner needs a language model");
  if (!std::isfinite(config.temperature) || config.temperature < 0.0)
    return invalid("LlmPlannerConfig::temperature must be a finite number >= 0");
  if (!std::isfinite(config.retry_temperature) || config.retry_temperature < 0.0)
    return invalid("LlmPlannerConfig::retry_temperature must be a finite number >= 0");
  if (config.plan_max_tokens < 1 || config.lmp_max_tokens < 1)
    return invalid("LlmPlannerConfig::plan_max_tokens and lmp_max_tokens must be >= 1");
  if (config.max_plan_lines < 1) return invalid("LlmPlannerConfig::max_plan_lines must be >= 1");
  if (config.max_line_chars < 1) return invalid("LlmPlannerConfig::max_line_chars must be >= 1");
  if (config.max_examples < 0) return invalid("LlmPlannerConfig::max_examples must be >= 0");
  if (config.stop.size() > 4) return invalid("LlmPlannerConfig::stop has more than 4 sequences (OpenAI's limit)");

  std::map<std::string, std::string, std::less<>> templates;
  for (std::string_view name : kTemplateNames) {
    const auto* spec = pd::find_spec(name);
    const std::string_view text = pd::prompt_resource(name);
    if (!spec || text.empty())
      return make_error(ErrorCode::internal, "the built-in prompt template '" + std::string(name) + "' is missing");
    if (auto c = pd::check_template(*spec, text, "built-in"); !c) return make_error(ErrorCode::internal, c.error().message);
    templates.emplace(std::string(name), std::string(text));
  }

  std::string version(kPromptVersion);
  if (!config.template_directory.empty()) {
    namespace fs = std::filesystem;
    const fs::path dir(config.template_directory);
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
      return make_error(ErrorCode::not_found, "the prompt template directory '" + dir.string() + "' does not exist");
    std::map<std::string, std::string> overrides;  // sorted: the hash does not depend on directory order
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      if (!it->is_regular_file(ec) || it->path().extension() != ".txt") continue;
      const std::string stem = it->path().stem().string();
      const auto* spec = pd::find_spec(stem);
      if (!spec) {
        std::string known;
        for (auto n : kTemplateNames) known += (known.empty() ? "" : ", ") + std::string(n) + ".txt";
        return invalid("unknown prompt template file '" + it->path().string() + "'; known: " + known);
      }
      auto text = read_file(it->path());
      if (!text) return text.error();
      if (auto c = pd::check_template(*spec, *text, it->path().string()); !c) return c.error();
      overrides[stem] = std::move(*text);
    }
    if (ec) return make_error(ErrorCode::io_error, "cannot list '" + dir.string() + "': " + ec.message());
    if (!overrides.empty()) {
      std::string all;
      for (const auto& [name, text] : overrides) {
        all += name;
        all += '\0';
        all += text;
        all += '\0';
        templates[name] = text;
      }
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(all.data());
      version += "+custom-" + fnv1a64_hex(std::span<const std::uint8_t>(bytes, all.size()));
    }
  }
  return std::unique_ptr<LlmPlanner>(new LlmPlanner(std::move(model), std::move(config), std::move(templates),
                                                    std::move(version)));
}

LlmPlanner::LlmPlanner(std::shared_ptr<LanguageModel> model, LlmPlannerConfig config,
                       std::map<std::string, std::string, std::less<>> templates, std::string prompt_version)
    : model_(std::move(model)),
      config_(std::move(config)),
      templates_(std::move(templates)),
      prompt_version_(std::move(prompt_version)) {}

std::string LlmPlanner::name() const { return "llm:" + (config_.model.empty() ? model_->name() : config_.model); }

// ------------------------------------------------------------------ calls

namespace {

struct Call {
  std::vector<ChatMessage> messages;
  std::string phase;
  int max_tokens = 512;
  std::uint64_t seed = 0;
  CallControl control;
  std::optional<double> temperature;  ///< instead of the config's
};

Result<Completion> ask(LanguageModel& model, const LlmPlannerConfig& cfg, const Call& call,
                       std::map<std::string, ModelUsage>& usage) {
  ChatRequest req;
  req.messages = call.messages;
  req.model = cfg.model;
  req.temperature = call.temperature.value_or(cfg.temperature);
  req.max_tokens = call.max_tokens;
  if (cfg.send_seed) req.seed = call.seed;
  req.stop = cfg.stop;
  req.phase = call.phase;
  req.control = call.control;
  auto r = model.complete(req);
  if (!r) return r;
  usage[call.phase] += ModelUsage{1, r->prompt_tokens, r->completion_tokens, r->latency_seconds};
  return r;
}

std::vector<ChatMessage> prompt_messages(std::string user) {
  return {ChatMessage{"system", std::string(kSystemPrompt), {}}, ChatMessage{"user", std::move(user), {}}};
}

/// One plan-producing call (planner or repair prompt) and its checked reply.
Result<PlanResult> ask_for_plan(LanguageModel& model, const LlmPlannerConfig& config, std::string_view template_text,
                                const Values& v, const char* phase, const PlanContext& context,
                                std::optional<double> temperature = std::nullopt) {
  PlanResult out;
  auto r = ask(model, config,
               Call{prompt_messages(pd::fill(template_text, v)), phase, config.plan_max_tokens, context.seed,
                    context.control, temperature},
               out.usage);
  if (!r) return r.error();
  auto plan = pd::parse_plan_reply(r->text, {config.max_plan_lines, config.max_line_chars}, r->finish_reason == "length");
  if (!plan) return plan.error();
  out.plan = std::move(*plan);
  return out;
}

}  // namespace

Result<PlanResult> LlmPlanner::do_plan(const Task& task, const PlanContext& context) {
  const Values v{{"examples", render_examples(context.examples, config_)},
                 {"objects", pd::python_list(context.object_names)},
                 {"query", pd::one_line(task.description)}};
  const std::optional<double> t = context.attempt > 0 ? std::optional<double>(config_.retry_temperature) : std::nullopt;
  return ask_for_plan(*model_, config_, template_text("planner"), v, "plan", context, t);
}

Result<PlanResult> LlmPlanner::do_replan(const Task& task, const Plan& failed, const Diagnosis& diagnosis,
                                         const PlanContext& context) {
  const std::string_view tmpl =
      diagnosis.kind == DiagnosisKind::logic_error ? std::string_view("repair_logic") : std::string_view("repair_execution");
  const Values v = failure_values(task, failed, diagnosis, context, config_);
  return ask_for_plan(*model_, config_, template_text(tmpl), v, "replan", context);
}

Result<LmpResult> LlmPlanner::do_generate_lmp(LmpKind kind, std::string_view query, const LmpContext& context) {
  if (kind == LmpKind::planner)
    return invalid("generate_lmp(planner) is not a program: use plan() for plan lines");
  const Values v{{"objects", pd::python_list(context.object_names)}, {"query", pd::one_line(query)}};
  LmpResult out;
  Call call{prompt_messages(pd::fill(template_text(template_of(kind)), v)), phase_of(kind), config_.lmp_max_tokens,
            context.seed, context.control};
  auto r = ask(*model_, config_, call, out.usage);
  if (!r) return r.error();
  std::string code = pd::clean_code(r->text);
  auto problem = code_problem(code, config_.budgets);
  if (!problem) {
    out.code = std::move(code);
    return out;
  }

  // One repair: the conversation so far, the program as we read it, and the interpreter's message.
  const Values rv{{"kind", std::string(to_string(kind))},
                  {"query", pd::one_line(query)},
                  {"error", pd::as_comment(*problem)},
                  {"code", code}};
  std::string said = code.find_first_not_of(" \t\r\n") == std::string::npos ? r->text : code;
  if (said.find_first_not_of(" \t\r\n") == std::string::npos) said = "# (an empty reply)";
  call.messages.push_back(ChatMessage{"assistant", std::move(said), {}});
  call.messages.push_back(ChatMessage{"user", pd::fill(template_text("repair_code"), rv), {}});
  call.phase = "repair_code";
  auto r2 = ask(*model_, config_, call, out.usage);
  if (!r2) return r2.error();
  std::string repaired = pd::clean_code(r2->text);
  if (auto still = code_problem(repaired, config_.budgets))
    return make_error(ErrorCode::code_error, "the " + std::string(to_string(kind)) + " program for '" +
                                                 std::string(query) + "' still fails after one repair call: " + *still);
  out.code = std::move(repaired);
  return out;
}

}  // namespace vireskill::planning
