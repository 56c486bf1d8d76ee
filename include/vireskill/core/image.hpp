#pragma once
// Encoding frames for reports and model prompts (base64: core/encoding.hpp),
// and reading them back (the evidence frames kept beside a journal).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/core/frame.hpp"
#include "vireskill/export.hpp"

namespace vireskill {

/// The frame as a PNG file. invalid_argument for a malformed frame.
VIRESKILL_EXPORT Result<std::vector<std::uint8_t>> encode_png(const Frame& frame);
/// The RGB pixels of a PNG file (any PNG colour type, converted to 8-bit
/// RGB; the frame's step and time are not in the file: -1 and 0).
/// parse_error naming why for bytes that are not a PNG image.
VIRESKILL_EXPORT Result<Frame> decode_png(std::span<const std::uint8_t> png);

}  // namespace vireskill
