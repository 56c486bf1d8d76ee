#pragma once
// Byte encodings used across the library, one implementation each: base64
// (image data URLs, report images, embedding replies) and FNV-1a 64 (content
// hashes, call-log keys, image fingerprints, the lexical embedder's buckets).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vireskill/export.hpp"

namespace vireskill {

/// Standard base64 (RFC 4648 section 4, with padding).
[[nodiscard]] VIRESKILL_EXPORT std::string base64_encode(std::span<const std::uint8_t> bytes);
/// Decodes standard base64 (padding optional); nullopt for a character
/// outside the alphabet or anything but '=' after the first '='.
[[nodiscard]] VIRESKILL_EXPORT std::optional<std::vector<std::uint8_t>> base64_decode(std::string_view text);

inline constexpr std::uint64_t kFnv1a64Offset = 0xcbf29ce484222325ULL;
inline constexpr std::uint64_t kFnv1a64Prime = 0x100000001b3ULL;

/// FNV-1a, 64 bit, continuing from `state`: stable across platforms and runs
/// (std::hash is not). Not a cryptographic hash.
[[nodiscard]] constexpr std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t state = kFnv1a64Offset) noexcept {
  for (const char c : bytes) {
    state ^= static_cast<unsigned char>(c);
    state *= kFnv1a64Prime;
  }
  return state;
}

/// `text` with A-Z lower-cased, every other byte kept (whatever the locale).
[[nodiscard]] VIRESKILL_EXPORT std::string ascii_lower(std::string_view text);

/// A 64-bit value as 16 lower-case hex digits.
[[nodiscard]] VIRESKILL_EXPORT std::string hex64(std::uint64_t value);
/// fnv1a64 of `bytes` as 16 lower-case hex digits (image fingerprints).
[[nodiscard]] VIRESKILL_EXPORT std::string fnv1a64_hex(std::span<const std::uint8_t> bytes);

}  // namespace vireskill
