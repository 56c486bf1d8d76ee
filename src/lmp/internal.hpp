#pragma once
// Private pieces of the LMP interpreter: value payloads, the AST, and the
// internal failure type. Errors are thrown as Failure inside the module (it
// keeps the evaluator readable) and converted to Result at the public
// boundary; no exception leaves lmp.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vireskill/lmp/interpreter.hpp"
#include "vireskill/lmp/value.hpp"

namespace vireskill::lmp {
namespace detail {

// Children of containers are released iteratively (see value.cpp) so that a
// million-deep nested list cannot overflow the stack when it dies.
void release_children(std::vector<Value>& items);

struct ListData {
  std::vector<Value> items;
  ListData() = default;
  explicit ListData(std::vector<Value> v) : items(std::move(v)) {}
  ListData(const ListData&) = delete;
  ListData& operator=(const ListData&) = delete;
  ~ListData() { release_children(items); }
};
struct TupleData {
  std::vector<Value> items;
  explicit TupleData(std::vector<Value> v) : items(std::move(v)) {}
  TupleData(const TupleData&) = delete;
  TupleData& operator=(const TupleData&) = delete;
  ~TupleData() { release_children(items); }
};
struct DictData {
  std::vector<std::pair<Value, Value>> items;
  DictData() = default;
  DictData(const DictData&) = delete;
  DictData& operator=(const DictData&) = delete;
  ~DictData();
  Value* find(const Value& key);
  void set(Value key, Value value);
};
struct SliceData {
  Value start, stop, step;
};
struct ArrayData {
  std::vector<double> values;
};
struct FunctionData {
  std::string name;
  NativeFunction fn;
};

}  // namespace detail

/// Internal failure: carries the Error; location is filled in by the evaluator.
struct Failure {
  Error error;
  int line = 0;
  int column = 0;
};

[[noreturn]] void fail(std::string message);  ///< code_error at the current node
[[noreturn]] void fail_at(int line, int column, std::string message);

bool is_hashable(const Value& v);
/// Python-style float repr ("1.0", "0.1", "1e+16", "inf").
std::string format_float(double d);
/// Depth of value nesting used to refuse absurdly deep structures.
inline constexpr int kMaxValueDepth = 100;

// ---------------------------------------------------------------- AST

enum class ExprKind : std::uint8_t {
  constant, name, list, tuple, dict, attribute, subscript, slice, call, unary, binary, boolop, compare, ifexp, fstring,
};

enum class Op : std::uint8_t {
  add, sub, mul, div, floordiv, mod, pow,               // binary
  neg, pos, not_,                                         // unary
  and_, or_,                                              // boolop
  lt, le, gt, ge, eq, ne, in, not_in, is, is_not,         // compare
  none,
};

struct Expr;
using ExprPtr = std::unique_ptr<Expr>;

struct FStringPart {
  std::string literal;     // used when expr is null
  ExprPtr expr;
  char conversion = 0;     // 0, 'r', 's'
  std::string spec;
};

struct Expr {
  ExprKind kind = ExprKind::constant;
  Op op = Op::none;
  int line = 0, column = 0;
  int depth = 1;
  Value constant;
  int slot = -1;                     // name
  std::string text;                  // name / attribute
  std::vector<ExprPtr> children;     // operands; call: callee, args...; dict: k0, v0, k1, v1...
  std::vector<Op> ops;               // compare
  std::vector<std::string> keywords; // call: names of the trailing keyword args
  std::vector<FStringPart> parts;    // fstring
};

enum class StmtKind : std::uint8_t { expr, assign, augassign, if_, for_, break_, continue_, pass };

struct Stmt;
using StmtPtr = std::unique_ptr<Stmt>;
using Block = std::vector<StmtPtr>;

struct Stmt {
  StmtKind kind = StmtKind::pass;
  Op op = Op::none;  // augassign
  int line = 0, column = 0;
  std::vector<ExprPtr> targets;   // assign: each target (a = b = v); augassign/for: one
  ExprPtr value;                  // assign/augassign/expr value; for: iterable
  std::vector<ExprPtr> conditions;  // if/elif conditions
  std::vector<Block> bodies;        // if: one per condition, plus else; for: body
};

struct NameUse {
  int line = 0, column = 0;
};

}  // namespace vireskill::lmp

namespace vireskill::lmp {

class Program {
 public:
  std::uint64_t id = 0;  // unique per parse: keys the per-thread cache of name bindings
  std::string source;
  Block body;
  std::vector<std::string> slot_names;
  std::vector<bool> slot_assigned;   // some statement assigns this name
  std::vector<NameUse> first_use;    // where a name is first read (for errors)
  std::vector<bool> slot_read;

  /// The source line `line` (1-based), for error messages.
  [[nodiscard]] std::string_view source_line(int line) const;
};

/// Parse (lexer + parser + validation); throws Failure.
std::shared_ptr<Program> parse_program(std::string_view source, const Budgets& budgets);

/// "line 3, column 5: msg\n    <source line>\n    ^"
std::string located_message(const Program* program, int line, int column, std::string_view message);

/// Builtins visible to every program (len, range, np, ...); nullptr if absent.
const Value* find_builtin(std::string_view name);
/// Hint for a well-known name that is deliberately absent (eval, open, ...).
std::string_view forbidden_name_hint(std::string_view name);

}  // namespace vireskill::lmp

namespace vireskill::lmp {

__extension__ using Int128 = __int128;  // overflow-free range arithmetic (gcc and clang)

// Shared by the evaluator and the builtins (eval.cpp). All throw Failure.
void charge(CallContext& ctx, std::size_t bytes);
/// Charge steps for linear work over `elements` items (1 step per 16).
void charge_work(CallContext& ctx, std::size_t elements);
/// Number of elements of a range (saturating, overflow-free).
std::int64_t range_length(const detail::RangeData& r);
/// The elements of any iterable value (list, tuple, str, range, dict keys, array, host).
std::vector<Value> materialize(const Value& v, CallContext& ctx);
/// -1, 0, 1 with Python's ordering rules; code_error for unorderable types.
int compare_values(const Value& a, const Value& b, int depth = 0);
/// a <op> b for + - * / // % ** (numbers, strings, sequences, arrays).
Value binary_op(Op op, const Value& a, const Value& b, CallContext& ctx);
/// A method of a builtin type (list.append, dict.get, str.split, ...).
Value call_method(Value& self, const std::string& name, const CallArgs& args);
/// Whether `name` is a method of builtin type `kind` (for a clear error on `f = x.append`).
bool has_method(ValueKind kind, std::string_view name);
/// Throw the Error as a Failure (code kept).
[[noreturn]] void raise(Error error);
/// Unwrap a Result or throw its Error.
template <class T>
T unwrap(Result<T> r) {
  if (!r) raise(std::move(r).error());
  return std::move(r).value();
}
inline void unwrap(Result<void> r) {
  if (!r) raise(std::move(r).error());
}
/// Refuse to insert `inserted` into the container at `target` if that would
/// make the container contain itself (cycles are never allowed).
void check_no_cycle(const Value& inserted, const void* target, CallContext& ctx);
/// The payload address of a list/dict (identity for cycle checks).
const void* container_identity(const Value& v);

}  // namespace vireskill::lmp
