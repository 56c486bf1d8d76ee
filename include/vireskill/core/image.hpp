#pragma once
// Encoding frames for reports and model prompts.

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
/// Standard base64 (RFC 4648, with padding), e.g. for data: URLs.
VIRESKILL_EXPORT std::string base64_encode(const std::vector<std::uint8_t>& bytes);

}  // namespace vireskill
