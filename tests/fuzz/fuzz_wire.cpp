// Fuzz target for the OpenAI-compatible wire format: whatever a server sends
// back, parsing a chat or embedding reply and extracting a server error
// message end in a value or a typed error with a message — never a crash,
// a throw or an unbounded message.
//
// The first byte picks the parser; the rest is the reply body.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vireskill/models/openai_wire.hpp"

using namespace vireskill;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view body(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 4) {
    case 0:
    case 1: {
      auto r = openai::parse_chat_response(body, data[0] % 4 == 1);
      if (!r && (r.error().code != ErrorCode::bad_response || r.error().message.empty())) __builtin_trap();
      break;
    }
    case 2: {
      auto r = openai::parse_embedding_response(body, 1 + data[0] / 64);
      if (r) {
        for (const auto& v : *r)
          for (float x : v)
            if (!(x == x)) __builtin_trap();  // NaN must have been refused
      } else if (r.error().message.empty()) {
        __builtin_trap();
      }
      break;
    }
    default: {
      const auto m = openai::server_error_message(body);
      if (m.size() > 4096) __builtin_trap();  // never the whole page
      break;
    }
  }
  return 0;
}
