// The tree-walking evaluator: statements, expressions, operators, subscripts,
// calls, and the budgets that keep a hostile program from hanging or
// exhausting the host.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <new>
#include <unordered_set>

#include "lmp/internal.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill::lmp {

[[noreturn]] void raise(Error error) { throw Failure{std::move(error), 0, 0}; }

namespace {

enum class Flow : std::uint8_t { normal, break_, continue_ };

class RunState final : public CallContext {
 public:
  RunState(const RunOptions& options, RunResult& result) : options_(options), budgets_(options.budgets), result_(result) {}

  void print(std::string_view line) override {
    charge(*this, line.size() + sizeof(std::string));
    if (result_.printed.size() >= budgets_.max_print_lines) {
      if (!print_truncated_) result_.printed.emplace_back("... (print log truncated)");
      print_truncated_ = true;
      return;
    }
    result_.printed.emplace_back(line);
  }
  const CallControl& control() const override { return options_.control; }
  Result<void> charge_memory(std::size_t bytes) override {
    if (bytes > budgets_.max_memory_bytes || result_.stats.memory_bytes > budgets_.max_memory_bytes - bytes)
      return make_error(ErrorCode::code_error,
                        "memory budget exceeded (the program tried to allocate more than " +
                            std::to_string(budgets_.max_memory_bytes / 1024) +
                            " KiB of strings/lists). Hint: build smaller values; voxel maps are edited in place "
                            "through their subscripts");
    result_.stats.memory_bytes += bytes;
    return ok();
  }

  // Steps are counted here (not in the result) so the hot path touches one
  // member; finish() writes the count back.
  [[gnu::always_inline]] void step(std::int64_t n = 1) {
    steps_ += n;
    if (steps_ > max_steps_) [[unlikely]]
      step_budget_spent();
    if ((steps_ & 255) == 0 || n > 255) [[unlikely]]
      poll();
  }
  [[noreturn]] void step_budget_spent() const {
    raise(make_error(ErrorCode::code_error, "step budget exceeded (more than " + std::to_string(budgets_.max_steps) +
                                                " evaluation steps). Hint: the program does too much work; "
                                                "use fewer or shorter loops"));
  }
  void finish() { result_.stats.steps = steps_; }
  void poll() const {
    if (options_.control.stop_requested()) raise(make_error(ErrorCode::cancelled, "the run was cancelled"));
    if (options_.control.expired())
      raise(make_error(ErrorCode::deadline_exceeded, "the run passed its deadline"));
  }
  void loop_iteration() {
    if (++result_.stats.loop_iterations > budgets_.max_loop_iterations)
      raise(make_error(ErrorCode::code_error,
                       "loop budget exceeded (more than " + std::to_string(budgets_.max_loop_iterations) +
                           " loop iterations in total). Hint: loops must be short; a loop that appends to the "
                           "list it iterates never ends"));
  }

  const RunOptions& options_;
  const Budgets& budgets_;
  RunResult& result_;
  std::int64_t steps_ = 0;
  const std::int64_t max_steps_ = static_cast<std::int64_t>(budgets_.max_steps);
  bool print_truncated_ = false;
};

RunState& state_of(CallContext& ctx) { return static_cast<RunState&>(ctx); }

}  // namespace

void charge_work(CallContext& ctx, std::size_t elements) {
  if (elements >= 16) state_of(ctx).step(static_cast<std::int64_t>(std::min<std::size_t>(elements / 16, 1u << 30)));
}

std::int64_t range_length(const detail::RangeData& r) {
  const Int128 start = r.start, stop = r.stop, step = r.step;
  Int128 n = 0;
  if (step > 0 && stop > start) n = (stop - start + step - 1) / step;
  if (step < 0 && start > stop) n = (start - stop - step - 1) / -step;
  return n > std::numeric_limits<std::int64_t>::max() ? std::numeric_limits<std::int64_t>::max()
                                                      : static_cast<std::int64_t>(n);
}

void charge(CallContext& ctx, std::size_t bytes) { unwrap(ctx.charge_memory(bytes)); }

const void* container_identity(const Value& v) {
  switch (v.kind()) {
    case ValueKind::list: return std::get<std::shared_ptr<detail::ListData>>(v.storage()).get();
    case ValueKind::dict: return std::get<std::shared_ptr<detail::DictData>>(v.storage()).get();
    case ValueKind::tuple: return std::get<std::shared_ptr<const detail::TupleData>>(v.storage()).get();
    default: return nullptr;
  }
}

void check_no_cycle(const Value& inserted, const void* target, CallContext& ctx) {
  const void* own = container_identity(inserted);
  if (!own) return;
  if (own == target)
    raise(make_error(ErrorCode::code_error, "a list or dict cannot contain itself. Hint: insert a copy, e.g. list(x)"));
  // The common case, a tuple or list of scalars: nothing below it to walk.
  if (inserted.kind() != ValueKind::dict) {
    const auto& items = inserted.items();
    if (std::none_of(items.begin(), items.end(), [](const Value& x) { return container_identity(x) != nullptr; })) {
      state_of(ctx).step(1);
      return;
    }
  }
  std::vector<const Value*> stack{&inserted};
  std::unordered_set<const void*> seen;
  std::int64_t visited = 0;
  while (!stack.empty()) {
    const Value* v = stack.back();
    stack.pop_back();
    const void* id = container_identity(*v);
    if (!id) continue;
    if (id == target)
      raise(make_error(ErrorCode::code_error, "a list or dict cannot contain itself. Hint: insert a copy, e.g. list(x)"));
    if (!seen.insert(id).second) continue;
    ++visited;
    if (v->kind() == ValueKind::dict) {
      for (const auto& [k, val] : v->dict_items()) stack.push_back(&val);
    } else {
      for (const auto& x : v->items()) stack.push_back(&x);
    }
  }
  state_of(ctx).step(visited);
}

std::vector<Value> materialize(const Value& v, CallContext& ctx) {
  std::vector<Value> out;
  switch (v.kind()) {
    case ValueKind::list:
    case ValueKind::tuple:
      charge(ctx, v.items().size() * sizeof(Value));
      return v.items();
    case ValueKind::string: {
      const auto& s = v.as_string();
      charge(ctx, s.size() * (sizeof(Value) + 32));
      out.reserve(s.size());
      for (char c : s) out.emplace_back(std::string(1, c));
      return out;
    }
    case ValueKind::range: {
      const auto& r = v.range_data();
      const std::int64_t n = range_length(r);
      if (n > static_cast<std::int64_t>(std::numeric_limits<std::size_t>::max() / sizeof(Value) / 2))
        charge(ctx, std::numeric_limits<std::size_t>::max());
      charge(ctx, static_cast<std::size_t>(n) * sizeof(Value));
      out.reserve(static_cast<std::size_t>(n));
      for (std::int64_t i = 0; i < n; ++i)
        out.emplace_back(static_cast<std::int64_t>(static_cast<Int128>(r.start) + static_cast<Int128>(i) * r.step));
      return out;
    }
    case ValueKind::dict:
      charge(ctx, v.dict_items().size() * sizeof(Value));
      for (const auto& [k, val] : v.dict_items()) out.push_back(k);
      return out;
    case ValueKind::array:
      charge(ctx, v.array_values().size() * sizeof(Value));
      for (double d : v.array_values()) out.emplace_back(d);
      return out;
    case ValueKind::host: {
      auto items = unwrap(v.host()->iterate(ctx));
      charge(ctx, items.size() * sizeof(Value));
      return items;
    }
    default:
      raise(make_error(ErrorCode::code_error, "'" + std::string(v.type_name()) + "' object is not iterable"));
  }
}

int compare_values(const Value& a, const Value& b, int depth) {
  if (depth > kMaxValueDepth) raise(make_error(ErrorCode::code_error, "values nested too deeply to compare"));
  if (a.is_number() && b.is_number()) {
    if (a.kind() != ValueKind::real && b.kind() != ValueKind::real) {
      const auto x = a.as_int(), y = b.as_int();
      return x < y ? -1 : x > y ? 1 : 0;
    }
    const double x = a.as_double(), y = b.as_double();
    return x < y ? -1 : x > y ? 1 : 0;  // NaN compares "equal" here; < and > are both false as in Python
  }
  if (a.kind() == ValueKind::string && b.kind() == ValueKind::string) {
    const int c = a.as_string().compare(b.as_string());
    return c < 0 ? -1 : c > 0 ? 1 : 0;
  }
  if (a.kind() == b.kind() && (a.kind() == ValueKind::list || a.kind() == ValueKind::tuple)) {
    const auto& x = a.items();
    const auto& y = b.items();
    for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
      if (x[i] == y[i]) continue;
      return compare_values(x[i], y[i], depth + 1);
    }
    return x.size() < y.size() ? -1 : x.size() > y.size() ? 1 : 0;
  }
  raise(make_error(ErrorCode::code_error, "cannot order values of type '" + std::string(a.type_name()) + "' and '" +
                                              std::string(b.type_name()) + "'"));
}

namespace {

std::string_view op_symbol(Op op) {
  switch (op) {
    case Op::add: return "+";
    case Op::sub: return "-";
    case Op::mul: return "*";
    case Op::div: return "/";
    case Op::floordiv: return "//";
    case Op::mod: return "%";
    case Op::pow: return "**";
    default: return "?";
  }
}

[[noreturn]] void overflow() {
  raise(make_error(ErrorCode::code_error, "integer overflow (integers are 64-bit). Hint: use floats for large values"));
}
[[noreturn]] void zero_division(Op op) {
  raise(make_error(ErrorCode::code_error,
                   op == Op::mod ? "integer modulo by zero" : "division by zero. Hint: check the divisor first"));
}

std::int64_t int_pow(std::int64_t base, std::int64_t exp) {
  std::int64_t result = 1;
  while (exp > 0) {
    if (exp & 1)
      if (__builtin_mul_overflow(result, base, &result)) overflow();
    exp >>= 1;
    if (exp && __builtin_mul_overflow(base, base, &base)) overflow();
  }
  return result;
}

double float_op(Op op, double x, double y) {
  switch (op) {
    case Op::add: return x + y;
    case Op::sub: return x - y;
    case Op::mul: return x * y;
    case Op::div:
      if (y == 0) zero_division(op);
      return x / y;
    case Op::floordiv:
      if (y == 0) zero_division(op);
      return std::floor(x / y);
    case Op::mod: {
      if (y == 0) zero_division(op);
      double m = std::fmod(x, y);
      if (m != 0 && ((m < 0) != (y < 0))) m += y;
      return m;
    }
    case Op::pow:
      if (x == 0 && y < 0) raise(make_error(ErrorCode::code_error, "0.0 cannot be raised to a negative power"));
      if (x < 0 && std::floor(y) != y)
        raise(make_error(ErrorCode::code_error, "a negative number cannot be raised to a fractional power"));
      return std::pow(x, y);
    default: return 0;
  }
}

Value number_op(Op op, const Value& a, const Value& b) {
  if (a.kind() == ValueKind::real || b.kind() == ValueKind::real || op == Op::div)
    return Value(float_op(op, a.as_double(), b.as_double()));
  const std::int64_t x = a.as_int(), y = b.as_int();
  std::int64_t r = 0;
  switch (op) {
    case Op::add:
      if (__builtin_add_overflow(x, y, &r)) overflow();
      return Value(r);
    case Op::sub:
      if (__builtin_sub_overflow(x, y, &r)) overflow();
      return Value(r);
    case Op::mul:
      if (__builtin_mul_overflow(x, y, &r)) overflow();
      return Value(r);
    case Op::floordiv: {
      if (y == 0) zero_division(op);
      if (x == std::numeric_limits<std::int64_t>::min() && y == -1) overflow();
      std::int64_t q = x / y;
      if ((x % y != 0) && ((x < 0) != (y < 0))) --q;
      return Value(q);
    }
    case Op::mod: {
      if (y == 0) zero_division(op);
      if (y == -1) return Value(std::int64_t{0});
      std::int64_t m = x % y;
      if (m != 0 && ((m < 0) != (y < 0))) m += y;
      return Value(m);
    }
    case Op::pow:
      if (y < 0) return Value(float_op(op, static_cast<double>(x), static_cast<double>(y)));
      return Value(int_pow(x, y));
    default: return Value();
  }
}

Value repeat(const Value& seq, std::int64_t n, CallContext& ctx) {
  if (n < 0) n = 0;
  // An empty sequence repeated 10**9 times is still empty: do not loop (found by the fuzzer).
  const bool empty = seq.kind() == ValueKind::string ? seq.as_string().empty() : seq.items().empty();
  if (empty) n = 0;
  if (seq.kind() == ValueKind::string) {
    const auto& s = seq.as_string();
    if (!s.empty() && static_cast<std::uint64_t>(n) > (std::numeric_limits<std::size_t>::max() / 4) / s.size())
      charge(ctx, std::numeric_limits<std::size_t>::max());
    const std::size_t total = s.size() * static_cast<std::size_t>(n);
    charge(ctx, total);
    std::string out;
    out.reserve(total);
    for (std::int64_t i = 0; i < n; ++i) out += s;
    return Value(std::move(out));
  }
  const auto& items = seq.items();
  if (!items.empty() &&
      static_cast<std::uint64_t>(n) > (std::numeric_limits<std::size_t>::max() / 4 / sizeof(Value)) / items.size())
    charge(ctx, std::numeric_limits<std::size_t>::max());
  const std::size_t total = items.size() * static_cast<std::size_t>(n);
  charge(ctx, total * sizeof(Value));
  std::vector<Value> out;
  out.reserve(total);
  for (std::int64_t i = 0; i < n; ++i) out.insert(out.end(), items.begin(), items.end());
  return seq.kind() == ValueKind::list ? Value::list(std::move(out)) : Value::tuple(std::move(out));
}

Value array_op(Op op, const Value& a, const Value& b, CallContext& ctx) {
  auto vec = [&](const Value& v) -> std::vector<double> {
    if (v.kind() == ValueKind::array) return v.array_values();
    if (v.is_number()) return {v.as_double()};
    std::vector<double> out;
    for (const auto& x : materialize(v, ctx)) {
      if (!x.is_number())
        raise(make_error(ErrorCode::code_error, "array arithmetic needs numbers, got '" + std::string(x.type_name()) + "'"));
      out.push_back(x.as_double());
    }
    return out;
  };
  const std::vector<double> x = vec(a), y = vec(b);
  // numpy broadcasting for 1-D: equal sizes, or one side of size 1 (which may meet size 0).
  const std::size_t n = x.size() == y.size() ? x.size() : x.size() == 1 ? y.size() : x.size();
  if (x.size() != y.size() && x.size() != 1 && y.size() != 1)
    raise(make_error(ErrorCode::code_error, "operands could not be broadcast together with shapes (" +
                                                std::to_string(x.size()) + ",) (" + std::to_string(y.size()) + ",)"));
  charge(ctx, n * sizeof(double));
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double p = x[x.size() == 1 ? 0 : i], q = y[y.size() == 1 ? 0 : i];
    if ((op == Op::div || op == Op::floordiv || op == Op::mod) && q == 0) {
      // numpy gives inf/nan with a warning; a planner should not silently get inf.
      zero_division(op);
    }
    out[i] = float_op(op, p, q);
  }
  return Value::array(std::move(out));
}

bool is_sequence(const Value& v) { return v.kind() == ValueKind::list || v.kind() == ValueKind::tuple; }

}  // namespace

Value binary_op(Op op, const Value& a, const Value& b, CallContext& ctx) {
  if (a.is_number() && b.is_number()) return number_op(op, a, b);
  if (a.kind() == ValueKind::array || b.kind() == ValueKind::array) {
    const Value& other = a.kind() == ValueKind::array ? b : a;
    if (other.is_number() || other.kind() == ValueKind::array || is_sequence(other)) return array_op(op, a, b, ctx);
  }
  if (op == Op::add) {
    if (a.kind() == ValueKind::string && b.kind() == ValueKind::string) {
      charge(ctx, a.as_string().size() + b.as_string().size());
      return Value(a.as_string() + b.as_string());
    }
    if (a.kind() == b.kind() && is_sequence(a)) {
      charge(ctx, (a.items().size() + b.items().size()) * sizeof(Value));
      std::vector<Value> out = a.items();
      out.insert(out.end(), b.items().begin(), b.items().end());
      return a.kind() == ValueKind::list ? Value::list(std::move(out)) : Value::tuple(std::move(out));
    }
  }
  if (op == Op::mul) {
    if ((a.kind() == ValueKind::string || is_sequence(a)) && (b.kind() == ValueKind::integer || b.kind() == ValueKind::boolean))
      return repeat(a, b.as_int(), ctx);
    if ((b.kind() == ValueKind::string || is_sequence(b)) && (a.kind() == ValueKind::integer || a.kind() == ValueKind::boolean))
      return repeat(b, a.as_int(), ctx);
  }
  std::string hint;
  if ((a.kind() == ValueKind::string) != (b.kind() == ValueKind::string) && op == Op::add)
    hint = ". Hint: use an f-string, e.g. f\"{x} cm\"";
  if (is_sequence(a) && b.is_number() && op != Op::mul) hint = ". Hint: use np.array(x) for element-wise arithmetic";
  raise(make_error(ErrorCode::code_error, "unsupported operand types for " + std::string(op_symbol(op)) + ": '" +
                                              std::string(a.type_name()) + "' and '" + std::string(b.type_name()) +
                                              "'" + hint));
}

namespace {

std::int64_t normalise_index(std::int64_t i, std::size_t size, std::string_view what) {
  const auto n = static_cast<std::int64_t>(size);
  if (i < 0) i += n;
  if (i < 0 || i >= n)
    raise(make_error(ErrorCode::code_error, std::string(what) + " index out of range (index " + std::to_string(i < 0 ? i - n : i) +
                                                ", length " + std::to_string(n) + ")"));
  return i;
}

std::int64_t plain_index(const Value& key, std::string_view what) {
  if (key.kind() == ValueKind::integer || key.kind() == ValueKind::boolean) return key.as_int();
  raise(make_error(ErrorCode::code_error, std::string(what) + " indices must be integers or slices, not " +
                                              std::string(key.type_name()) +
                                              (key.kind() == ValueKind::real ? ". Hint: use int(x) or round(x)" : "")));
}

IndexRange slice_range(const Value& key, std::size_t size) {
  IndexPart part{IndexPart::Kind::slice, {}, key.slice_start(), key.slice_stop(), key.slice_step()};
  for (const Value* b : {&part.start, &part.stop, &part.step})
    if (!b->is_none() && b->kind() != ValueKind::integer && b->kind() != ValueKind::boolean)
      raise(make_error(ErrorCode::code_error, "slice indices must be integers or None"));
  return unwrap(resolve_index(part, static_cast<std::int64_t>(size), IndexResolution{false, false}));
}

std::vector<std::size_t> slice_positions(const IndexRange& r) {
  std::vector<std::size_t> out;
  if (r.step > 0)
    for (std::int64_t i = r.start; i < r.stop; i += r.step) out.push_back(static_cast<std::size_t>(i));
  else
    for (std::int64_t i = r.start; i > r.stop; i += r.step) out.push_back(static_cast<std::size_t>(i));
  return out;
}

Value get_item(const Value& obj, const Value& key, CallContext& ctx) {
  switch (obj.kind()) {
    case ValueKind::list:
    case ValueKind::tuple: {
      const auto& items = obj.items();
      if (key.kind() == ValueKind::slice) {
        std::vector<Value> out;
        const auto pos = slice_positions(slice_range(key, items.size()));
        charge(ctx, pos.size() * sizeof(Value));
        for (auto p : pos) out.push_back(items[p]);
        return obj.kind() == ValueKind::list ? Value::list(std::move(out)) : Value::tuple(std::move(out));
      }
      return items[static_cast<std::size_t>(normalise_index(plain_index(key, obj.type_name()), items.size(), obj.type_name()))];
    }
    case ValueKind::string: {
      const auto& s = obj.as_string();
      if (key.kind() == ValueKind::slice) {
        std::string out;
        for (auto p : slice_positions(slice_range(key, s.size()))) out.push_back(s[p]);
        charge(ctx, out.size());
        return Value(std::move(out));
      }
      return Value(std::string(1, s[static_cast<std::size_t>(normalise_index(plain_index(key, "string"), s.size(), "string"))]));
    }
    case ValueKind::array: {
      const auto& a = obj.array_values();
      if (key.kind() == ValueKind::slice) {
        std::vector<double> out;
        for (auto p : slice_positions(slice_range(key, a.size()))) out.push_back(a[p]);
        charge(ctx, out.size() * sizeof(double));
        return Value::array(std::move(out));
      }
      if (key.kind() == ValueKind::tuple)
        raise(make_error(ErrorCode::code_error, "np arrays here are 1-D: index them with one integer"));
      return Value(a[static_cast<std::size_t>(normalise_index(plain_index(key, "array"), a.size(), "array"))]);
    }
    case ValueKind::dict: {
      if (!is_hashable(key)) raise(make_error(ErrorCode::code_error, "unhashable type: '" + std::string(key.type_name()) + "'"));
      charge_work(ctx, obj.dict_items().size());
      if (const Value* v = obj.dict_find(key)) return *v;
      raise(make_error(ErrorCode::code_error, "key " + key.repr() + " is not in the dict. Hint: use d.get(key, default)"));
    }
    case ValueKind::range: {
      const auto& r = obj.range_data();
      const auto all = materialize(obj, ctx);
      (void)r;
      return get_item(Value::list(all), key, ctx);
    }
    case ValueKind::host: return unwrap(obj.host()->get_item(key, ctx));
    default:
      raise(make_error(ErrorCode::code_error, "'" + std::string(obj.type_name()) + "' object is not subscriptable"));
  }
}

void set_item(Value& obj, const Value& key, const Value& value, CallContext& ctx) {
  switch (obj.kind()) {
    case ValueKind::list: {
      auto& items = obj.list_items();
      if (key.kind() == ValueKind::slice) {
        const IndexRange r = slice_range(key, items.size());
        std::vector<Value> src = materialize(value, ctx);
        for (const auto& v : src) check_no_cycle(v, container_identity(obj), ctx);
        if (r.step == 1) {
          const auto b = static_cast<std::size_t>(r.start);
          const auto e = static_cast<std::size_t>(std::max(r.start, r.stop));
          charge(ctx, src.size() * sizeof(Value));
          items.erase(items.begin() + static_cast<std::ptrdiff_t>(b), items.begin() + static_cast<std::ptrdiff_t>(e));
          items.insert(items.begin() + static_cast<std::ptrdiff_t>(b), src.begin(), src.end());
          return;
        }
        const auto pos = slice_positions(r);
        if (pos.size() != src.size())
          raise(make_error(ErrorCode::code_error, "attempt to assign a sequence of size " + std::to_string(src.size()) +
                                                      " to an extended slice of size " + std::to_string(pos.size())));
        for (std::size_t i = 0; i < pos.size(); ++i) items[pos[i]] = src[i];
        return;
      }
      check_no_cycle(value, container_identity(obj), ctx);
      items[static_cast<std::size_t>(normalise_index(plain_index(key, "list"), items.size(), "list assignment"))] = value;
      return;
    }
    case ValueKind::dict: {
      if (!is_hashable(key)) raise(make_error(ErrorCode::code_error, "unhashable type: '" + std::string(key.type_name()) + "'"));
      check_no_cycle(value, container_identity(obj), ctx);
      auto& d = *std::get<std::shared_ptr<detail::DictData>>(obj.storage());
      const bool fresh = d.find(key) == nullptr;
      if (fresh) charge(ctx, 2 * sizeof(Value));
      state_of(ctx).step(static_cast<std::int64_t>(d.items.size() / 16));  // lookups are linear
      d.set(key, value);
      return;
    }
    case ValueKind::array: {
      auto& a = obj.mutable_array_values();
      if (key.kind() == ValueKind::slice) {
        const auto pos = slice_positions(slice_range(key, a.size()));
        if (value.is_number()) {
          for (auto p : pos) a[p] = value.as_double();
          return;
        }
        const auto src = materialize(value, ctx);
        if (src.size() != pos.size())
          raise(make_error(ErrorCode::code_error, "could not broadcast " + std::to_string(src.size()) +
                                                      " values into a slice of " + std::to_string(pos.size())));
        for (std::size_t i = 0; i < pos.size(); ++i) {
          if (!src[i].is_number()) raise(make_error(ErrorCode::code_error, "array elements must be numbers"));
          a[pos[i]] = src[i].as_double();
        }
        return;
      }
      if (!value.is_number())
        raise(make_error(ErrorCode::code_error, "array elements must be numbers, not " + std::string(value.type_name())));
      a[static_cast<std::size_t>(normalise_index(plain_index(key, "array"), a.size(), "array assignment"))] = value.as_double();
      return;
    }
    case ValueKind::host: unwrap(obj.host()->set_item(key, value, ctx)); return;
    default:
      raise(make_error(ErrorCode::code_error, "'" + std::string(obj.type_name()) +
                                                  "' object does not support item assignment" +
                                                  (obj.kind() == ValueKind::tuple ? ". Hint: use a list" : "")));
  }
}

bool contains(const Value& container, const Value& item, CallContext& ctx) {
  switch (container.kind()) {
    case ValueKind::string:
      if (item.kind() != ValueKind::string)
        raise(make_error(ErrorCode::code_error, "'in <string>' requires a string on the left"));
      charge_work(ctx, container.as_string().size() / 4);
      return container.as_string().find(item.as_string()) != std::string::npos;
    case ValueKind::list:
    case ValueKind::tuple:
      state_of(ctx).step(static_cast<std::int64_t>(container.items().size() / 16));
      for (const auto& x : container.items())
        if (x == item) return true;
      return false;
    case ValueKind::dict:
      charge_work(ctx, container.dict_items().size());
      return container.dict_find(item) != nullptr;
    case ValueKind::array:
      for (double d : container.array_values())
        if (item.is_number() && d == item.as_double()) return true;
      return false;
    case ValueKind::range: {
      if (!item.is_number()) return false;
      const auto& r = container.range_data();
      std::int64_t xi = 0;
      if (item.kind() == ValueKind::real) {
        const double d = item.as_double();
        if (std::floor(d) != d || std::fabs(d) >= 9.2e18) return false;
        xi = static_cast<std::int64_t>(d);
      } else {
        xi = item.as_int();
      }
      if (r.step > 0 ? (xi < r.start || xi >= r.stop) : (xi > r.start || xi <= r.stop)) return false;
      return (static_cast<Int128>(xi) - r.start) % r.step == 0;
    }
    default: {
      for (const auto& x : materialize(container, ctx))
        if (x == item) return true;
      return false;
    }
  }
}

bool identical(const Value& a, const Value& b) {
  if (a.kind() != b.kind()) return false;
  if (a.is_none()) return true;
  if (const void* id = container_identity(a)) return id == container_identity(b);
  if (a.kind() == ValueKind::host) return a.host() == b.host();
  return a == b;
}

// ---------------------------------------------------------------- format specs

std::string apply_format_spec(const Value& v, std::string_view spec) {
  // [[fill]align][sign][0][width][,][.precision][type]
  char fill = ' ', align = 0, sign = '-', type = 0;
  bool zero = false, thousands = false;
  int width = 0, precision = -1;
  std::size_t i = 0;
  auto is_align = [](char c) { return c == '<' || c == '>' || c == '^' || c == '='; };
  if (spec.size() >= 2 && is_align(spec[1])) {
    fill = spec[0];
    align = spec[1];
    i = 2;
  } else if (!spec.empty() && is_align(spec[0])) {
    align = spec[0];
    i = 1;
  }
  if (i < spec.size() && (spec[i] == '+' || spec[i] == '-' || spec[i] == ' ')) sign = spec[i++];
  if (i < spec.size() && spec[i] == '0') {
    zero = true;
    ++i;
  }
  while (i < spec.size() && std::isdigit(static_cast<unsigned char>(spec[i]))) {
    width = width * 10 + (spec[i++] - '0');
    if (width > 1000) raise(make_error(ErrorCode::code_error, "format width is too large (at most 1000)"));
  }
  if (i < spec.size() && (spec[i] == ',' || spec[i] == '_')) {
    thousands = true;
    ++i;
  }
  if (i < spec.size() && spec[i] == '.') {
    ++i;
    precision = 0;
    if (i >= spec.size() || !std::isdigit(static_cast<unsigned char>(spec[i])))
      raise(make_error(ErrorCode::code_error, "format specifier missing precision"));
    while (i < spec.size() && std::isdigit(static_cast<unsigned char>(spec[i]))) {
      precision = precision * 10 + (spec[i++] - '0');
      if (precision > 100) raise(make_error(ErrorCode::code_error, "format precision is too large (at most 100)"));
    }
  }
  if (i < spec.size()) type = spec[i++];
  if (i != spec.size())
    raise(make_error(ErrorCode::code_error, "invalid format specifier '" + std::string(spec) +
                                                "'. Hint: use simple specs like :.2f, :d, :>8, :.1%"));
  std::string body;
  bool numeric = false;
  if (type == 's' || (type == 0 && !v.is_number())) {
    if (type == 's' && v.kind() != ValueKind::string)
      raise(make_error(ErrorCode::code_error, "unknown format code 's' for object of type '" + std::string(v.type_name()) + "'"));
    body = v.str();
    if (precision >= 0 && body.size() > static_cast<std::size_t>(precision)) body.resize(static_cast<std::size_t>(precision));
  } else {
    if (!v.is_number())
      raise(make_error(ErrorCode::code_error, "unknown format code '" + std::string(1, type) + "' for object of type '" +
                                                  std::string(v.type_name()) + "'"));
    numeric = true;
    const bool is_int = v.kind() != ValueKind::real;
    char buf[512];
    if (type == 'd') {
      if (!is_int) raise(make_error(ErrorCode::code_error, "unknown format code 'd' for object of type 'float'. Hint: use :.0f or int(x)"));
      std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v.as_int()));
    } else if (type == 'f' || type == 'F' || type == 'e' || type == 'E' || type == 'g' || type == 'G' || type == '%') {
      double d = v.as_double();
      const int p = precision < 0 ? 6 : precision;
      if (type == '%') {
        std::snprintf(buf, sizeof buf, "%.*f%%", p, d * 100.0);
      } else {
        const char fmt[] = {'%', '.', '*', type, 0};
        std::snprintf(buf, sizeof buf, fmt, p, d);
      }
    } else if (type == 0) {
      if (precision >= 0 && !is_int) std::snprintf(buf, sizeof buf, "%.*g", precision == 0 ? 1 : precision, v.as_double());
      else std::snprintf(buf, sizeof buf, "%s", v.str().c_str());
    } else {
      raise(make_error(ErrorCode::code_error, "unknown format code '" + std::string(1, type) + "'"));
    }
    body = buf;
    if (thousands) {
      std::size_t start = (body[0] == '-') ? 1 : 0;
      std::size_t end = body.find_first_not_of("0123456789", start);
      if (end == std::string::npos) end = body.size();
      for (std::ptrdiff_t k = static_cast<std::ptrdiff_t>(end) - 3; k > static_cast<std::ptrdiff_t>(start); k -= 3)
        body.insert(static_cast<std::size_t>(k), 1, ',');
    }
    if (sign != '-' && body[0] != '-') body.insert(body.begin(), sign);
  }
  if (static_cast<int>(body.size()) >= width) return body;
  const std::size_t pad = static_cast<std::size_t>(width) - body.size();
  if (zero && numeric && align == 0) {
    const std::size_t at = (body[0] == '-' || body[0] == '+' || body[0] == ' ') ? 1 : 0;
    body.insert(at, pad, '0');
    return body;
  }
  if (align == 0) align = numeric ? '>' : '<';
  if (align == '<') return body + std::string(pad, fill);
  if (align == '^') return std::string(pad / 2, fill) + body + std::string(pad - pad / 2, fill);
  return std::string(pad, fill) + body;
}

// ---------------------------------------------------------------- the runner

class Runner {
 public:
  explicit Runner(RunState& state) : state_(state) {}

  std::vector<Value> slots;
  std::vector<std::uint8_t> bound;
  int line = 0, column = 0;

  void run_block(const Block& block) {
    const Flow f = exec_block(block);
    (void)f;  // break/continue outside a loop are refused by the parser
  }

 private:
  RunState& state_;

  void at(const Expr& e) {
    line = e.line;
    column = e.column;
  }

  Flow exec_block(const Block& block) {
    for (const auto& s : block) {
      const Flow f = exec(*s);
      if (f != Flow::normal) return f;
    }
    return Flow::normal;
  }

  Flow exec(const Stmt& s) {
    state_.step();
    line = s.line;
    column = s.column;
    switch (s.kind) {
      case StmtKind::expr: (void)eval(*s.value); return Flow::normal;
      case StmtKind::assign: {
        Value v = eval(*s.value);
        const std::size_t n = s.targets.size();
        for (std::size_t i = 0; i + 1 < n; ++i) assign(*s.targets[i], v);
        assign(*s.targets[n - 1], std::move(v));
        return Flow::normal;
      }
      case StmtKind::augassign: return exec_augassign(s);
      case StmtKind::if_: {
        for (std::size_t i = 0; i < s.conditions.size(); ++i)
          if (truth(eval(*s.conditions[i]), *s.conditions[i])) return exec_block(s.bodies[i]);
        if (s.bodies.size() > s.conditions.size()) return exec_block(s.bodies.back());
        return Flow::normal;
      }
      case StmtKind::for_: return exec_for(s);
      case StmtKind::break_: return Flow::break_;
      case StmtKind::continue_: return Flow::continue_;
      case StmtKind::pass: return Flow::normal;
    }
    return Flow::normal;
  }

  Flow exec_augassign(const Stmt& s) {
    const Expr& target = *s.targets.front();
    if (target.kind == ExprKind::name) {
      Value current = load(target);
      Value rhs = eval(*s.value);
      at(target);
      // Python's += on a list extends it in place (aliases see the change).
      if (s.op == Op::add && current.kind() == ValueKind::list) {
        auto extra = materialize(rhs, state_);
        for (const auto& v : extra) check_no_cycle(v, container_identity(current), state_);
        auto& items = current.list_items();
        items.insert(items.end(), extra.begin(), extra.end());
        store(target.slot, std::move(current));
        return Flow::normal;
      }
      store(target.slot, binary_op(s.op, current, rhs, state_));
      return Flow::normal;
    }
    // subscript: evaluate container and key once
    Value obj = eval(*target.children[0]);
    Value key = eval(*target.children[1]);
    Value rhs = eval(*s.value);
    at(target);
    Value current = get_item(obj, key, state_);
    set_item(obj, key, binary_op(s.op, current, rhs, state_), state_);
    return Flow::normal;
  }

  Flow exec_for(const Stmt& s) {
    Value iterable = eval(*s.value);
    const Expr& target = *s.targets.front();
    const Block& body = s.bodies.front();
    auto iterate_one = [&](Value item) -> bool {  // false: break
      state_.loop_iteration();
      assign(target, std::move(item));
      return exec_block(body) != Flow::break_;
    };
    line = s.line;
    column = s.column;
    switch (iterable.kind()) {
      case ValueKind::range: {
        const auto r = iterable.range_data();
        for (std::int64_t i = r.start; r.step > 0 ? i < r.stop : i > r.stop; i += r.step) {
          if (!iterate_one(Value(i))) break;
          if (r.step > 0 ? i > std::numeric_limits<std::int64_t>::max() - r.step
                         : i < std::numeric_limits<std::int64_t>::min() - r.step)
            break;
        }
        return Flow::normal;
      }
      case ValueKind::list: {
        // Like Python: index-based, so appending inside the loop extends it
        // (and the loop budget stops a loop that never ends).
        for (std::size_t i = 0; i < iterable.items().size(); ++i) {
          if (!iterate_one(iterable.items()[i])) break;
        }
        return Flow::normal;
      }
      default: {
        const auto items = materialize(iterable, state_);
        for (const auto& item : items)
          if (!iterate_one(item)) break;
        return Flow::normal;
      }
    }
  }

  void store(int slot, Value v) {
    slots[static_cast<std::size_t>(slot)] = std::move(v);
    bound[static_cast<std::size_t>(slot)] = 1;
  }

  const Value& load(const Expr& e) {
    const auto s = static_cast<std::size_t>(e.slot);
    if (!bound[s]) {
      at(e);
      raise(make_error(ErrorCode::code_error, "name '" + e.text + "' is used before it is assigned"));
    }
    return slots[s];
  }

  void assign(const Expr& target, Value v) {
    switch (target.kind) {
      case ExprKind::name: store(target.slot, std::move(v)); return;
      case ExprKind::tuple:
      case ExprKind::list: {
        at(target);
        if (v.kind() == ValueKind::host || v.kind() == ValueKind::string || v.kind() == ValueKind::dict ||
            v.kind() == ValueKind::list || v.kind() == ValueKind::tuple || v.kind() == ValueKind::array ||
            v.kind() == ValueKind::range) {
          // A tuple's or list's own items (v keeps them alive); anything else materialised.
          std::vector<Value> materialised;
          const bool sequence = v.kind() == ValueKind::tuple || v.kind() == ValueKind::list;
          if (!sequence) materialised = materialize(v, state_);
          const std::vector<Value>& items = sequence ? v.items() : materialised;
          if (items.size() != target.children.size())
            raise(make_error(ErrorCode::code_error,
                             "cannot unpack " + std::to_string(items.size()) + " values into " +
                                 std::to_string(target.children.size()) + " targets" +
                                 (items.size() > target.children.size() ? " (too many values)" : " (not enough values)")));
          for (std::size_t i = 0; i < items.size(); ++i) assign(*target.children[i], items[i]);
          return;
        }
        raise(make_error(ErrorCode::code_error, "cannot unpack a non-iterable " + std::string(v.type_name()) + " object"));
      }
      case ExprKind::subscript: {
        Value obj = eval(*target.children[0]);
        Value key = eval(*target.children[1]);
        at(target);
        set_item(obj, key, v, state_);
        return;
      }
      default: at(target); raise(make_error(ErrorCode::internal, "invalid assignment target"));
    }
  }

  bool truth(const Value& v, const Expr& e) {
    if (v.kind() == ValueKind::array && v.array_values().size() != 1) {
      at(e);
      raise(make_error(ErrorCode::code_error,
                       "the truth value of an array with more than one element is ambiguous. Hint: compare elements, "
                       "e.g. a[0] > 0"));
    }
    if (v.kind() == ValueKind::host) {
      auto n = v.host()->length(state_);
      return !n || *n != 0;
    }
    return v.truthy();
  }

 public:
  // An operand by reference when it is a name or a constant (no copy of the
  // value); anything else is evaluated into `scratch`. Evaluating one operand
  // never rebinds a name, so the reference stays valid for the other.
  const Value& operand(const Expr& e, Value& scratch) {
    if (e.kind == ExprKind::name) {
      state_.step();
      return load(e);
    }
    if (e.kind == ExprKind::constant) {
      state_.step();
      return e.constant;
    }
    scratch = eval(e);
    return scratch;
  }

  Value eval(const Expr& e) {
    state_.step();
    switch (e.kind) {
      case ExprKind::constant: return e.constant;
      case ExprKind::name: return load(e);
      case ExprKind::list:
      case ExprKind::tuple: {
        std::vector<Value> items;
        items.reserve(e.children.size());
        for (const auto& c : e.children) items.push_back(eval(*c));
        at(e);
        charge(state_, items.size() * sizeof(Value));
        return e.kind == ExprKind::list ? Value::list(std::move(items)) : Value::tuple(std::move(items));
      }
      case ExprKind::dict: {
        auto d = std::make_shared<detail::DictData>();
        for (std::size_t i = 0; i + 1 < e.children.size(); i += 2) {
          Value k = eval(*e.children[i]);
          Value v = eval(*e.children[i + 1]);
          at(*e.children[i]);
          if (!is_hashable(k)) raise(make_error(ErrorCode::code_error, "unhashable type: '" + std::string(k.type_name()) + "'"));
          charge_work(state_, d->items.size());  // insertion scans the keys
          d->set(std::move(k), std::move(v));
        }
        charge(state_, d->items.size() * 2 * sizeof(Value));
        Value out;
        out.storage() = std::move(d);
        return out;
      }
      case ExprKind::attribute: {
        Value scratch;
        const Value& obj = operand(*e.children[0], scratch);
        at(e);
        return get_attribute(obj, e.text);
      }
      case ExprKind::subscript: {
        Value so, sk;
        const Value& obj = operand(*e.children[0], so);
        const Value& key = operand(*e.children[1], sk);
        at(e);
        return get_item(obj, key, state_);
      }
      case ExprKind::slice:
        return Value::slice(eval(*e.children[0]), eval(*e.children[1]), eval(*e.children[2]));
      case ExprKind::call: return eval_call(e);
      case ExprKind::unary: {
        Value v = eval(*e.children[0]);
        at(e);
        if (e.op == Op::not_) return Value(!truth(v, e));
        if (v.kind() == ValueKind::array) {
          if (e.op == Op::pos) return Value::array(v.array_values());
          std::vector<double> out = v.array_values();
          for (auto& d : out) d = -d;
          return Value::array(std::move(out));
        }
        if (!v.is_number())
          raise(make_error(ErrorCode::code_error, "bad operand type for unary " + std::string(e.op == Op::neg ? "-" : "+") +
                                                      ": '" + std::string(v.type_name()) + "'"));
        if (e.op == Op::pos) return v.kind() == ValueKind::boolean ? Value(v.as_int()) : v;
        if (v.kind() == ValueKind::real) return Value(-v.as_double());
        if (v.as_int() == std::numeric_limits<std::int64_t>::min()) overflow();
        return Value(-v.as_int());
      }
      case ExprKind::binary: {
        Value sa, sb;
        const Value& a = operand(*e.children[0], sa);
        const Value& b = operand(*e.children[1], sb);
        at(e);
        return binary_op(e.op, a, b, state_);
      }
      case ExprKind::boolop: {
        Value a = eval(*e.children[0]);
        const bool t = truth(a, *e.children[0]);
        if (e.op == Op::and_ ? !t : t) return a;
        return eval(*e.children[1]);
      }
      case ExprKind::compare: {
        if (e.ops.size() == 1) {  // the common a < b: no copies
          Value sa, sb;
          const Value& a = operand(*e.children[0], sa);
          const Value& b = operand(*e.children[1], sb);
          at(*e.children[1]);
          return Value(compare(e.ops[0], a, b));
        }
        Value left = eval(*e.children[0]);
        for (std::size_t i = 0; i < e.ops.size(); ++i) {
          Value right = eval(*e.children[i + 1]);
          at(*e.children[i + 1]);
          if (!compare(e.ops[i], left, right)) return Value(false);
          left = std::move(right);
        }
        return Value(true);
      }
      case ExprKind::ifexp: {
        if (truth(eval(*e.children[0]), *e.children[0])) return eval(*e.children[1]);
        return eval(*e.children[2]);
      }
      case ExprKind::fstring: {
        std::string out;
        for (const auto& p : e.parts) {
          if (!p.expr) {
            out += p.literal;
            continue;
          }
          Value v = eval(*p.expr);
          at(*p.expr);
          if (p.conversion == 'r') v = Value(v.repr());
          else if (p.conversion == 's') v = Value(v.str());
          out += p.spec.empty() ? v.str() : apply_format_spec(v, p.spec);
          charge(state_, out.size());
        }
        return Value(std::move(out));
      }
    }
    raise(make_error(ErrorCode::internal, "unknown expression kind"));
  }

 private:
  static std::size_t work_of(const Value& v) {
    switch (v.kind()) {
      case ValueKind::list:
      case ValueKind::tuple: return v.items().size();
      case ValueKind::dict: return v.dict_items().size();
      case ValueKind::string: return v.as_string().size() / 4;
      case ValueKind::array: return v.array_values().size();
      default: return 0;
    }
  }

  bool compare(Op op, const Value& a, const Value& b) {
    // Comparing big containers is linear work: charge it so a loop of them hits the step budget.
    if (op != Op::in && op != Op::not_in) charge_work(state_, std::min(work_of(a), work_of(b)));
    switch (op) {
      case Op::eq:
        if (a.kind() == ValueKind::array || b.kind() == ValueKind::array) return array_equal(a, b);
        return a == b;
      case Op::ne:
        if (a.kind() == ValueKind::array || b.kind() == ValueKind::array) return !array_equal(a, b);
        return !(a == b);
      case Op::in: return contains(b, a, state_);
      case Op::not_in: return !contains(b, a, state_);
      case Op::is: return identical(a, b);
      case Op::is_not: return !identical(a, b);
      default: break;
    }
    if (a.kind() == ValueKind::array || b.kind() == ValueKind::array)
      raise(make_error(ErrorCode::code_error,
                       "comparing arrays with <, >, <=, >= is not supported. Hint: compare elements, e.g. a[2] > b[2]"));
    if ((a.kind() == ValueKind::real && std::isnan(a.as_double())) ||
        (b.kind() == ValueKind::real && std::isnan(b.as_double())))
      return false;
    const int c = compare_values(a, b);
    switch (op) {
      case Op::lt: return c < 0;
      case Op::le: return c <= 0;
      case Op::gt: return c > 0;
      case Op::ge: return c >= 0;
      default: return false;
    }
  }

  static bool array_equal(const Value& a, const Value& b) {
    if (a.kind() != ValueKind::array || b.kind() != ValueKind::array) return false;
    return a.array_values() == b.array_values();
  }

  Value get_attribute(const Value& obj, const std::string& name) {
    if (obj.kind() == ValueKind::host) return unwrap(obj.host()->get_attr(name, state_));
    if (obj.kind() == ValueKind::array) {
      if (name == "shape") return Value::tuple({Value(static_cast<std::int64_t>(obj.array_values().size()))});
      if (name == "size") return Value(static_cast<std::int64_t>(obj.array_values().size()));
      if (name == "ndim") return Value(1);
    }
    if (has_method(obj.kind(), name))
      raise(make_error(ErrorCode::code_error, "method '" + name + "' must be called directly, e.g. x." + name + "(...)"));
    raise(make_error(ErrorCode::code_error,
                     "'" + std::string(obj.type_name()) + "' object has no attribute '" + name + "'"));
  }

  Value eval_call(const Expr& e) {
    const Expr& callee = *e.children.front();
    const std::size_t nkw = e.keywords.size();
    const std::size_t npos = e.children.size() - 1 - nkw;
    // Method calls on builtin values are dispatched directly (no bound-method objects).
    Value self;
    bool is_method = false;
    Value fn;
    if (callee.kind == ExprKind::attribute) {
      self = eval(*callee.children[0]);
      if (self.kind() == ValueKind::host) {
        at(callee);
        fn = unwrap(self.host()->get_attr(callee.text, state_));
      } else if (self.kind() != ValueKind::array || has_method(ValueKind::array, callee.text)) {
        is_method = true;
      } else {
        at(callee);
        fn = get_attribute(self, callee.text);
      }
    } else {
      fn = eval(callee);
    }
    // Up to four positional arguments live on the stack (no allocation per call).
    std::array<Value, 4> few;
    std::vector<Value> many;
    if (npos > few.size()) many.reserve(npos);
    for (std::size_t i = 0; i < npos; ++i) {
      Value v = eval(*e.children[1 + i]);
      if (npos <= few.size()) few[i] = std::move(v);
      else many.push_back(std::move(v));
    }
    const std::span<const Value> args = npos <= few.size() ? std::span<const Value>(few.data(), npos)
                                                           : std::span<const Value>(many);
    std::vector<KeywordArg> kwargs;
    if (nkw) kwargs.reserve(nkw);
    for (std::size_t i = 0; i < nkw; ++i) kwargs.push_back(KeywordArg{e.keywords[i], eval(*e.children[1 + npos + i])});
    at(e);
    CallArgs call{args, kwargs, state_};
    if (is_method) return call_method(self, callee.text, call);
    return invoke(fn, call);
  }

  Value invoke(const Value& fn, const CallArgs& call) {
    auto what = [&]() -> std::string {
      return fn.kind() == ValueKind::function ? fn.function_name() : std::string(fn.type_name());
    };
    try {
      if (fn.kind() == ValueKind::function) return unwrap(fn.function_body()(call));
      if (fn.kind() == ValueKind::host) return unwrap(fn.host()->call(call));
    } catch (const Failure&) {
      throw;
    } catch (const std::bad_alloc&) {
      raise(make_error(ErrorCode::code_error, "out of memory in a call to '" + what() + "'"));
    } catch (const std::exception& ex) {
      raise(make_error(ErrorCode::user, "host function '" + what() + "' threw: " + ex.what()));
    } catch (...) {
      raise(make_error(ErrorCode::user, "host function '" + what() + "' threw an exception"));
    }
    raise(make_error(ErrorCode::code_error, "'" + std::string(fn.type_name()) + "' object is not callable"));
  }
};

Error finish_error(const Program& program, const Failure& f, int line, int column) {
  Error e = f.error;
  const int l = f.line > 0 ? f.line : line;
  const int c = f.line > 0 ? f.column : column;
  e.message = located_message(&program, l, c, e.message);
  return e;
}

}  // namespace

Result<void> check_names(const Program& program, const Globals& globals) {
  for (std::size_t i = 0; i < program.slot_names.size(); ++i) {
    if (program.slot_assigned[i] || !program.slot_read[i]) continue;
    const std::string& name = program.slot_names[i];
    if (globals.find(name) || find_builtin(name)) continue;
    std::string msg = "name '" + name + "' is not defined";
    if (auto hint = forbidden_name_hint(name); !hint.empty()) msg = "'" + name + "' is not available: " + std::string(hint);
    else msg += ". Hint: use only the functions and objects shown in the prompt, or assign the variable first";
    return make_error(ErrorCode::code_error,
                      located_message(&program, program.first_use[i].line, program.first_use[i].column, msg));
  }
  return ok();
}

namespace {

// What a program's names are bound to in one Globals, kept per thread for the
// last few (program, globals) pairs: a cached program run again against the
// same globals (the executor's case) skips every name lookup and check.
struct Bindings {
  std::uint64_t program = 0, globals = 0;
  std::vector<const Value*> values;  // per slot: the global or builtin, or null
};

// check_names' error when a name is undefined. Programs without an id (not
// made by parse_program) are bound but never cached.
Result<const Bindings*> bindings_for(const Program& program, const Globals& globals) {
  constexpr std::size_t kEntries = 8;
  thread_local std::array<Bindings, kEntries> cache;
  thread_local std::size_t next = 0;
  if (program.id != 0)
    for (const Bindings& b : cache)
      if (b.program == program.id && b.globals == globals.stamp()) return &b;
  if (auto names = check_names(program, globals); !names) return std::move(names).error();
  Bindings& b = cache[next];
  const std::size_t n = program.slot_names.size();
  b.values.assign(n, nullptr);
  for (std::size_t i = 0; i < n; ++i) {
    const Value* v = globals.find(program.slot_names[i]);
    b.values[i] = v ? v : find_builtin(program.slot_names[i]);
  }
  b.program = program.id;
  b.globals = globals.stamp();
  if (program.id != 0) next = (next + 1) % kEntries;
  return &b;
}

}  // namespace

Result<RunResult> run(const Program& program, const Globals& globals, const RunOptions& options) {
  RunResult result;
  auto bound = bindings_for(program, globals);
  if (!bound) return std::move(bound).error();
  RunState state(options, result);
  Runner runner(state);
  try {
    const std::size_t n = program.slot_names.size();
    runner.slots.resize(n);
    runner.bound.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (const Value* v = (*bound)->values[i]) {
        runner.slots[i] = *v;
        runner.bound[i] = 1;
      }
    }
    state.poll();
    runner.run_block(program.body);
    state.finish();
  } catch (const Failure& f) {
    return finish_error(program, f, runner.line, runner.column);
  } catch (const std::bad_alloc&) {
    return make_error(ErrorCode::code_error,
                      located_message(&program, runner.line, runner.column, "out of memory: the program allocates too much"));
  } catch (const std::exception& ex) {
    log(LogLevel::error, "lmp.eval", std::string("unexpected exception: ") + ex.what());
    return make_error(ErrorCode::internal, std::string("interpreter bug: ") + ex.what());
  }
  result.variables.reserve(program.slot_names.size());
  for (std::size_t i = 0; i < program.slot_names.size(); ++i) {
    if (!program.slot_assigned[i] || !runner.bound[i]) continue;
    if (program.slot_names[i] == options.result_variable) {
      result.result = runner.slots[i];
      result.result_assigned = true;
    }
    result.variables.emplace_back(program.slot_names[i], std::move(runner.slots[i]));
  }
  return result;
}

const Value* RunResult::variable(std::string_view name) const {
  for (const auto& [n, v] : variables)
    if (n == name) return &v;
  return nullptr;
}

}  // namespace vireskill::lmp
