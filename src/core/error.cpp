#include "vireskill/core/error.hpp"

#include <array>
#include <utility>

namespace vireskill {
namespace {
constexpr std::array<std::pair<ErrorCode, std::string_view>, 24> kNames{{
    {ErrorCode::invalid_argument, "invalid_argument"},
    {ErrorCode::out_of_range, "out_of_range"},
    {ErrorCode::not_found, "not_found"},
    {ErrorCode::already_exists, "already_exists"},
    {ErrorCode::unsupported, "unsupported"},
    {ErrorCode::parse_error, "parse_error"},
    {ErrorCode::version_mismatch, "version_mismatch"},
    {ErrorCode::io_error, "io_error"},
    {ErrorCode::corrupt_data, "corrupt_data"},
    {ErrorCode::cancelled, "cancelled"},
    {ErrorCode::deadline_exceeded, "deadline_exceeded"},
    {ErrorCode::code_error, "code_error"},
    {ErrorCode::no_path, "no_path"},
    {ErrorCode::out_of_workspace, "out_of_workspace"},
    {ErrorCode::envelope_violation, "envelope_violation"},
    {ErrorCode::model_unavailable, "model_unavailable"},
    {ErrorCode::rate_limited, "rate_limited"},
    {ErrorCode::bad_response, "bad_response"},
    {ErrorCode::budget_exceeded, "budget_exceeded"},
    {ErrorCode::unsupported_instruction, "unsupported_instruction"},
    {ErrorCode::cache_miss, "cache_miss"},
    {ErrorCode::environment_error, "environment_error"},
    {ErrorCode::user, "user"},
    {ErrorCode::internal, "internal"},
}};
}  // namespace

std::string_view to_string(ErrorCode code) noexcept {
  for (const auto& [c, n] : kNames)
    if (c == code) return n;
  return "unknown";
}

bool error_code_from_string(std::string_view name, ErrorCode& out) noexcept {
  for (const auto& [c, n] : kNames)
    if (n == name) {
      out = c;
      return true;
    }
  return false;
}

std::string Error::describe() const {
  std::string s(to_string(code));
  if (!message.empty()) {
    s += ": ";
    s += message;
  }
  return s;
}

}  // namespace vireskill
