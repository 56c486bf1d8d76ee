// Value payloads, Python-style printing and equality, index helpers, and the
// host-object defaults.

#include <cassert>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "lmp/internal.hpp"

namespace vireskill::lmp {
namespace detail {

namespace {
bool is_container(const Value& v) {
  const auto k = v.kind();
  return k == ValueKind::list || k == ValueKind::tuple || k == ValueKind::dict || k == ValueKind::slice;
}
// The queue of children waiting to die, for the thread currently destroying
// a nested value (null when no destruction is in progress).
thread_local std::vector<Value>* pending_release = nullptr;
}  // namespace

void release_children(std::vector<Value>& items) {
  if (pending_release) {
    for (auto& v : items)
      if (is_container(v)) pending_release->push_back(std::move(v));
    return;
  }
  std::vector<Value> queue;
  pending_release = &queue;
  for (auto& v : items)
    if (is_container(v)) queue.push_back(std::move(v));
  while (!queue.empty()) {
    Value v = std::move(queue.back());
    queue.pop_back();
    // v dies here; its children are appended to queue instead of recursing.
  }
  pending_release = nullptr;
}

DictData::~DictData() {
  std::vector<Value> flat;
  flat.reserve(items.size() * 2);
  for (auto& [k, v] : items) {
    flat.push_back(std::move(k));
    flat.push_back(std::move(v));
  }
  items.clear();
  release_children(flat);
}

Value* DictData::find(const Value& key) {
  for (auto& [k, v] : items)
    if (k == key) return &v;
  return nullptr;
}

void DictData::set(Value key, Value value) {
  if (Value* slot = find(key)) {
    *slot = std::move(value);
    return;
  }
  items.emplace_back(std::move(key), std::move(value));
}

}  // namespace detail

std::string_view kind_name(ValueKind kind) noexcept {
  switch (kind) {
    case ValueKind::none: return "NoneType";
    case ValueKind::boolean: return "bool";
    case ValueKind::integer: return "int";
    case ValueKind::real: return "float";
    case ValueKind::string: return "str";
    case ValueKind::list: return "list";
    case ValueKind::tuple: return "tuple";
    case ValueKind::dict: return "dict";
    case ValueKind::slice: return "slice";
    case ValueKind::range: return "range";
    case ValueKind::array: return "ndarray";
    case ValueKind::function: return "function";
    case ValueKind::host: return "host object";
  }
  return "unknown";
}

Value::Value(std::string s) : data_(std::make_shared<const std::string>(std::move(s))) {}
Value::Value(std::shared_ptr<HostObject> host) {
  if (host) data_ = std::move(host);
}

Value Value::list(std::vector<Value> items) {
  Value v;
  v.data_ = std::make_shared<detail::ListData>(std::move(items));
  return v;
}
Value Value::tuple(std::vector<Value> items) {
  Value v;
  v.data_ = std::shared_ptr<const detail::TupleData>(std::make_shared<detail::TupleData>(std::move(items)));
  return v;
}
Value Value::dict(std::vector<std::pair<Value, Value>> items) {
  auto d = std::make_shared<detail::DictData>();
  for (auto& [k, val] : items) d->set(std::move(k), std::move(val));
  Value v;
  v.data_ = std::move(d);
  return v;
}
Value Value::array(std::vector<double> values) {
  auto a = std::make_shared<detail::ArrayData>();
  a->values = std::move(values);
  Value v;
  v.data_ = std::move(a);
  return v;
}
Value Value::range(std::int64_t start, std::int64_t stop, std::int64_t step) {
  Value v;
  v.data_ = detail::RangeData{start, stop, step == 0 ? 1 : step};
  return v;
}
Value Value::slice(Value start, Value stop, Value step) {
  Value v;
  v.data_ = std::shared_ptr<const detail::SliceData>(
      std::make_shared<detail::SliceData>(detail::SliceData{std::move(start), std::move(stop), std::move(step)}));
  return v;
}
Value Value::function(std::string name, NativeFunction fn) {
  Value v;
  v.data_ = std::shared_ptr<const detail::FunctionData>(
      std::make_shared<detail::FunctionData>(detail::FunctionData{std::move(name), std::move(fn)}));
  return v;
}

std::string Value::type_name() const {
  if (kind() == ValueKind::host) return host()->type_name();
  return std::string(kind_name(kind()));
}

const std::string& Value::as_string() const { return *std::get<std::shared_ptr<const std::string>>(data_); }
const std::vector<Value>& Value::items() const {
  if (kind() == ValueKind::tuple) return std::get<std::shared_ptr<const detail::TupleData>>(data_)->items;
  return std::get<std::shared_ptr<detail::ListData>>(data_)->items;
}
std::vector<Value>& Value::list_items() { return std::get<std::shared_ptr<detail::ListData>>(data_)->items; }
const std::vector<std::pair<Value, Value>>& Value::dict_items() const {
  return std::get<std::shared_ptr<detail::DictData>>(data_)->items;
}
const std::vector<double>& Value::array_values() const {
  return std::get<std::shared_ptr<detail::ArrayData>>(data_)->values;
}
std::vector<double>& Value::mutable_array_values() {
  return std::get<std::shared_ptr<detail::ArrayData>>(data_)->values;
}
const detail::RangeData& Value::range_data() const { return std::get<detail::RangeData>(data_); }
const Value& Value::slice_start() const { return std::get<std::shared_ptr<const detail::SliceData>>(data_)->start; }
const Value& Value::slice_stop() const { return std::get<std::shared_ptr<const detail::SliceData>>(data_)->stop; }
const Value& Value::slice_step() const { return std::get<std::shared_ptr<const detail::SliceData>>(data_)->step; }
HostObject* Value::host() const {
  if (kind() != ValueKind::host) return nullptr;
  return std::get<std::shared_ptr<HostObject>>(data_).get();
}
const std::shared_ptr<HostObject>& Value::host_ptr() const { return std::get<std::shared_ptr<HostObject>>(data_); }
const std::string& Value::function_name() const {
  return std::get<std::shared_ptr<const detail::FunctionData>>(data_)->name;
}
const NativeFunction& Value::function_body() const {
  return std::get<std::shared_ptr<const detail::FunctionData>>(data_)->fn;
}

const Value* Value::dict_find(const Value& key) const {
  if (kind() != ValueKind::dict) return nullptr;
  return std::get<std::shared_ptr<detail::DictData>>(data_)->find(key);
}

bool Value::truthy() const {
  switch (kind()) {
    case ValueKind::none: return false;
    case ValueKind::boolean: return as_bool();
    case ValueKind::integer: return as_int() != 0;
    case ValueKind::real: return as_double() != 0.0;
    case ValueKind::string: return !as_string().empty();
    case ValueKind::list:
    case ValueKind::tuple: return !items().empty();
    case ValueKind::dict: return !dict_items().empty();
    case ValueKind::range: {
      const auto& r = range_data();
      return r.step > 0 ? r.start < r.stop : r.start > r.stop;
    }
    case ValueKind::array: return array_values().size() == 1 && array_values()[0] != 0.0;
    default: return true;
  }
}

std::string format_float(double d) {
  if (std::isnan(d)) return "nan";
  if (std::isinf(d)) return d > 0 ? "inf" : "-inf";
  if (d == 0) return std::signbit(d) ? "-0.0" : "0.0";
  // Shortest round-trip digits, then Python's layout rule: scientific when
  // the exponent is < -4 or >= 16.
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, d, std::chars_format::scientific);
  (void)ec;
  std::string sci(buf, end);
  const auto epos = sci.find('e');
  std::string mant = sci.substr(0, epos);
  const int exp = std::stoi(sci.substr(epos + 1));
  bool neg = false;
  if (!mant.empty() && mant[0] == '-') {
    neg = true;
    mant.erase(0, 1);
  }
  std::string digits;
  for (char c : mant)
    if (c != '.') digits.push_back(c);
  std::string out;
  if (exp < -4 || exp >= 16) {
    out = digits.substr(0, 1);
    if (digits.size() > 1) out += "." + digits.substr(1);
    char e[16];
    std::snprintf(e, sizeof e, "e%c%02d", exp < 0 ? '-' : '+', exp < 0 ? -exp : exp);
    out += e;
  } else if (exp < 0) {
    out = "0." + std::string(static_cast<std::size_t>(-exp - 1), '0') + digits;
  } else {
    const auto int_len = static_cast<std::size_t>(exp + 1);
    if (digits.size() <= int_len) {
      out = digits + std::string(int_len - digits.size(), '0') + ".0";
    } else {
      out = digits.substr(0, int_len) + "." + digits.substr(int_len);
    }
  }
  return neg ? "-" + out : out;
}

namespace {

std::string quote(const std::string& s) {
  const char q = (s.find('\'') != std::string::npos && s.find('"') == std::string::npos) ? '"' : '\'';
  std::string out(1, q);
  for (char c : s) {
    switch (c) {
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c == q) {
          out.push_back('\\');
          out.push_back(c);
        } else if (static_cast<unsigned char>(c) < 32) {
          char b[8];
          std::snprintf(b, sizeof b, "\\x%02x", static_cast<unsigned char>(c));
          out += b;
        } else {
          out.push_back(c);
        }
    }
  }
  out.push_back(q);
  return out;
}

void repr_into(const Value& v, std::string& out, int depth, bool as_str) {
  if (depth > kMaxValueDepth) {
    out += "[...]";
    return;
  }
  switch (v.kind()) {
    case ValueKind::none: out += "None"; return;
    case ValueKind::boolean: out += v.as_bool() ? "True" : "False"; return;
    case ValueKind::integer: out += std::to_string(v.as_int()); return;
    case ValueKind::real: out += format_float(v.as_double()); return;
    case ValueKind::string: out += as_str ? v.as_string() : quote(v.as_string()); return;
    case ValueKind::list:
    case ValueKind::tuple: {
      const bool is_list = v.kind() == ValueKind::list;
      out.push_back(is_list ? '[' : '(');
      const auto& items = v.items();
      for (std::size_t i = 0; i < items.size(); ++i) {
        if (i) out += ", ";
        repr_into(items[i], out, depth + 1, false);
      }
      if (!is_list && items.size() == 1) out.push_back(',');
      out.push_back(is_list ? ']' : ')');
      return;
    }
    case ValueKind::dict: {
      out.push_back('{');
      bool first = true;
      for (const auto& [k, val] : v.dict_items()) {
        if (!first) out += ", ";
        first = false;
        repr_into(k, out, depth + 1, false);
        out += ": ";
        repr_into(val, out, depth + 1, false);
      }
      out.push_back('}');
      return;
    }
    case ValueKind::slice:
      out += "slice(";
      repr_into(v.slice_start(), out, depth + 1, false);
      out += ", ";
      repr_into(v.slice_stop(), out, depth + 1, false);
      out += ", ";
      repr_into(v.slice_step(), out, depth + 1, false);
      out += ")";
      return;
    case ValueKind::range: {
      const auto& r = v.range_data();
      out += "range(" + std::to_string(r.start) + ", " + std::to_string(r.stop);
      if (r.step != 1) out += ", " + std::to_string(r.step);
      out += ")";
      return;
    }
    case ValueKind::array: {
      out += as_str ? "[" : "array([";
      const auto& a = v.array_values();
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (i) out += ", ";
        out += format_float(a[i]);
      }
      out += as_str ? "]" : "])";
      return;
    }
    case ValueKind::function: out += "<function " + v.function_name() + ">"; return;
    case ValueKind::host: out += v.host()->repr(); return;
  }
}

bool equal(const Value& a, const Value& b, int depth) {
  if (depth > kMaxValueDepth) return false;
  if (a.is_number() && b.is_number()) {
    if (a.kind() == ValueKind::real || b.kind() == ValueKind::real) return a.as_double() == b.as_double();
    return a.as_int() == b.as_int();
  }
  const bool seq_a = a.kind() == ValueKind::list || a.kind() == ValueKind::tuple;
  if (a.kind() != b.kind()) return false;
  if (seq_a) {
    const auto& x = a.items();
    const auto& y = b.items();
    if (x.size() != y.size()) return false;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (!equal(x[i], y[i], depth + 1)) return false;
    return true;
  }
  switch (a.kind()) {
    case ValueKind::none: return true;
    case ValueKind::string: return a.as_string() == b.as_string();
    case ValueKind::dict: {
      if (a.dict_items().size() != b.dict_items().size()) return false;
      for (const auto& [k, v] : a.dict_items()) {
        const Value* other = b.dict_find(k);
        if (!other || !equal(v, *other, depth + 1)) return false;
      }
      return true;
    }
    case ValueKind::range: {
      const auto& r = a.range_data();
      const auto& s = b.range_data();
      return r.start == s.start && r.stop == s.stop && r.step == s.step;
    }
    case ValueKind::array: return a.array_values() == b.array_values();
    case ValueKind::slice:
      return equal(a.slice_start(), b.slice_start(), depth + 1) && equal(a.slice_stop(), b.slice_stop(), depth + 1) &&
             equal(a.slice_step(), b.slice_step(), depth + 1);
    case ValueKind::function:
      return std::get<std::shared_ptr<const detail::FunctionData>>(a.storage()) ==
             std::get<std::shared_ptr<const detail::FunctionData>>(b.storage());
    case ValueKind::host: return a.host() == b.host();
    default: return false;
  }
}

}  // namespace

std::string Value::repr() const {
  std::string out;
  repr_into(*this, out, 0, false);
  return out;
}
std::string Value::str() const {
  if (kind() == ValueKind::string) return as_string();
  std::string out;
  repr_into(*this, out, 0, kind() == ValueKind::array);
  return out;
}

bool operator==(const Value& a, const Value& b) { return equal(a, b, 0); }

bool is_hashable(const Value& v) {
  switch (v.kind()) {
    case ValueKind::none:
    case ValueKind::boolean:
    case ValueKind::integer:
    case ValueKind::real:
    case ValueKind::string: return true;
    case ValueKind::tuple:
      for (const auto& x : v.items())
        if (!is_hashable(x)) return false;
      return true;
    default: return false;
  }
}

// ---------------------------------------------------------------- CallArgs

const Value* CallArgs::keyword(std::string_view name) const {
  for (const auto& k : keywords)
    if (k.name == name) return &k.value;
  return nullptr;
}

Result<void> CallArgs::expect(std::string_view function, std::size_t min_positional, std::size_t max_positional,
                              std::initializer_list<std::string_view> allowed_keywords) const {
  const std::string fn(function);
  if (positional.size() < min_positional || positional.size() > max_positional) {
    std::string want = min_positional == max_positional
                           ? std::to_string(min_positional)
                           : (max_positional == static_cast<std::size_t>(-1)
                                  ? "at least " + std::to_string(min_positional)
                                  : std::to_string(min_positional) + " to " + std::to_string(max_positional));
    return make_error(ErrorCode::code_error, fn + "() takes " + want + " positional argument" +
                                                 (max_positional == 1 && min_positional == 1 ? "" : "s") + " but " +
                                                 std::to_string(positional.size()) + " were given");
  }
  for (const auto& k : keywords) {
    bool ok_name = false;
    for (auto a : allowed_keywords) ok_name = ok_name || a == k.name;
    if (!ok_name) {
      std::string allowed;
      for (auto a : allowed_keywords) allowed += (allowed.empty() ? "" : ", ") + std::string(a);
      return make_error(ErrorCode::code_error,
                        fn + "() got an unexpected keyword argument '" + std::string(k.name) + "'" +
                            (allowed.empty() ? std::string(" (it takes none)") : " (allowed: " + allowed + ")"));
    }
  }
  return ok();
}

// ---------------------------------------------------------------- indices

Result<std::vector<IndexPart>> split_index(const Value& key) {
  auto one = [](const Value& v, std::size_t position, std::vector<IndexPart>& out) -> Result<void> {
    auto bad = [&](std::string_view what) {
      return make_error(ErrorCode::code_error, "index component " + std::to_string(position + 1) + " is " +
                                                   std::string(what) + "; indices must be numbers or slices");
    };
    if (v.is_number()) {
      out.push_back(IndexPart{IndexPart::Kind::single, v, {}, {}, {}});
      return ok();
    }
    if (v.kind() == ValueKind::slice) {
      for (const Value* b : {&v.slice_start(), &v.slice_stop(), &v.slice_step()})
        if (!b->is_none() && !b->is_number()) return bad(std::string("a slice with a ") + std::string(b->type_name()) + " bound");
      out.push_back(IndexPart{IndexPart::Kind::slice, {}, v.slice_start(), v.slice_stop(), v.slice_step()});
      return ok();
    }
    return bad(std::string("a ") + std::string(v.type_name()));
  };
  std::vector<IndexPart> parts;
  if (key.kind() == ValueKind::tuple) {
    const auto& items = key.items();
    for (std::size_t i = 0; i < items.size(); ++i) {
      auto r = one(items[i], i, parts);
      if (!r) return std::move(r).error();
    }
  } else {
    auto r = one(key, 0, parts);
    if (!r) return std::move(r).error();
  }
  return parts;
}

namespace {
Result<std::int64_t> index_number(const Value& v, const IndexResolution& how) {
  if (v.kind() == ValueKind::real) {
    const double d = v.as_double();
    if (!how.round_floats) return make_error(ErrorCode::code_error, "indices must be integers, not float");
    if (!std::isfinite(d) || std::fabs(d) > 9.0e15)
      return make_error(ErrorCode::code_error, "index " + format_float(d) + " is not a usable number");
    return static_cast<std::int64_t>(std::nearbyint(d));  // default rounding mode: half to even
  }
  return v.as_int();
}
}  // namespace

Result<IndexRange> resolve_index(const IndexPart& part, std::int64_t length, const IndexResolution& how) {
  if (part.kind == IndexPart::Kind::single) {
    auto n = index_number(part.index, how);
    if (!n) return std::move(n).error();
    std::int64_t i = *n;
    if (i < 0 && !how.clamp_singles) i += length;
    if (how.clamp_singles) {
      i = std::max<std::int64_t>(0, std::min<std::int64_t>(i, length - 1));
    } else if (i < 0 || i >= length) {
      return make_error(ErrorCode::code_error,
                        "index " + std::to_string(*n) + " is out of range for an axis of size " + std::to_string(length));
    }
    return IndexRange{i, i + 1, 1};
  }
  std::int64_t step = 1;
  if (!part.step.is_none()) {
    auto s = index_number(part.step, how);
    if (!s) return std::move(s).error();
    step = *s;
  }
  if (step == 0) return make_error(ErrorCode::code_error, "slice step cannot be zero");
  auto bound = [&](const Value& b, std::int64_t fallback) -> Result<std::int64_t> {
    if (b.is_none()) return fallback;
    auto n = index_number(b, how);
    if (!n) return std::move(n).error();
    std::int64_t i = *n;
    if (i < 0) i += length;
    if (step > 0) return std::max<std::int64_t>(0, std::min(i, length));
    return std::max<std::int64_t>(-1, std::min(i, length - 1));
  };
  auto start = bound(part.start, step > 0 ? 0 : length - 1);
  if (!start) return std::move(start).error();
  auto stop = bound(part.stop, step > 0 ? length : -1);
  if (!stop) return std::move(stop).error();
  return IndexRange{*start, *stop, step};
}

// ---------------------------------------------------------------- HostObject defaults

Result<Value> HostObject::get_attr(std::string_view name, CallContext&) {
  return make_error(ErrorCode::code_error, "'" + type_name() + "' object has no attribute '" + std::string(name) + "'");
}
Result<Value> HostObject::get_item(const Value&, CallContext&) {
  return make_error(ErrorCode::code_error, "'" + type_name() + "' object is not subscriptable");
}
Result<void> HostObject::set_item(const Value&, const Value&, CallContext&) {
  return make_error(ErrorCode::code_error, "'" + type_name() + "' object does not support item assignment");
}
Result<Value> HostObject::call(const CallArgs&) {
  return make_error(ErrorCode::code_error, "'" + type_name() + "' object is not callable");
}
Result<std::int64_t> HostObject::length(CallContext&) {
  return make_error(ErrorCode::code_error, "object of type '" + type_name() + "' has no len()");
}
Result<std::vector<Value>> HostObject::iterate(CallContext&) {
  return make_error(ErrorCode::code_error, "'" + type_name() + "' object is not iterable");
}
std::string HostObject::repr() const { return "<" + type_name() + ">"; }

}  // namespace vireskill::lmp
