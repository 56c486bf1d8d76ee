// Builtin functions, the `np` namespace over small 1-D vectors, methods of
// the builtin types, Globals, compile() and the program cache.

#include <algorithm>
#include <atomic>
#include <deque>
#include <mutex>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "lmp/internal.hpp"

namespace vireskill::lmp {
namespace {

Error code_error(std::string msg) { return make_error(ErrorCode::code_error, std::move(msg)); }

void expect(const CallArgs& a, std::string_view fn, std::size_t lo, std::size_t hi,
            std::initializer_list<std::string_view> kw = {}) {
  unwrap(a.expect(fn, lo, hi, kw));
}

constexpr std::size_t kMany = static_cast<std::size_t>(-1);

double number(const Value& v, std::string_view fn) {
  if (!v.is_number())
    raise(code_error(std::string(fn) + "() needs a number, got '" + std::string(v.type_name()) + "'"));
  return v.as_double();
}

std::int64_t integer(const Value& v, std::string_view fn) {
  if (v.kind() != ValueKind::integer && v.kind() != ValueKind::boolean)
    raise(code_error(std::string(fn) + "() needs an integer, got '" + std::string(v.type_name()) + "'" +
                     (v.kind() == ValueKind::real ? ". Hint: use int(x)" : "")));
  return v.as_int();
}

std::int64_t checked_int(double d, std::string_view fn) {
  if (!std::isfinite(d) || d >= 9.2e18 || d <= -9.2e18)
    raise(code_error(std::string(fn) + "(): cannot convert " + format_float(d) + " to an integer"));
  return static_cast<std::int64_t>(d);
}

// ---------------------------------------------------------------- builtins

Result<Value> b_len(const CallArgs& a) {
  expect(a, "len", 1, 1);
  const Value& v = a.positional[0];
  switch (v.kind()) {
    case ValueKind::string: return Value(static_cast<std::int64_t>(v.as_string().size()));
    case ValueKind::list:
    case ValueKind::tuple: return Value(static_cast<std::int64_t>(v.items().size()));
    case ValueKind::dict: return Value(static_cast<std::int64_t>(v.dict_items().size()));
    case ValueKind::array: return Value(static_cast<std::int64_t>(v.array_values().size()));
    case ValueKind::range: {
      return Value(range_length(v.range_data()));
    }
    case ValueKind::host: {
      auto n = v.host()->length(a.context);
      if (!n) return std::move(n).error();
      return Value(*n);
    }
    default: return code_error("object of type '" + std::string(v.type_name()) + "' has no len()");
  }
}

Result<Value> b_range(const CallArgs& a) {
  expect(a, "range", 1, 3);
  std::int64_t start = 0, stop = 0, step = 1;
  if (a.positional.size() == 1) {
    stop = integer(a.positional[0], "range");
  } else {
    start = integer(a.positional[0], "range");
    stop = integer(a.positional[1], "range");
    if (a.positional.size() == 3) step = integer(a.positional[2], "range");
  }
  if (step == 0) return code_error("range() arg 3 must not be zero");
  return Value::range(start, stop, step);
}

Result<Value> min_max(const CallArgs& a, bool is_max) {
  const char* fn = is_max ? "max" : "min";
  expect(a, fn, 1, kMany, {"default"});
  std::vector<Value> items;
  if (a.positional.size() == 1) items = materialize(a.positional[0], a.context);
  else items.assign(a.positional.begin(), a.positional.end());
  if (items.empty()) {
    if (const Value* d = a.keyword("default")) return *d;
    return code_error(std::string(fn) + "() arg is an empty sequence");
  }
  std::size_t best = 0;
  for (std::size_t i = 1; i < items.size(); ++i) {
    const int c = compare_values(items[i], items[best]);
    if (is_max ? c > 0 : c < 0) best = i;
  }
  return items[best];
}

Result<Value> b_abs(const CallArgs& a) {
  expect(a, "abs", 1, 1);
  const Value& v = a.positional[0];
  if (v.kind() == ValueKind::array) {
    std::vector<double> out = v.array_values();
    for (auto& d : out) d = std::fabs(d);
    return Value::array(std::move(out));
  }
  if (v.kind() == ValueKind::real) return Value(std::fabs(v.as_double()));
  const std::int64_t i = integer(v, "abs");
  if (i == std::numeric_limits<std::int64_t>::min()) return code_error("integer overflow in abs()");
  return Value(i < 0 ? -i : i);
}

Result<Value> b_int(const CallArgs& a) {
  expect(a, "int", 0, 1);
  if (a.positional.empty()) return Value(0);
  const Value& v = a.positional[0];
  if (v.kind() == ValueKind::string) {
    const std::string& s = v.as_string();
    char* end = nullptr;
    errno = 0;
    const long long n = std::strtoll(s.c_str(), &end, 10);
    while (end && *end == ' ') ++end;
    if (s.empty() || errno != 0 || (end && *end != '\0'))
      return code_error("invalid literal for int(): " + v.repr());
    return Value(static_cast<std::int64_t>(n));
  }
  if (v.kind() == ValueKind::real) return Value(checked_int(std::trunc(v.as_double()), "int"));
  return Value(integer(v, "int"));
}

Result<Value> b_float(const CallArgs& a) {
  expect(a, "float", 0, 1);
  if (a.positional.empty()) return Value(0.0);
  const Value& v = a.positional[0];
  if (v.kind() == ValueKind::string) {
    const std::string& s = v.as_string();
    char* end = nullptr;
    const double d = std::strtod(s.c_str(), &end);
    while (end && *end == ' ') ++end;
    if (s.empty() || (end && *end != '\0')) return code_error("could not convert string to float: " + v.repr());
    return Value(d);
  }
  return Value(number(v, "float"));
}

Result<Value> b_round(const CallArgs& a) {
  expect(a, "round", 1, 2, {"ndigits"});
  const Value* nd = a.positional.size() == 2 ? &a.positional[1] : a.keyword("ndigits");
  const Value& v = a.positional[0];
  if (nd && !nd->is_none()) {
    const std::int64_t digits = integer(*nd, "round");
    if (v.kind() != ValueKind::real) return v.kind() == ValueKind::boolean ? Value(v.as_int()) : v;
    const double x = v.as_double();
    if (digits > 300 || !std::isfinite(x) || std::fabs(x) >= 1e16) return v;  // such doubles are integral
    if (digits < -300) return Value(0.0 * x);
    if (digits >= 0) {
      // Round the exact binary value in decimal (as CPython does): round(2.675, 2) == 2.67.
      char buf[512];
      std::snprintf(buf, sizeof buf, "%.*f", static_cast<int>(digits), x);
      return Value(std::strtod(buf, nullptr));
    }
    const double scale = std::pow(10.0, static_cast<double>(-digits));
    return Value(std::nearbyint(x / scale) * scale);
  }
  if (v.kind() == ValueKind::real) return Value(checked_int(std::nearbyint(v.as_double()), "round"));
  return Value(integer(v, "round"));
}

Result<Value> b_list(const CallArgs& a) {
  expect(a, "list", 0, 1);
  if (a.positional.empty()) return Value::list({});
  return Value::list(materialize(a.positional[0], a.context));
}
Result<Value> b_tuple(const CallArgs& a) {
  expect(a, "tuple", 0, 1);
  if (a.positional.empty()) return Value::tuple({});
  return Value::tuple(materialize(a.positional[0], a.context));
}
Result<Value> b_dict(const CallArgs& a) {
  expect(a, "dict", 0, 1);
  Value d = Value::dict({});
  auto& data = *std::get<std::shared_ptr<detail::DictData>>(d.storage());
  if (!a.positional.empty()) {
    for (const auto& pair : materialize(a.positional[0], a.context)) {
      if ((pair.kind() != ValueKind::tuple && pair.kind() != ValueKind::list) || pair.items().size() != 2)
        return code_error("dict() needs an iterable of (key, value) pairs");
      if (!is_hashable(pair.items()[0])) return code_error("unhashable dict key");
      data.set(pair.items()[0], pair.items()[1]);
    }
  }
  charge(a.context, data.items.size() * 2 * sizeof(Value));
  return d;
}

Result<Value> b_zip(const CallArgs& a) {
  expect(a, "zip", 0, kMany);
  std::vector<std::vector<Value>> seqs;
  for (const auto& p : a.positional) seqs.push_back(materialize(p, a.context));
  std::size_t n = seqs.empty() ? 0 : std::numeric_limits<std::size_t>::max();
  for (const auto& s : seqs) n = std::min(n, s.size());
  charge(a.context, n * (seqs.size() + 1) * sizeof(Value));
  std::vector<Value> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<Value> t;
    t.reserve(seqs.size());
    for (const auto& s : seqs) t.push_back(s[i]);
    out.push_back(Value::tuple(std::move(t)));
  }
  return Value::list(std::move(out));
}

Result<Value> b_enumerate(const CallArgs& a) {
  expect(a, "enumerate", 1, 2, {"start"});
  std::int64_t start = 0;
  if (a.positional.size() == 2) start = integer(a.positional[1], "enumerate");
  else if (const Value* s = a.keyword("start")) start = integer(*s, "enumerate");
  auto items = materialize(a.positional[0], a.context);
  charge(a.context, items.size() * 3 * sizeof(Value));
  std::vector<Value> out;
  out.reserve(items.size());
  for (std::size_t i = 0; i < items.size(); ++i)
    out.push_back(Value::tuple({Value(start + static_cast<std::int64_t>(i)), std::move(items[i])}));
  return Value::list(std::move(out));
}

Result<Value> b_print(const CallArgs& a) {
  expect(a, "print", 0, kMany, {"sep", "end"});
  std::string sep = " ";
  if (const Value* s = a.keyword("sep"); s && s->kind() == ValueKind::string) sep = s->as_string();
  std::string line;
  for (std::size_t i = 0; i < a.positional.size(); ++i) {
    if (i) line += sep;
    line += a.positional[i].str();
    charge(a.context, line.size());
  }
  a.context.print(line);
  return Value();
}

Result<Value> b_str(const CallArgs& a) {
  expect(a, "str", 0, 1);
  if (a.positional.empty()) return Value(std::string());
  std::string s = a.positional[0].str();
  charge(a.context, s.size());
  return Value(std::move(s));
}
Result<Value> b_bool(const CallArgs& a) {
  expect(a, "bool", 0, 1);
  return Value(!a.positional.empty() && a.positional[0].truthy());
}

Result<Value> b_sum(const CallArgs& a) {
  expect(a, "sum", 1, 2, {"start"});
  Value total = a.positional.size() == 2 ? a.positional[1] : Value(0);
  if (const Value* s = a.keyword("start")) total = *s;
  for (const auto& v : materialize(a.positional[0], a.context)) total = binary_op(Op::add, total, v, a.context);
  return total;
}

Result<Value> b_any_all(const CallArgs& a, bool is_all) {
  expect(a, is_all ? "all" : "any", 1, 1);
  for (const auto& v : materialize(a.positional[0], a.context))
    if (v.truthy() != is_all) return Value(!is_all);
  return Value(is_all);
}

Result<Value> b_sorted(const CallArgs& a) {
  expect(a, "sorted", 1, 1, {"reverse"});
  auto items = materialize(a.positional[0], a.context);
  const Value* rev = a.keyword("reverse");
  std::stable_sort(items.begin(), items.end(), [](const Value& x, const Value& y) { return compare_values(x, y) < 0; });
  if (rev && rev->truthy()) std::reverse(items.begin(), items.end());
  return Value::list(std::move(items));
}

Result<Value> b_reversed(const CallArgs& a) {
  expect(a, "reversed", 1, 1);
  auto items = materialize(a.positional[0], a.context);
  std::reverse(items.begin(), items.end());
  return Value::list(std::move(items));
}

// ---------------------------------------------------------------- np

std::vector<double> vec(const Value& v, std::string_view fn, CallContext& ctx) {
  if (v.kind() == ValueKind::array) return v.array_values();
  if (v.is_number()) return {v.as_double()};
  std::vector<double> out;
  for (const auto& x : materialize(v, ctx)) {
    if (!x.is_number())
      raise(code_error(std::string(fn) + "() works on flat lists of numbers; got an element of type '" +
                       std::string(x.type_name()) + "'. Hint: np arrays here are 1-D vectors"));
    out.push_back(x.as_double());
  }
  return out;
}

Value make_array(std::vector<double> v, CallContext& ctx) {
  charge(ctx, v.size() * sizeof(double));
  return Value::array(std::move(v));
}

Result<Value> np_array(const CallArgs& a) {
  expect(a, "np.array", 1, 1, {"dtype"});
  return make_array(vec(a.positional[0], "np.array", a.context), a.context);
}

Result<Value> np_filled(const CallArgs& a, double fill, const char* fn) {
  expect(a, fn, 1, 1, {"dtype"});
  const Value& n = a.positional[0];
  std::int64_t size = 0;
  if (n.kind() == ValueKind::tuple || n.kind() == ValueKind::list) {
    if (n.items().size() != 1)
      return code_error(std::string(fn) + "(): only 1-D vectors are supported. Hint: use get_empty_*_map() for maps");
    size = integer(n.items()[0], fn);
  } else {
    size = integer(n, fn);
  }
  if (size < 0) return code_error(std::string(fn) + "(): negative dimensions are not allowed");
  charge(a.context, static_cast<std::size_t>(size) * sizeof(double));
  return Value::array(std::vector<double>(static_cast<std::size_t>(size), fill));
}

std::vector<double> nonempty(const CallArgs& a, const char* fn) {
  expect(a, fn, 1, 1, {"axis"});
  if (const Value* ax = a.keyword("axis"); ax && !ax->is_none())
    raise(code_error(std::string(fn) + "(): 'axis' is not supported (arrays are 1-D)"));
  auto v = vec(a.positional[0], fn, a.context);
  if (v.empty()) raise(code_error(std::string(fn) + "() of an empty array"));
  return v;
}

Result<Value> np_mean(const CallArgs& a) {
  auto v = nonempty(a, "np.mean");
  return Value(std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size()));
}
Result<Value> np_min(const CallArgs& a) {
  auto v = nonempty(a, "np.min");
  return Value(*std::min_element(v.begin(), v.end()));
}
Result<Value> np_max(const CallArgs& a) {
  auto v = nonempty(a, "np.max");
  return Value(*std::max_element(v.begin(), v.end()));
}
Result<Value> np_sum(const CallArgs& a) {
  expect(a, "np.sum", 1, 1);
  auto v = vec(a.positional[0], "np.sum", a.context);
  return Value(std::accumulate(v.begin(), v.end(), 0.0));
}
Result<Value> np_argmin(const CallArgs& a) {
  auto v = nonempty(a, "np.argmin");
  return Value(static_cast<std::int64_t>(std::min_element(v.begin(), v.end()) - v.begin()));
}
Result<Value> np_argmax(const CallArgs& a) {
  auto v = nonempty(a, "np.argmax");
  return Value(static_cast<std::int64_t>(std::max_element(v.begin(), v.end()) - v.begin()));
}
Result<Value> np_clip(const CallArgs& a) {
  expect(a, "np.clip", 3, 3);
  const Value& x = a.positional[0];
  auto bound = [&](const Value& b, double fallback) { return b.is_none() ? fallback : number(b, "np.clip"); };
  const double lo = bound(a.positional[1], -std::numeric_limits<double>::infinity());
  const double hi = bound(a.positional[2], std::numeric_limits<double>::infinity());
  if (x.is_number()) return Value(std::min(std::max(x.as_double(), lo), hi));
  auto v = vec(x, "np.clip", a.context);
  for (auto& d : v) d = std::min(std::max(d, lo), hi);
  return make_array(std::move(v), a.context);
}
Result<Value> np_arctan2(const CallArgs& a) {  // numbers only (a heading from a direction)
  expect(a, "np.arctan2", 2, 2);
  return Value(std::atan2(number(a.positional[0], "np.arctan2"), number(a.positional[1], "np.arctan2")));
}
Result<Value> np_norm(const CallArgs& a) {
  expect(a, "np.linalg.norm", 1, 1);
  auto v = vec(a.positional[0], "np.linalg.norm", a.context);
  double s = 0;
  for (double d : v) s += d * d;
  return Value(std::sqrt(s));
}
Result<Value> np_dot(const CallArgs& a) {
  expect(a, "np.dot", 2, 2);
  auto x = vec(a.positional[0], "np.dot", a.context);
  auto y = vec(a.positional[1], "np.dot", a.context);
  if (x.size() != y.size()) return code_error("np.dot(): shapes (" + std::to_string(x.size()) + ",) and (" +
                                              std::to_string(y.size()) + ",) not aligned");
  double s = 0;
  for (std::size_t i = 0; i < x.size(); ++i) s += x[i] * y[i];
  return Value(s);
}
Result<Value> np_cross(const CallArgs& a) {
  expect(a, "np.cross", 2, 2);
  auto x = vec(a.positional[0], "np.cross", a.context);
  auto y = vec(a.positional[1], "np.cross", a.context);
  if (x.size() != 3 || y.size() != 3) return code_error("np.cross() needs two 3-vectors");
  return make_array({x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]}, a.context);
}
template <double (*F)(double)>
Result<Value> np_unary(const CallArgs& a, const char* fn) {
  expect(a, fn, 1, 1);
  const Value& x = a.positional[0];
  if (x.is_number()) return Value(F(x.as_double()));
  auto v = vec(x, fn, a.context);
  for (auto& d : v) d = F(d);
  return make_array(std::move(v), a.context);
}
double round_half_even(double d) { return std::nearbyint(d); }
double safe_sqrt(double d) { return d < 0 ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(d); }
double fabs_fn(double d) { return std::fabs(d); }
double floor_fn(double d) { return std::floor(d); }
double ceil_fn(double d) { return std::ceil(d); }
double cos_fn(double d) { return std::cos(d); }
double sin_fn(double d) { return std::sin(d); }

/// A read-only namespace of values (np, np.linalg).
class Namespace final : public HostObject {
 public:
  explicit Namespace(std::string name) : name_(std::move(name)) {}
  void add(const std::string& attr, Value v) { attrs_.emplace(attr, std::move(v)); }
  std::string type_name() const override { return "module"; }
  std::string repr() const override { return "<module '" + name_ + "'>"; }
  Result<Value> get_attr(std::string_view name, CallContext&) override {
    auto it = attrs_.find(std::string(name));
    if (it == attrs_.end())
      return code_error("module '" + name_ + "' has no attribute '" + std::string(name) +
                        "'. Available: " + available());
    return it->second;
  }

 private:
  std::string available() const {
    std::vector<std::string> names;
    for (const auto& [k, v] : attrs_) names.push_back(k);
    std::sort(names.begin(), names.end());
    std::string out;
    for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
    return out;
  }
  std::string name_;
  std::unordered_map<std::string, Value> attrs_;
};

Value fn(const char* name, Result<Value> (*f)(const CallArgs&)) { return Value::function(name, f); }

std::unordered_map<std::string_view, Value> make_builtins() {
  std::unordered_map<std::string_view, Value> b;
  b.emplace("len", fn("len", b_len));
  b.emplace("range", fn("range", b_range));
  b.emplace("min", fn("min", [](const CallArgs& a) { return min_max(a, false); }));
  b.emplace("max", fn("max", [](const CallArgs& a) { return min_max(a, true); }));
  b.emplace("abs", fn("abs", b_abs));
  b.emplace("int", fn("int", b_int));
  b.emplace("float", fn("float", b_float));
  b.emplace("round", fn("round", b_round));
  b.emplace("list", fn("list", b_list));
  b.emplace("tuple", fn("tuple", b_tuple));
  b.emplace("dict", fn("dict", b_dict));
  b.emplace("zip", fn("zip", b_zip));
  b.emplace("enumerate", fn("enumerate", b_enumerate));
  b.emplace("print", fn("print", b_print));
  b.emplace("str", fn("str", b_str));
  b.emplace("bool", fn("bool", b_bool));
  b.emplace("sum", fn("sum", b_sum));
  b.emplace("any", fn("any", [](const CallArgs& a) { return b_any_all(a, false); }));
  b.emplace("all", fn("all", [](const CallArgs& a) { return b_any_all(a, true); }));
  b.emplace("sorted", fn("sorted", b_sorted));
  b.emplace("reversed", fn("reversed", b_reversed));

  auto np = std::make_shared<Namespace>("np");
  auto linalg = std::make_shared<Namespace>("np.linalg");
  linalg->add("norm", fn("np.linalg.norm", np_norm));
  np->add("linalg", Value(std::shared_ptr<HostObject>(linalg)));
  np->add("array", fn("np.array", np_array));
  np->add("zeros", fn("np.zeros", [](const CallArgs& a) { return np_filled(a, 0.0, "np.zeros"); }));
  np->add("ones", fn("np.ones", [](const CallArgs& a) { return np_filled(a, 1.0, "np.ones"); }));
  np->add("mean", fn("np.mean", np_mean));
  np->add("min", fn("np.min", np_min));
  np->add("max", fn("np.max", np_max));
  np->add("sum", fn("np.sum", np_sum));
  np->add("argmin", fn("np.argmin", np_argmin));
  np->add("argmax", fn("np.argmax", np_argmax));
  np->add("clip", fn("np.clip", np_clip));
  np->add("dot", fn("np.dot", np_dot));
  np->add("cross", fn("np.cross", np_cross));
  np->add("sqrt", fn("np.sqrt", [](const CallArgs& a) { return np_unary<safe_sqrt>(a, "np.sqrt"); }));
  np->add("abs", fn("np.abs", [](const CallArgs& a) { return np_unary<fabs_fn>(a, "np.abs"); }));
  np->add("floor", fn("np.floor", [](const CallArgs& a) { return np_unary<floor_fn>(a, "np.floor"); }));
  np->add("ceil", fn("np.ceil", [](const CallArgs& a) { return np_unary<ceil_fn>(a, "np.ceil"); }));
  np->add("round", fn("np.round", [](const CallArgs& a) { return np_unary<round_half_even>(a, "np.round"); }));
  np->add("cos", fn("np.cos", [](const CallArgs& a) { return np_unary<cos_fn>(a, "np.cos"); }));
  np->add("sin", fn("np.sin", [](const CallArgs& a) { return np_unary<sin_fn>(a, "np.sin"); }));
  np->add("arctan2", fn("np.arctan2", np_arctan2));
  np->add("pi", Value(3.141592653589793));
  b.emplace("np", Value(std::shared_ptr<HostObject>(np)));
  return b;
}

const std::unordered_map<std::string_view, Value>& builtins() {
  // Built once; builtin Values are immutable (functions and read-only namespaces),
  // so sharing them between concurrent runs is safe.
  static const auto table = make_builtins();
  return table;
}

// ---------------------------------------------------------------- methods

Value list_method(Value& self, const std::string& name, const CallArgs& a) {
  auto& items = self.list_items();
  const void* id = container_identity(self);
  if (name == "append") {
    expect(a, "list.append", 1, 1);
    check_no_cycle(a.positional[0], id, a.context);
    charge(a.context, sizeof(Value));
    items.push_back(a.positional[0]);
    return Value();
  }
  if (name == "extend") {
    expect(a, "list.extend", 1, 1);
    auto extra = materialize(a.positional[0], a.context);
    for (const auto& v : extra) check_no_cycle(v, id, a.context);
    items.insert(items.end(), extra.begin(), extra.end());
    return Value();
  }
  if (name == "insert") {
    expect(a, "list.insert", 2, 2);
    std::int64_t i = integer(a.positional[0], "list.insert");
    const auto n = static_cast<std::int64_t>(items.size());
    if (i < 0) i = std::max<std::int64_t>(0, i + n);
    i = std::min(i, n);
    check_no_cycle(a.positional[1], id, a.context);
    charge(a.context, sizeof(Value));
    items.insert(items.begin() + i, a.positional[1]);
    return Value();
  }
  if (name == "pop") {
    expect(a, "list.pop", 0, 1);
    if (items.empty()) raise(code_error("pop from empty list"));
    std::int64_t i = a.positional.empty() ? -1 : integer(a.positional[0], "list.pop");
    const auto n = static_cast<std::int64_t>(items.size());
    if (i < 0) i += n;
    if (i < 0 || i >= n) raise(code_error("pop index out of range"));
    Value v = std::move(items[static_cast<std::size_t>(i)]);
    items.erase(items.begin() + i);
    return v;
  }
  if (name == "remove") {
    expect(a, "list.remove", 1, 1);
    for (auto it = items.begin(); it != items.end(); ++it)
      if (*it == a.positional[0]) {
        items.erase(it);
        return Value();
      }
    raise(code_error("list.remove(x): x not in list"));
  }
  if (name == "clear") {
    expect(a, "list.clear", 0, 0);
    items.clear();
    return Value();
  }
  if (name == "reverse") {
    expect(a, "list.reverse", 0, 0);
    std::reverse(items.begin(), items.end());
    return Value();
  }
  if (name == "sort") {
    expect(a, "list.sort", 0, 0, {"reverse"});
    std::stable_sort(items.begin(), items.end(), [](const Value& x, const Value& y) { return compare_values(x, y) < 0; });
    if (const Value* r = a.keyword("reverse"); r && r->truthy()) std::reverse(items.begin(), items.end());
    return Value();
  }
  if (name == "copy") {
    expect(a, "list.copy", 0, 0);
    charge(a.context, items.size() * sizeof(Value));
    return Value::list(items);
  }
  raise(code_error("'list' object has no attribute '" + name + "'"));
}

Value sequence_method(const Value& self, const std::string& name, const CallArgs& a) {
  const auto& items = self.items();
  const std::string tn(self.type_name());
  if (name == "index") {
    expect(a, tn + ".index", 1, 1);
    for (std::size_t i = 0; i < items.size(); ++i)
      if (items[i] == a.positional[0]) return Value(static_cast<std::int64_t>(i));
    raise(code_error(a.positional[0].repr() + " is not in " + tn));
  }
  if (name == "count") {
    expect(a, tn + ".count", 1, 1);
    std::int64_t n = 0;
    for (const auto& x : items) n += x == a.positional[0] ? 1 : 0;
    return Value(n);
  }
  raise(code_error("'" + tn + "' object has no attribute '" + name + "'"));
}

Value dict_method(Value& self, const std::string& name, const CallArgs& a) {
  auto& d = *std::get<std::shared_ptr<detail::DictData>>(self.storage());
  charge_work(a.context, d.items.size());
  if (name == "get") {
    expect(a, "dict.get", 1, 2);
    if (Value* v = d.find(a.positional[0])) return *v;
    return a.positional.size() == 2 ? a.positional[1] : Value();
  }
  if (name == "keys" || name == "values" || name == "items") {
    expect(a, "dict." + name, 0, 0);
    charge(a.context, d.items.size() * 3 * sizeof(Value));
    std::vector<Value> out;
    out.reserve(d.items.size());
    for (const auto& [k, v] : d.items)
      out.push_back(name == "keys" ? k : name == "values" ? v : Value::tuple({k, v}));
    return Value::list(std::move(out));
  }
  if (name == "pop") {
    expect(a, "dict.pop", 1, 2);
    for (auto it = d.items.begin(); it != d.items.end(); ++it)
      if (it->first == a.positional[0]) {
        Value v = std::move(it->second);
        d.items.erase(it);
        return v;
      }
    if (a.positional.size() == 2) return a.positional[1];
    raise(code_error("key " + a.positional[0].repr() + " is not in the dict"));
  }
  if (name == "update") {
    expect(a, "dict.update", 1, 1);
    const Value& other = a.positional[0];
    if (other.kind() != ValueKind::dict) raise(code_error("dict.update() needs a dict"));
    for (const auto& [k, v] : other.dict_items()) {
      check_no_cycle(v, container_identity(self), a.context);
      d.set(k, v);
    }
    return Value();
  }
  if (name == "copy") {
    expect(a, "dict.copy", 0, 0);
    charge(a.context, d.items.size() * 2 * sizeof(Value));
    return Value::dict(d.items);
  }
  raise(code_error("'dict' object has no attribute '" + name + "'"));
}

Value string_method(const Value& self, const std::string& name, const CallArgs& a) {
  const std::string& s = self.as_string();
  charge_work(a.context, s.size() / 4);
  auto str_arg = [&](std::size_t i, const char* fn) -> const std::string& {
    if (a.positional[i].kind() != ValueKind::string)
      raise(code_error(std::string(fn) + "() argument must be a string, not " + std::string(a.positional[i].type_name())));
    return a.positional[i].as_string();
  };
  auto result = [&](std::string out) {
    charge(a.context, out.size());
    return Value(std::move(out));
  };
  if (name == "lower" || name == "upper") {
    expect(a, "str." + name, 0, 0);
    std::string out = s;
    for (auto& c : out) c = static_cast<char>(name == "lower" ? std::tolower(static_cast<unsigned char>(c))
                                                              : std::toupper(static_cast<unsigned char>(c)));
    return result(std::move(out));
  }
  if (name == "strip" || name == "lstrip" || name == "rstrip") {
    expect(a, "str." + name, 0, 1);
    const std::string chars = a.positional.empty() ? std::string(" \t\n\r\f\v") : str_arg(0, "strip");
    std::size_t b = 0, e = s.size();
    if (name != "rstrip")
      while (b < e && chars.find(s[b]) != std::string::npos) ++b;
    if (name != "lstrip")
      while (e > b && chars.find(s[e - 1]) != std::string::npos) --e;
    return result(s.substr(b, e - b));
  }
  if (name == "split") {
    expect(a, "str.split", 0, 1);
    std::vector<Value> out;
    if (a.positional.empty() || a.positional[0].is_none()) {
      std::size_t i = 0;
      while (i < s.size()) {
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
        std::size_t j = i;
        while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
        if (j > i) out.emplace_back(s.substr(i, j - i));
        i = j;
      }
    } else {
      const std::string& sep = str_arg(0, "split");
      if (sep.empty()) raise(code_error("str.split(): empty separator"));
      std::size_t i = 0;
      while (true) {
        const std::size_t j = s.find(sep, i);
        if (j == std::string::npos) {
          out.emplace_back(s.substr(i));
          break;
        }
        out.emplace_back(s.substr(i, j - i));
        i = j + sep.size();
      }
    }
    charge(a.context, out.size() * (sizeof(Value) + 32) + s.size());
    return Value::list(std::move(out));
  }
  if (name == "join") {
    expect(a, "str.join", 1, 1);
    std::string out;
    bool first = true;
    for (const auto& v : materialize(a.positional[0], a.context)) {
      if (v.kind() != ValueKind::string)
        raise(code_error("str.join(): expected str items, found " + std::string(v.type_name())));
      if (!first) out += s;
      first = false;
      out += v.as_string();
      charge(a.context, v.as_string().size() + s.size());
    }
    return Value(std::move(out));
  }
  if (name == "startswith" || name == "endswith") {
    expect(a, "str." + name, 1, 1);
    const std::string& p = str_arg(0, name.c_str());
    const bool r = p.size() <= s.size() &&
                   (name == "startswith" ? s.compare(0, p.size(), p) == 0 : s.compare(s.size() - p.size(), p.size(), p) == 0);
    return Value(r);
  }
  if (name == "replace") {
    expect(a, "str.replace", 2, 2);
    const std::string& from = str_arg(0, "replace");
    const std::string& to = str_arg(1, "replace");
    if (from.empty()) raise(code_error("str.replace(): empty pattern is not supported"));
    std::string out;
    std::size_t i = 0;
    while (true) {
      const std::size_t j = s.find(from, i);
      if (j == std::string::npos) break;
      out.append(s, i, j - i);
      out += to;
      charge(a.context, to.size() + (j - i));
      i = j + from.size();
    }
    out.append(s, i, std::string::npos);
    return result(std::move(out));
  }
  if (name == "find") {
    expect(a, "str.find", 1, 1);
    const auto p = s.find(str_arg(0, "find"));
    return Value(p == std::string::npos ? std::int64_t{-1} : static_cast<std::int64_t>(p));
  }
  if (name == "count") {
    expect(a, "str.count", 1, 1);
    const std::string& p = str_arg(0, "count");
    if (p.empty()) return Value(static_cast<std::int64_t>(s.size() + 1));
    std::int64_t n = 0;
    for (std::size_t i = s.find(p); i != std::string::npos; i = s.find(p, i + p.size())) ++n;
    return Value(n);
  }
  if (name == "format")
    raise(code_error("str.format() is not supported. Hint: use an f-string, e.g. f\"{x:.2f}\""));
  raise(code_error("'str' object has no attribute '" + name + "'"));
}

Value array_method(const Value& self, const std::string& name, const CallArgs& a) {
  if (name == "tolist") {
    expect(a, "ndarray.tolist", 0, 0);
    std::vector<Value> out;
    for (double d : self.array_values()) out.emplace_back(d);
    charge(a.context, out.size() * sizeof(Value));
    return Value::list(std::move(out));
  }
  if (name == "copy") {
    expect(a, "ndarray.copy", 0, 0);
    return make_array(self.array_values(), a.context);
  }
  // a.mean(), a.min(), ... mirror the np functions
  std::vector<Value> args{self};
  CallArgs forwarded{args, a.keywords, a.context};
  if (!a.positional.empty()) raise(code_error("ndarray." + name + "() takes no positional arguments"));
  if (name == "mean") return unwrap(np_mean(forwarded));
  if (name == "min") return unwrap(np_min(forwarded));
  if (name == "max") return unwrap(np_max(forwarded));
  if (name == "sum") return unwrap(np_sum(forwarded));
  if (name == "argmin") return unwrap(np_argmin(forwarded));
  if (name == "argmax") return unwrap(np_argmax(forwarded));
  raise(code_error("'ndarray' object has no attribute '" + name + "'"));
}

}  // namespace

bool has_method(ValueKind kind, std::string_view name) {
  static constexpr std::string_view list_m[] = {"append", "extend", "insert", "pop", "remove", "clear",
                                                "reverse", "sort", "copy", "index", "count"};
  static constexpr std::string_view dict_m[] = {"get", "keys", "values", "items", "pop", "update", "copy"};
  static constexpr std::string_view str_m[] = {"lower", "upper", "strip", "lstrip", "rstrip", "split", "join",
                                               "startswith", "endswith", "replace", "find", "count", "format"};
  static constexpr std::string_view arr_m[] = {"tolist", "copy", "mean", "min", "max", "sum", "argmin", "argmax"};
  auto in = [&](auto& arr) { return std::find(std::begin(arr), std::end(arr), name) != std::end(arr); };
  switch (kind) {
    case ValueKind::list: return in(list_m);
    case ValueKind::tuple: return name == "index" || name == "count";
    case ValueKind::dict: return in(dict_m);
    case ValueKind::string: return in(str_m);
    case ValueKind::array: return in(arr_m);
    default: return false;
  }
}

Value call_method(Value& self, const std::string& name, const CallArgs& args) {
  switch (self.kind()) {
    case ValueKind::list:
      if (name == "index" || name == "count") return sequence_method(self, name, args);
      return list_method(self, name, args);
    case ValueKind::tuple: return sequence_method(self, name, args);
    case ValueKind::dict: return dict_method(self, name, args);
    case ValueKind::string: return string_method(self, name, args);
    case ValueKind::array: return array_method(self, name, args);
    default:
      raise(code_error("'" + std::string(self.type_name()) + "' object has no attribute '" + name + "'"));
  }
}

const Value* find_builtin(std::string_view name) {
  const auto& b = builtins();
  auto it = b.find(name);
  return it == b.end() ? nullptr : &it->second;
}

std::string_view forbidden_name_hint(std::string_view name) {
  static const std::unordered_map<std::string_view, std::string_view> hints = {
      {"eval", "LMP programs cannot evaluate code from strings"},
      {"exec", "LMP programs cannot execute code from strings"},
      {"compile", "LMP programs cannot compile code"},
      {"open", "LMP programs cannot access files"},
      {"input", "LMP programs cannot read input"},
      {"getattr", "dynamic attribute access is not allowed. Hint: write obj.name directly"},
      {"setattr", "dynamic attribute access is not allowed"},
      {"delattr", "dynamic attribute access is not allowed"},
      {"hasattr", "dynamic attribute access is not allowed"},
      {"globals", "introspection is not allowed"},
      {"locals", "introspection is not allowed"},
      {"vars", "introspection is not allowed"},
      {"dir", "introspection is not allowed"},
      {"type", "introspection is not allowed"},
      {"isinstance", "type checks are not available. Hint: compare values instead"},
      {"object", "introspection is not allowed"},
      {"super", "there are no classes in LMP programs"},
      {"breakpoint", "debugging hooks are not available"},
      {"help", "help() is not available"},
      {"id", "object identities are not available"},
      {"hash", "hash() is not available"},
      {"memoryview", "memory access is not available"},
      {"bytearray", "bytes are not available"},
      {"bytes", "bytes are not available"},
      {"classmethod", "there are no classes in LMP programs"},
      {"staticmethod", "there are no classes in LMP programs"},
      {"property", "there are no classes in LMP programs"},
      {"exit", "LMP programs end by reaching their last line"},
      {"quit", "LMP programs end by reaching their last line"},
      {"os", "no modules are available besides np"},
      {"sys", "no modules are available besides np"},
      {"subprocess", "no modules are available besides np"},
      {"numpy", "numpy is available as 'np' only"},
      {"math", "the math module is not available. Hint: use np (np.sqrt, np.pi, ...)"},
      {"set", "sets are not available. Hint: use a list"},
      {"map", "map() is not available. Hint: use a for loop"},
      {"filter", "filter() is not available. Hint: use a for loop with if"},
      {"iter", "iterators are not available. Hint: use a for loop"},
      {"next", "iterators are not available. Hint: use a for loop or index the list"},
      {"chr", "chr() is not available"},
      {"ord", "ord() is not available"},
      {"format", "format() is not available. Hint: use an f-string"},
      {"repr", "repr() is not available. Hint: use an f-string with !r"},
  };
  auto it = hints.find(name);
  return it == hints.end() ? std::string_view{} : it->second;
}

// ---------------------------------------------------------------- Globals / compile / cache

namespace {
bool is_python_keyword(std::string_view n) {
  static constexpr std::string_view kw[] = {"False", "None", "True", "and", "as", "assert", "async", "await", "break",
                                            "class", "continue", "def", "del", "elif", "else", "except", "finally",
                                            "for", "from", "global", "if", "import", "in", "is", "lambda", "nonlocal",
                                            "not", "or", "pass", "raise", "return", "try", "while", "with", "yield"};
  return std::find(std::begin(kw), std::end(kw), n) != std::end(kw);
}
bool is_identifier(std::string_view n) {
  if (n.empty() || !(std::isalpha(static_cast<unsigned char>(n[0])) || n[0] == '_')) return false;
  return std::all_of(n.begin(), n.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}
}  // namespace

namespace {
std::uint64_t next_stamp() {
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}
}  // namespace

Globals::Globals() : stamp_(next_stamp()) {}
Globals::Globals(const Globals& other) : values_(other.values_), stamp_(next_stamp()) {}
Globals::Globals(Globals&& other) noexcept : values_(std::move(other.values_)), stamp_(next_stamp()) {
  other.stamp_ = next_stamp();
}
Globals& Globals::operator=(const Globals& other) {
  if (this != &other) {
    values_ = other.values_;
    stamp_ = next_stamp();
  }
  return *this;
}
Globals& Globals::operator=(Globals&& other) noexcept {
  if (this != &other) {
    values_ = std::move(other.values_);
    stamp_ = next_stamp();
    other.stamp_ = next_stamp();
  }
  return *this;
}

Result<void> Globals::set(std::string name, Value value) {
  if (!is_identifier(name) || name[0] == '_' || is_python_keyword(name))
    return make_error(ErrorCode::invalid_argument,
                      "'" + name + "' cannot be bound: names must be identifiers, not start with '_', and not be keywords");
  values_.insert_or_assign(std::move(name), std::move(value));
  stamp_ = next_stamp();
  return ok();
}

Result<void> Globals::set_function(std::string name, NativeFunction fn_body) {
  if (!fn_body) return make_error(ErrorCode::invalid_argument, "function '" + name + "' is empty");
  Value v = Value::function(name, std::move(fn_body));
  return set(std::move(name), std::move(v));
}

const Value* Globals::find(std::string_view name) const {
  auto it = values_.find(name);
  return it == values_.end() ? nullptr : &it->second;
}

Result<std::shared_ptr<const Program>> compile(std::string_view source, const Budgets& budgets) {
  try {
    std::shared_ptr<const Program> p = parse_program(source, budgets);
    return p;
  } catch (const Failure& f) {
    Program shown;
    shown.source.assign(source.substr(0, std::min(source.size(), budgets.max_source_bytes)));
    Error e = f.error;
    e.message = located_message(&shown, f.line, f.column, e.message);
    return e;
  } catch (const std::bad_alloc&) {
    return make_error(ErrorCode::code_error, "program is too large to compile");
  }
}

struct ProgramCache::State {
  struct Hash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const noexcept { return std::hash<std::string_view>{}(s); }
  };
  mutable std::mutex mutex;
  std::size_t capacity = 1;
  Budgets budgets;
  std::unordered_map<std::string, std::shared_ptr<const Program>, Hash, std::equal_to<>> programs;
  std::deque<std::string> order;
  std::size_t hits = 0, misses = 0;
};

ProgramCache::ProgramCache(std::size_t capacity, Budgets budgets) : state_(std::make_unique<State>()) {
  state_->capacity = capacity ? capacity : 1;
  state_->budgets = budgets;
}
ProgramCache::~ProgramCache() = default;

Result<std::shared_ptr<const Program>> ProgramCache::get(std::string_view source) {
  {
    std::lock_guard lock(state_->mutex);
    auto it = state_->programs.find(source);
    if (it != state_->programs.end()) {
      ++state_->hits;
      return it->second;
    }
    ++state_->misses;
  }
  // Compile outside the lock: two threads may compile the same text once each; both results are equal.
  auto compiled = compile(source, state_->budgets);
  if (!compiled) return compiled;
  std::lock_guard lock(state_->mutex);
  auto [it, inserted] = state_->programs.emplace(std::string(source), *compiled);
  if (inserted) {
    state_->order.push_back(it->first);
    while (state_->programs.size() > state_->capacity && !state_->order.empty()) {
      state_->programs.erase(state_->order.front());
      state_->order.pop_front();
    }
  }
  return it->second;
}

std::size_t ProgramCache::size() const {
  std::lock_guard lock(state_->mutex);
  return state_->programs.size();
}
std::size_t ProgramCache::hits() const {
  std::lock_guard lock(state_->mutex);
  return state_->hits;
}
std::size_t ProgramCache::misses() const {
  std::lock_guard lock(state_->mutex);
  return state_->misses;
}
void ProgramCache::clear() {
  std::lock_guard lock(state_->mutex);
  state_->programs.clear();
  state_->order.clear();
}

Result<RunResult> run_source(ProgramCache& cache, std::string_view source, const Globals& globals,
                             const RunOptions& options) {
  auto program = cache.get(source);
  if (!program) return std::move(program).error();
  return run(**program, globals, options);
}

Result<RunResult> run_source(ProgramCache& cache, std::string_view source, const Globals& globals) {
  static const RunOptions defaults{};
  return run_source(cache, source, globals, defaults);
}

Result<RunResult> run(const Program& program, const Globals& globals) {
  static const RunOptions defaults{};
  return run(program, globals, defaults);
}

}  // namespace vireskill::lmp
