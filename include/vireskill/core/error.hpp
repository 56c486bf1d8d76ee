#pragma once
// Result<T> and Error: how every expected failure in vireskill is reported.
//
// Expected failures (a malformed model reply, no collision-free path, a
// missing skill, a dead endpoint) are values, never exceptions. ErrorCode is
// stable and maps one-to-one onto the C ABI's negative codes (VSK_E*):
// c_code = -static_cast<int>(code). Never renumber; only append.

#include <cassert>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "vireskill/export.hpp"

namespace vireskill {

enum class ErrorCode : int {
  invalid_argument = 1,      ///< a caller passed a value that can never work (NaN, empty id, wrong shape)
  out_of_range = 2,          ///< an index or value outside its documented range
  not_found = 3,             ///< a named thing (task, object, skill version) does not exist
  already_exists = 4,
  unsupported = 5,           ///< the operation is not available in this build or implementation
  parse_error = 6,           ///< malformed JSON / text from outside (files, C ABI, model replies)
  version_mismatch = 7,      ///< newer schema or unknown struct size: refuse rather than guess
  io_error = 8,              ///< file system or database I/O failed
  corrupt_data = 9,          ///< stored data fails its integrity check
  cancelled = 10,            ///< the caller's stop token was triggered
  deadline_exceeded = 11,    ///< the caller's deadline passed
  code_error = 12,           ///< generated LMP code failed to compile or run (message is LLM-readable)
  no_path = 13,              ///< no collision-free motion within the budget
  out_of_workspace = 14,     ///< a target or waypoint lies outside the workspace
  envelope_violation = 15,   ///< the safety envelope rejected a trajectory
  model_unavailable = 16,    ///< endpoint unreachable, timed out, or 5xx after retries
  rate_limited = 17,         ///< 429 after retries
  bad_response = 18,         ///< the model answered, but not in the required form
  budget_exceeded = 19,      ///< the run's model call/token budget is spent, or an interpreter budget
  unsupported_instruction = 20,  ///< a planner cannot parse the instruction
  cache_miss = 21,           ///< replay needed an LMP program the skill does not have
  environment_error = 22,    ///< the host's Environment reported a failure
  user = 23,                 ///< a host callback failed (C ABI: VSK_EUSER)
  internal = 24,             ///< a bug in vireskill: please report it
  busy = 25,                 ///< held by another run or process (e.g. an output directory's lock)
};

/// The stable lower-case name of a code ("no_path"), as used in JSON and logs.
VIRESKILL_EXPORT std::string_view to_string(ErrorCode code) noexcept;
/// Inverse of to_string; false when the name is unknown.
VIRESKILL_EXPORT bool error_code_from_string(std::string_view name, ErrorCode& out) noexcept;

struct Error {
  ErrorCode code = ErrorCode::internal;
  std::string message;

  /// "no_path: no collision-free path around 'blue box'"
  [[nodiscard]] VIRESKILL_EXPORT std::string describe() const;
  friend bool operator==(const Error&, const Error&) = default;
};

/// `bytes` made safe to show in a message or a terminal: valid printable
/// UTF-8 is kept, control characters and invalid bytes become \xNN (\n, \t
/// as such), and text beyond `max_bytes` is cut with a note of how much.
/// Use it for every untrusted byte string an error message quotes.
[[nodiscard]] VIRESKILL_EXPORT std::string printable(std::string_view bytes, std::size_t max_bytes = 200);

/// Whether the error is a stop asked for (cancelled, or the deadline passed)
/// rather than a failure of the work itself.
[[nodiscard]] inline bool is_stop(const Error& e) noexcept {
  return e.code == ErrorCode::cancelled || e.code == ErrorCode::deadline_exceeded;
}

/// Shorthand for building an Error.
inline Error make_error(ErrorCode code, std::string message) { return Error{code, std::move(message)}; }

/// Either a T or an Error. Access to the wrong alternative is a programmer
/// error (asserted in debug builds).
template <class T>
class [[nodiscard]] Result {
 public:
  using value_type = T;
  Result(const T& v) : data_(std::in_place_index<0>, v) {}               // NOLINT(implicit)
  Result(T&& v) : data_(std::in_place_index<0>, std::move(v)) {}         // NOLINT(implicit)
  Result(Error e) : data_(std::in_place_index<1>, std::move(e)) {}       // NOLINT(implicit)
  template <class U, class = std::enable_if_t<std::is_constructible_v<T, U&&> &&
                                              !std::is_same_v<std::decay_t<U>, T> &&
                                              !std::is_same_v<std::decay_t<U>, Error> &&
                                              !std::is_same_v<std::decay_t<U>, Result>>>
  Result(U&& v) : data_(std::in_place_index<0>, T(std::forward<U>(v))) {}  // NOLINT(implicit)

  [[nodiscard]] bool ok() const noexcept { return data_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  [[nodiscard]] T& value() & { assert(ok()); return std::get<0>(data_); }
  [[nodiscard]] const T& value() const& { assert(ok()); return std::get<0>(data_); }
  [[nodiscard]] T&& value() && { assert(ok()); return std::get<0>(std::move(data_)); }
  [[nodiscard]] const Error& error() const& { assert(!ok()); return std::get<1>(data_); }
  [[nodiscard]] Error&& error() && { assert(!ok()); return std::get<1>(std::move(data_)); }

  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  template <class U>
  [[nodiscard]] T value_or(U&& fallback) const& { return ok() ? value() : T(std::forward<U>(fallback)); }

 private:
  std::variant<T, Error> data_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error e) : error_(std::move(e)), ok_(false) {}  // NOLINT(implicit)
  [[nodiscard]] bool ok() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  [[nodiscard]] const Error& error() const& { assert(!ok_); return error_; }
  [[nodiscard]] Error&& error() && { assert(!ok_); return std::move(error_); }

 private:
  Error error_{};
  bool ok_ = true;
};

/// The success value of Result<void>: `return ok();`
inline Result<void> ok() { return {}; }

}  // namespace vireskill
