#pragma once
// Encoding frames for reports and model prompts (base64: core/encoding.hpp).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/frame.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// The frame as a PNG file. invalid_argument for a malformed frame.
VIRESKILL_EXPORT Result<std::vector<std::uint8_t>> encode_png(const Frame& frame);

}  // namespace vireskill
