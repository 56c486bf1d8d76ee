// Fuzz target for model config files (docs/models.md): any text is a valid
// ModelConfig or a typed error with a message; a config that parses also
// validates.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vireskill/models/model_config.hpp"

using namespace vireskill;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto c = model_config_from_json(text);
  if (!c) {
    if (c.error().message.empty()) __builtin_trap();
    return 0;
  }
  if (!validate(*c)) __builtin_trap();  // from_json promises a validated config
  (void)c->describe();                   // never prints the key, never crashes
  return 0;
}
