#pragma once
// The sandboxed LMP interpreter: compiles and runs the Python subset that
// VoxPoser-style generated code uses (docs/lmp.md lists it), with no way out
// of its box. Everything outside the subset is a code_error whose message
// ("line 3, column 5: ... Hint: ...", followed by the offending source line)
// is written to be pasted into an LLM repair prompt.
//
// Threading: a compiled Program is immutable and may be run concurrently from
// many threads; a Globals must not be modified while a run reads it; host
// objects shared between concurrent runs must be thread-safe themselves.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "vireskill/core/control.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"
#include "vireskill/lmp/value.hpp"

namespace vireskill::lmp {

/// Limits on compiling and running one program. Exceeding any is a
/// code_error (never a hang or a crash); the message names the budget.
struct Budgets {
  std::size_t max_source_bytes = 64 * 1024;        ///< longer programs are refused before lexing
  int max_nesting_depth = 64;                       ///< expression/block nesting (guards C++ recursion)
  std::int64_t max_steps = 1'000'000;               ///< evaluated expressions + statements per run
  std::int64_t max_loop_iterations = 100'000;       ///< `for` iterations per run, all loops together
  std::size_t max_memory_bytes = 32u * 1024 * 1024; ///< bytes allocated for strings/lists/dicts/arrays/prints per run (cumulative)
  std::size_t max_print_lines = 1000;               ///< print() lines kept per run
};

/// The names a program may use besides the builtins: host functions, host
/// objects and constant values (e.g. `objects = ['blue block', ...]`).
class VIRESKILL_EXPORT Globals {
 public:
  /// Bind `name` (replacing an earlier binding). Names starting with '_' or
  /// that are Python keywords are invalid_argument.
  Result<void> set(std::string name, Value value);
  /// Bind a native function under `name`.
  Result<void> set_function(std::string name, NativeFunction fn);
  [[nodiscard]] const Value* find(std::string_view name) const;
  [[nodiscard]] std::size_t size() const noexcept { return values_.size(); }

  Globals();
  Globals(const Globals& other);
  Globals(Globals&& other) noexcept;
  Globals& operator=(const Globals& other);
  Globals& operator=(Globals&& other) noexcept;
  ~Globals() = default;
  /// Unique to this object and its current bindings: changes with every
  /// set(), copy and move, so a run can reuse the name lookups of an earlier
  /// run with the same program and globals.
  [[nodiscard]] std::uint64_t stamp() const noexcept { return stamp_; }

 private:
  struct Hash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const noexcept { return std::hash<std::string_view>{}(s); }
  };
  std::unordered_map<std::string, Value, Hash, std::equal_to<>> values_;
  std::uint64_t stamp_;
};

/// A parsed and validated program; immutable, shareable across threads.
class Program;

/// Parse and validate `source`. Syntax outside the subset is a code_error.
/// Names are checked against globals when the program is run (or by
/// check_names), so one compiled program serves many environments.
VIRESKILL_EXPORT Result<std::shared_ptr<const Program>> compile(std::string_view source, const Budgets& budgets = {});

/// code_error (with line/column of the first use) if `program` reads a name
/// that is neither assigned by it, a builtin, nor bound in `globals`.
VIRESKILL_EXPORT Result<void> check_names(const Program& program, const Globals& globals);

struct RunOptions {
  Budgets budgets{};                       ///< per-run limits (max_source_bytes/max_nesting_depth apply to compile)
  CallControl control{};                   ///< stop token and wall-clock deadline (checked every 256 steps)
  std::string result_variable = "ret_val"; ///< the VoxPoser convention: the program's result
};

struct RunStats {
  std::int64_t steps = 0;
  std::int64_t loop_iterations = 0;
  std::size_t memory_bytes = 0;
};

struct RunResult {
  Value result;                    ///< value of options.result_variable after the run; None if never assigned
  bool result_assigned = false;    ///< whether the program assigned it
  std::vector<std::string> printed;  ///< one entry per print() call, for the rollout log
  RunStats stats{};
  std::vector<std::pair<std::string, Value>> variables;  ///< every variable the program assigned, final values

  /// A variable's final value, or nullptr.
  [[nodiscard]] VIRESKILL_EXPORT const Value* variable(std::string_view name) const;
};

/// Run a compiled program against `globals`. A stop request is `cancelled`,
/// a passed deadline `deadline_exceeded`; a program error or a spent budget is
/// `code_error`; a host function's Error keeps its code (message prefixed with
/// the call's location); a host function that throws becomes `user`.
VIRESKILL_EXPORT Result<RunResult> run(const Program& program, const Globals& globals, const RunOptions& options);
/// run() with default RunOptions.
VIRESKILL_EXPORT Result<RunResult> run(const Program& program, const Globals& globals);

/// Compiled programs keyed by source text. Thread-safe. When full, the oldest
/// entry is evicted. Only successful compiles are cached.
class VIRESKILL_EXPORT ProgramCache {
 public:
  explicit ProgramCache(std::size_t capacity = 1024, Budgets budgets = {});
  ~ProgramCache();
  ProgramCache(const ProgramCache&) = delete;
  ProgramCache& operator=(const ProgramCache&) = delete;

  Result<std::shared_ptr<const Program>> get(std::string_view source);
  [[nodiscard]] std::size_t size() const;
  [[nodiscard]] std::size_t hits() const;
  [[nodiscard]] std::size_t misses() const;
  void clear();

 private:
  struct State;  // the programs, their order and counters, under a lock
  std::unique_ptr<State> state_;
};

/// Convenience: compile through `cache`, check names, run.
VIRESKILL_EXPORT Result<RunResult> run_source(ProgramCache& cache, std::string_view source, const Globals& globals,
                                              const RunOptions& options);
VIRESKILL_EXPORT Result<RunResult> run_source(ProgramCache& cache, std::string_view source, const Globals& globals);

}  // namespace vireskill::lmp
