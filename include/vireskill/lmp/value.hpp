#pragma once
// Values seen by LMP programs, and the host-object protocol through which the
// embedding layer (voxel maps, object observations, execute(...)) exposes
// itself to them.
//
// A Value is a small handle: scalars are stored inline, strings/containers are
// reference counted (lists, dicts and arrays alias like Python's). Values are
// not thread-safe: one run owns the values it creates. Containers can never
// contain themselves (the interpreter refuses the insertion), so reference
// counting never leaks, and destruction of deeply nested values is iterative.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "vireskill/core/control.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/export.hpp"

namespace vireskill::lmp {

class Value;
class HostObject;
class CallContext;
struct CallArgs;

enum class ValueKind : std::uint8_t {
  none, boolean, integer, real, string, list, tuple, dict, slice, range, array, function, host,
};

/// Python's name for a kind ("int", "list", "NoneType"), for error messages.
VIRESKILL_EXPORT std::string_view kind_name(ValueKind kind) noexcept;

/// A host or builtin function: positional + keyword arguments in, a Value or
/// an Error out. An Error's code is kept (a host's cache_miss stays
/// cache_miss); its message gets the caller's line and column prepended.
using NativeFunction = std::function<Result<Value>(const CallArgs&)>;

namespace detail {
struct ListData;
struct TupleData;
struct DictData;
struct SliceData;
struct ArrayData;
struct FunctionData;
struct RangeData {
  std::int64_t start = 0, stop = 0, step = 1;
};
}  // namespace detail

class VIRESKILL_EXPORT Value {
 public:
  Value() = default;  ///< None
  Value(std::nullptr_t) {}                                   // NOLINT(implicit)
  Value(bool b) : data_(b) {}                                // NOLINT(implicit)
  Value(int i) : data_(static_cast<std::int64_t>(i)) {}      // NOLINT(implicit)
  Value(long i) : data_(static_cast<std::int64_t>(i)) {}     // NOLINT(implicit)
  Value(long long i) : data_(static_cast<std::int64_t>(i)) {}  // NOLINT(implicit)
  Value(double d) : data_(d) {}                              // NOLINT(implicit)
  Value(std::string s);                                      // NOLINT(implicit)
  Value(std::string_view s) : Value(std::string(s)) {}       // NOLINT(implicit)
  Value(const char* s) : Value(std::string(s)) {}            // NOLINT(implicit)
  Value(std::shared_ptr<HostObject> host);                   // NOLINT(implicit)

  static Value list(std::vector<Value> items);
  static Value tuple(std::vector<Value> items);
  /// Keys must be None/bool/int/float/str or tuples of those; later duplicates win.
  static Value dict(std::vector<std::pair<Value, Value>> items);
  static Value array(std::vector<double> values);
  static Value range(std::int64_t start, std::int64_t stop, std::int64_t step = 1);
  static Value slice(Value start, Value stop, Value step);
  /// A callable named `name` (the name appears in error messages).
  static Value function(std::string name, NativeFunction fn);

  [[nodiscard]] ValueKind kind() const noexcept { return static_cast<ValueKind>(data_.index()); }
  [[nodiscard]] std::string type_name() const;  ///< kind_name, or the host object's type name
  [[nodiscard]] bool is_none() const noexcept { return kind() == ValueKind::none; }
  /// bool, int or float (bool counts as a number, as in Python).
  [[nodiscard]] bool is_number() const noexcept {
    const auto k = kind();
    return k == ValueKind::boolean || k == ValueKind::integer || k == ValueKind::real;
  }

  // Accessors: calling the wrong one is a programmer error (std::bad_variant_access).
  // The number accessors are inline: the interpreter calls them for every operation.
  [[nodiscard]] bool as_bool() const { return std::get<bool>(data_); }
  [[nodiscard]] std::int64_t as_int() const {  ///< int or bool
    if (kind() == ValueKind::boolean) return std::get<bool>(data_) ? 1 : 0;
    return std::get<std::int64_t>(data_);
  }
  [[nodiscard]] double as_double() const {  ///< any number
    switch (kind()) {
      case ValueKind::boolean: return std::get<bool>(data_) ? 1.0 : 0.0;
      case ValueKind::integer: return static_cast<double>(std::get<std::int64_t>(data_));
      default: return std::get<double>(data_);
    }
  }
  [[nodiscard]] const std::string& as_string() const;
  [[nodiscard]] const std::vector<Value>& items() const;  ///< list or tuple elements
  [[nodiscard]] std::vector<Value>& list_items();          ///< mutable list elements
  [[nodiscard]] const std::vector<std::pair<Value, Value>>& dict_items() const;
  [[nodiscard]] const std::vector<double>& array_values() const;
  [[nodiscard]] std::vector<double>& mutable_array_values();
  [[nodiscard]] const detail::RangeData& range_data() const;
  [[nodiscard]] const Value& slice_start() const;
  [[nodiscard]] const Value& slice_stop() const;
  [[nodiscard]] const Value& slice_step() const;
  [[nodiscard]] HostObject* host() const;                  ///< nullptr unless kind() == host
  [[nodiscard]] const std::shared_ptr<HostObject>& host_ptr() const;
  [[nodiscard]] const std::string& function_name() const;
  [[nodiscard]] const NativeFunction& function_body() const;

  /// A dict lookup; nullptr when absent (or this is not a dict).
  [[nodiscard]] const Value* dict_find(const Value& key) const;

  /// Python's truth value. Arrays of length != 1 have none (false is returned;
  /// the interpreter reports that case as a code_error before asking).
  [[nodiscard]] bool truthy() const;
  /// Python repr()/str() (floats as Python prints them). Values nested deeper
  /// than 100 levels print as "[...]".
  [[nodiscard]] std::string repr() const;
  [[nodiscard]] std::string str() const;

  /// Structural equality with Python's numeric rules (1 == 1.0 == True).
  friend VIRESKILL_EXPORT bool operator==(const Value& a, const Value& b);

  /// The raw storage; used by the interpreter.
  using Storage = std::variant<std::monostate, bool, std::int64_t, double,
                               std::shared_ptr<const std::string>, std::shared_ptr<detail::ListData>,
                               std::shared_ptr<const detail::TupleData>, std::shared_ptr<detail::DictData>,
                               std::shared_ptr<const detail::SliceData>, detail::RangeData,
                               std::shared_ptr<detail::ArrayData>, std::shared_ptr<const detail::FunctionData>,
                               std::shared_ptr<HostObject>>;
  [[nodiscard]] const Storage& storage() const noexcept { return data_; }
  [[nodiscard]] Storage& storage() noexcept { return data_; }

 private:
  Storage data_;
};

struct KeywordArg {
  std::string_view name;
  Value value;
};

/// What a native function receives. The spans are valid for the call only:
/// copy any Value you keep beyond it.
struct CallArgs {
  std::span<const Value> positional;
  std::span<const KeywordArg> keywords;
  CallContext& context;

  /// The keyword argument `name`, or nullptr.
  [[nodiscard]] VIRESKILL_EXPORT const Value* keyword(std::string_view name) const;
  /// code_error unless there are min..max positional args and every keyword is
  /// in `allowed_keywords`; `function` names the callee in the message.
  [[nodiscard]] VIRESKILL_EXPORT Result<void> expect(std::string_view function, std::size_t min_positional,
                                                     std::size_t max_positional,
                                                     std::initializer_list<std::string_view> allowed_keywords = {}) const;
};

/// The run a native function is called from: lets hosts write to the run's
/// print log, charge memory to its budget, and honour its stop token/deadline.
class VIRESKILL_EXPORT CallContext {
 public:
  virtual ~CallContext() = default;
  /// Append one line to the run's print log (counted against the memory budget).
  virtual void print(std::string_view line) = 0;
  /// The run's control (stop token and deadline): long host calls should poll it.
  [[nodiscard]] virtual const CallControl& control() const = 0;
  /// Charge `bytes` to the run's memory budget; a code_error when it is spent.
  virtual Result<void> charge_memory(std::size_t bytes) = 0;
};

/// One component of a subscript: `m[3]` has one single part, `m[a:b, :, z]`
/// has slice, slice, single. Numbers may be int or float (hosts decide how
/// to round); slice bounds may also be None.
struct IndexPart {
  enum class Kind : std::uint8_t { single, slice };
  Kind kind = Kind::single;
  Value index;              ///< the number, for single
  Value start, stop, step;  ///< for slice (each None or a number)
};

/// Split a subscript key (number, slice, or tuple of those) into parts;
/// code_error naming the offending component otherwise.
VIRESKILL_EXPORT Result<std::vector<IndexPart>> split_index(const Value& key);

/// A resolved index component: the half-open range [start, stop) with `step`.
struct IndexRange {
  std::int64_t start = 0;
  std::int64_t stop = 0;
  std::int64_t step = 1;
};

/// How resolve_index treats numbers.
struct IndexResolution {
  bool round_floats = true;    ///< round-half-even floats (VoxPoser's maps); false: floats are a code_error
  bool clamp_singles = true;   ///< clamp single indices into [0, length); false: out_of_range is a code_error
};

/// Resolve one part against an axis of `length` elements, with Python's
/// negative-index and slice rules. Step 0 is a code_error.
VIRESKILL_EXPORT Result<IndexRange> resolve_index(const IndexPart& part, std::int64_t length,
                                                  const IndexResolution& how = {});

/// The host-object protocol. The embedding layer derives from this to expose
/// voxel maps, object observations and callables to programs. Every hook has
/// a default that reports a code_error ("'<type>' object has no attribute
/// 'x'", "... is not subscriptable"), so a host implements only what it
/// supports. Hooks run on the thread that runs the program. Attribute names
/// starting with '_' never reach get_attr (the compiler rejects them).
class VIRESKILL_EXPORT HostObject {
 public:
  HostObject() = default;
  HostObject(const HostObject&) = delete;
  HostObject& operator=(const HostObject&) = delete;
  virtual ~HostObject() = default;

  /// Shown in error messages and repr: "voxel map", "object observation".
  [[nodiscard]] virtual std::string type_name() const = 0;
  virtual Result<Value> get_attr(std::string_view name, CallContext& context);
  virtual Result<Value> get_item(const Value& key, CallContext& context);
  virtual Result<void> set_item(const Value& key, const Value& value, CallContext& context);
  virtual Result<Value> call(const CallArgs& args);
  virtual Result<std::int64_t> length(CallContext& context);
  /// The elements a `for` loop visits (called once per loop).
  virtual Result<std::vector<Value>> iterate(CallContext& context);
  /// repr() of the object; default "<type_name>".
  [[nodiscard]] virtual std::string repr() const;
};

}  // namespace vireskill::lmp
