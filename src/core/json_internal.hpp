#pragma once
// Private: nlohmann-json forms of the core types, for modules that embed them
// in larger documents (skill store rows, JSON-lines export, reports), and the
// one path-precise JSON reader every untrusted document is read with (core
// types, task files, model configs, journals, wire replies). Never include
// from include/vireskill/.
//
// The out-of-line functions carry VIRESKILL_EXPORT because the C ABI
// (libvireskill_c) and the MuJoCo world read their JSON with them; they are
// built from the same release and this header is not installed, so this is
// not C++ API.

#include <cstdio>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include "vireskill/core/json.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/usage.hpp"
#include "vireskill/export.hpp"

namespace vireskill::json_detail {

using nlohmann::json;

/// JSON text that never throws: invalid UTF-8 in strings (model output, a
/// user's task text) is replaced by U+FFFD. Compact unless `indent` >= 0.
inline std::string dump(const json& j, int indent = -1) {
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

VIRESKILL_EXPORT json to_value(const Task& task);
VIRESKILL_EXPORT json to_value(const Plan& plan);
VIRESKILL_EXPORT json to_value(const Skill& skill);
VIRESKILL_EXPORT json to_value(const Diagnosis& diagnosis);
VIRESKILL_EXPORT json to_value(const Rollout& rollout);
VIRESKILL_EXPORT json to_value(const Error& error);

VIRESKILL_EXPORT Result<Task> task_from_value(const json& j);
VIRESKILL_EXPORT Result<Plan> plan_from_value(const json& j);
VIRESKILL_EXPORT Result<Skill> skill_from_value(const json& j);
VIRESKILL_EXPORT Result<Diagnosis> diagnosis_from_value(const json& j);
VIRESKILL_EXPORT Result<Rollout> rollout_from_value(const json& j);

/// Parses text into a json value; parse_error with the byte offset on failure.
VIRESKILL_EXPORT Result<json> parse(std::string_view text);
/// The path of the first key that appears twice in one object of `text`
/// ("$.objects[0].mass"; nlohmann-json would keep the last silently), or
/// nullopt: none, or `text` is not JSON (parse() says why).
VIRESKILL_EXPORT std::optional<std::string> duplicate_key(std::string_view text);

// Geometry forms (docs/schema.md); the readers throw ReadError naming `path`.
VIRESKILL_EXPORT Eigen::Vector3d vec3(const json& j, const std::string& path);
VIRESKILL_EXPORT json pose_to_value(const Pose& pose);
VIRESKILL_EXPORT Pose pose_from(const json& j, const std::string& path);
VIRESKILL_EXPORT json aabb_to_value(const Aabb& box);
VIRESKILL_EXPORT Aabb aabb_from(const json& j, const std::string& path);
VIRESKILL_EXPORT json scene_state_to_value(const SceneState& state);
VIRESKILL_EXPORT json end_effector_to_value(const EndEffectorState& end_effector);
VIRESKILL_EXPORT EndEffectorState end_effector_from(const json& j, const std::string& path);
/// {phase: {"calls", "failed", "prompt_tokens", "completion_tokens", "seconds"}}
VIRESKILL_EXPORT json usage_to_value(const std::map<std::string, ModelUsage>& usage);
VIRESKILL_EXPORT SceneState scene_state_from(const json& j, const std::string& path);

// ---- the path-precise reader ------------------------------------------------
// Each accessor takes the value and its JSON path ("$.regions.bowl.ranges[0]")
// and throws ReadError("<path>: <what>") when the value is missing or of the
// wrong kind; read() turns that into a parse_error at the document's boundary.

struct VIRESKILL_EXPORT ReadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] inline void fail(const std::string& path, const std::string& what) { throw ReadError(path + ": " + what); }

inline std::string member_path(const std::string& path, std::string_view key) { return path + "." + std::string(key); }
inline std::string element_path(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

inline const json& object(const json& j, const std::string& path) {
  if (!j.is_object()) fail(path, "expected an object");
  return j;
}
/// Fails at `<path>.<key>` for a member of the object `o` whose key is not in
/// `known` (a misspelt "weight" for "mass" must not pass silently). A
/// "$comment" member is allowed in every object.
inline void only_keys(const json& o, const std::string& path, std::initializer_list<std::string_view> known) {
  if (!o.is_object()) return;
  for (auto it = o.begin(); it != o.end(); ++it) {
    if (it.key() == "$comment") continue;
    bool found = false;
    for (const auto k : known) found = found || k == it.key();
    if (found) continue;
    std::string list;
    for (const auto k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    fail(member_path(path, it.key()), "unknown key (known here: " + list + ")");
  }
}
/// Reads an options object member by member: `on_key(key, value, path)`
/// returns false for a key it does not know, which fails naming the path and
/// the `known` keys.
inline void read_members(const json& j, const std::string& path, const char* known,
                         const std::function<bool(const std::string& key, const json& value, const std::string& path)>& on_key) {
  object(j, path);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string p = member_path(path, it.key());
    if (!on_key(it.key(), *it, p)) fail(p, std::string("unknown key (") + known + ")");
  }
}
inline const json& field(const json& j, const char* key, const std::string& path) {
  object(j, path);
  auto it = j.find(key);
  if (it == j.end()) fail(member_path(path, key), "missing");
  return *it;
}
/// The member, or nullptr when it is absent or null.
inline const json* optional_field(const json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  auto it = j.find(key);
  return (it == j.end() || it->is_null()) ? nullptr : &*it;
}
inline std::string str(const json& j, const std::string& path) {
  if (!j.is_string()) fail(path, "expected a string");
  return j.get<std::string>();
}
inline std::string str_field(const json& j, const char* key, const std::string& path) {
  return str(field(j, key, path), member_path(path, key));
}
inline std::string str_or(const json& j, const char* key, const std::string& path, std::string fallback = {}) {
  const json* v = optional_field(j, key);
  return v ? str(*v, member_path(path, key)) : fallback;
}
inline double num(const json& j, const std::string& path) {
  if (!j.is_number()) fail(path, "expected a number");
  return j.get<double>();
}
/// A number within [lo, hi] (JSON numbers are finite; huge ones are refused by the range).
inline double num_in(const json& j, const std::string& path, double lo, double hi, const char* unit = "") {
  const double v = num(j, path);
  if (!(v >= lo && v <= hi)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "must lie in [%g, %g]%s%s, got %g", lo, hi, *unit ? " " : "", unit, v);
    fail(path, buf);
  }
  return v;
}
inline long long integer(const json& j, const std::string& path) {
  if (!j.is_number_integer() && !j.is_number_unsigned()) fail(path, "expected an integer");
  return j.get<long long>();
}
template <class Int>
Int int_or(const json& j, const char* key, const std::string& path, Int fallback) {
  const json* v = optional_field(j, key);
  if (!v) return fallback;
  if constexpr (std::is_unsigned_v<Int>) {
    if (!v->is_number_unsigned() && !(v->is_number_integer() && v->get<long long>() >= 0))
      fail(member_path(path, key), "expected a non-negative integer");
    return v->get<Int>();
  } else {
    return static_cast<Int>(integer(*v, member_path(path, key)));
  }
}
inline bool boolean(const json& j, const std::string& path) {
  if (!j.is_boolean()) fail(path, "expected true or false");
  return j.get<bool>();
}
inline const json& array(const json& j, const std::string& path) {
  if (!j.is_array()) fail(path, "expected an array");
  return j;
}

/// Runs a reader: ReadError and nlohmann's own exceptions become parse_error
/// (prefixed with `what`), a newer schema (std::length_error) version_mismatch.
template <class F>
auto read(F&& f, const std::string& what = {}) -> decltype(f()) {
  const std::string prefix = what.empty() ? std::string() : what + ": ";
  try {
    return f();
  } catch (const ReadError& e) {
    return make_error(ErrorCode::parse_error, prefix + e.what());
  } catch (const std::length_error& e) {
    return make_error(ErrorCode::version_mismatch, prefix + e.what());
  } catch (const std::exception& e) {
    return make_error(ErrorCode::parse_error, prefix + e.what());
  }
}

/// parse(text), then read(f(document), what): a config's JSON form.
template <class T, class F>
Result<T> read_text(std::string_view text, const std::string& what, F&& f) {
  auto doc = parse(text);
  if (!doc) return std::move(doc).error();
  return read([&]() -> Result<T> { return f(*doc); }, what);
}

}  // namespace vireskill::json_detail
