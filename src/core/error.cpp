#include "vireskill/core/error.hpp"

#include <array>
#include <utility>

namespace vireskill {
namespace {
constexpr std::array<std::pair<ErrorCode, std::string_view>, 25> kNames{{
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
    {ErrorCode::busy, "busy"},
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

namespace {
// Length of the valid UTF-8 sequence starting at s[i] (0 if invalid).
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  std::size_t n = 0;
  unsigned min = 0;
  if (b < 0x80) return 1;
  if ((b & 0xE0) == 0xC0) n = 2, min = 0x80;
  else if ((b & 0xF0) == 0xE0) n = 3, min = 0x800;
  else if ((b & 0xF8) == 0xF0) n = 4, min = 0x10000;
  else return 0;
  if (i + n > s.size()) return 0;
  unsigned cp = b & (0x7F >> n);
  for (std::size_t k = 1; k < n; ++k) {
    const auto c = static_cast<unsigned char>(s[i + k]);
    if ((c & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (c & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}
}  // namespace

std::string printable(std::string_view bytes, std::size_t max_bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  std::size_t i = 0;
  while (i < bytes.size() && i < max_bytes) {
    const auto b = static_cast<unsigned char>(bytes[i]);
    const std::size_t n = utf8_length(bytes, i);
    if (n == 1 && b >= 0x20 && b != 0x7F) {
      out += static_cast<char>(b);
    } else if (b == '\n') {
      out += "\\n";
    } else if (b == '\t') {
      out += "\\t";
    } else if (n > 1) {
      out.append(bytes.substr(i, n));
      i += n;
      continue;
    } else {
      out += "\\x";
      out += kHex[b >> 4];
      out += kHex[b & 15];
    }
    ++i;
  }
  if (i < bytes.size()) out += "... (" + std::to_string(bytes.size() - i) + " more bytes)";
  return out;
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
