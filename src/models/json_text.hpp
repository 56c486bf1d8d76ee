#pragma once
// Private helper of the models module: printable snippets of untrusted text
// (JSON text that never throws is json_detail::dump, core/json_internal.hpp).
#include <string>
#include <string_view>

namespace vireskill::models_detail {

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
