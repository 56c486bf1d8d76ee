#pragma once
// Private helpers of the models module: JSON text that never throws on bad
// UTF-8, and printable snippets of untrusted text.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace vireskill::models_detail {

/// Compact JSON; invalid UTF-8 in strings is replaced (U+FFFD), never thrown.
inline std::string dump(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

/// At most `max_bytes` of `text`, control characters shown as spaces,
/// "..." appended when cut.
inline std::string snippet(std::string_view text, std::size_t max_bytes) {
  std::string out(text.substr(0, max_bytes));
  for (char& ch : out)
    if (static_cast<unsigned char>(ch) < 0x20) ch = ' ';
  if (text.size() > max_bytes) out += "...";
  return out;
}

}  // namespace vireskill::models_detail
