#pragma once
// StrategyStack: everything one strategy's training and evaluation run on —
// planner, executor, skill store (SQLite or PostgreSQL), embedder, retriever, reflector and
// the Strategy itself — built from a name, the way the `vireskill` command
// (and the Python `vireskill.train`) build it.
//
//   offline (no model):  OfflinePlanner; PerceptionReflector in its
//                        hierarchical mode (vireskill, vireskill-no-transfer),
//                        step-summary mode (reflect) and last-frame mode
//                        (reflexion); "oracle" swaps in the StateReflector
//   with a model:        LlmPlanner; VideoReflector (vireskill),
//                        LastFrameReflector (reflexion),
//                        SceneSummaryReflector (reflect)
//
// Every strategy gets its information contract (information_contract.hpp):
// what its repair receives of a diagnosis.
//
// Threading: a stack is shared by the loop's workers as Trainer and
// Evaluator allow (their parts are thread-safe); build and destroy it on one
// thread.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "vireskill/core/language_model.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/lmp/voxel_executor.hpp"
#include "vireskill/loop/strategy.hpp"
#include "vireskill/memory/retriever.hpp"
#include "vireskill/memory/skill_memory.hpp"
#include "vireskill/models/model_config.hpp"
#include "vireskill/models/openai_client.hpp"

namespace vireskill::loop {

struct StrategyStackOptions {
  std::string strategy = "vireskill";   ///< one of known_strategy_names()
  /// The strategy's SQLite skill store (parent directories are created), and
  /// the directory of its call log. `store` replaces it as the skills' home.
  std::filesystem::path database;
  bool read_only = false;               ///< open the store read-only (evaluation of a database you may not write)
  /// The executor for the world the stack runs on (sim::executor_config()
  /// for the MuJoCo world).
  lmp::VoxelExecutorConfig executor;
  /// Parallel workers the stack will serve: the optimiser's filters use the
  /// cores the workers leave (results are bit-identical for any value).
  int jobs = 1;
  /// A host's model for planning and reflection; takes precedence over `models`.
  std::shared_ptr<LanguageModel> model;
  /// The built-in OpenAI-compatible endpoint (docs/models.md). Neither set:
  /// offline. An empty call_log_path logs to `<database dir>/<strategy>.calls.jsonl`.
  std::optional<ModelConfig> models;
  /// Offline only: how reflection sees a failure. "perception" (default):
  /// PerceptionReflector, from the frames' depth and masks and the gripper's
  /// own sensors; "oracle": StateReflector, privileged simulator state.
  std::string offline_reflector = "perception";
  /// A store locator (memory/skill_memory.hpp: a SQLite path, or
  /// postgresql://... shared by many trainers); "" = `database`.
  std::string store{};

  // A host's own parts (the C ABI's vtables, Python subclasses). Each
  // replaces the built-in one it names; the others are built as above.
  /// Plans, repairs and writes the executor's programs for every strategy
  /// (`model` / `models` then serve only the model-based reflectors).
  std::shared_ptr<Planner> planner{};
  /// Diagnoses the failures of the strategies that reflect (reflexion,
  /// reflect, vireskill, vireskill-no-transfer); its needs() are checked
  /// against the world's sensors like a built-in one's. Each strategy still
  /// gets its information contract (the repair sees only what its paper gives).
  std::shared_ptr<Reflector> reflector{};
  /// The skill store instead of `database` / `store`. Retrieval indexes it
  /// in memory and rebuilds the index on each sync (a host store has no
  /// change feed or vector cache: those are SkillMemory's).
  std::shared_ptr<SkillStore> skill_store{};
};

struct StrategyStack {
  std::shared_ptr<Planner> planner;      ///< built in, or the host's
  std::unique_ptr<lmp::VoxelExecutor> executor;
  std::shared_ptr<SkillStore> store;     ///< built in (== memory), or the host's
  SkillMemory* memory = nullptr;         ///< the built-in store; null for a host's
  std::unique_ptr<Embedder> embedder;
  std::unique_ptr<Retriever> retriever;
  std::shared_ptr<Reflector> reflector;  ///< null for voxposer and retry
  std::shared_ptr<OpenAiEndpoint> endpoint;  ///< null unless `models` was used
  Strategy strategy;
  std::string notes;  ///< which planner and reflector run, for reports: planner_note, then the reflector for this strategy
  std::string planner_note;    ///< the planner's sentence of `notes`
  std::string reflector_note;  ///< what reflects (its name and what stands in for the VLM); empty without a reflector
  /// What the column of a results table is, e.g. "offline planner + perception
  /// reflector" or "LLM planner + VLM video reflector"; "oracle (privileged
  /// state)" is named when the StateReflector is used.
  std::string label;
};

/// invalid_argument for an unknown name (listing the known ones). Every
/// strategy runs offline (`have_model` is kept for callers of 0.1).
VIRESKILL_EXPORT Result<void> check_strategy(const std::string& strategy, bool have_model);

/// Builds the stack. The errors of check_strategy, of the store's open
/// (naming the database), of the model config and of each part's create().
VIRESKILL_EXPORT Result<std::unique_ptr<StrategyStack>> make_strategy_stack(const StrategyStackOptions& options);

}  // namespace vireskill::loop
