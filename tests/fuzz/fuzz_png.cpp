// Fuzz target for decode_png (vireskill/core/image.hpp): the evidence frames
// beside a journal are read back on a resume, so any bytes in those files —
// truncated, edited, not an image — must decode to a well-formed frame or a
// typed error, never a crash.
#include <cstddef>
#include <cstdint>
#include <span>

#include "vireskill/core/image.hpp"

using namespace vireskill;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto r = decode_png(std::span<const std::uint8_t>(data, size));
  if (r) {
    if (!r->well_formed()) __builtin_trap();
  } else if (r.error().code != ErrorCode::parse_error || r.error().message.empty()) {
    __builtin_trap();
  }
  return 0;
}
