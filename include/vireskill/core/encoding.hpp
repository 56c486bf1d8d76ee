#pragma once
// Byte encodings used across the library, one implementation each: base64
// (image data URLs, report images, embedding replies), FNV-1a 64 (content
// hashes, call-log keys, image fingerprints, the lexical embedder's buckets)
// and SplitMix64 (seed-derived streams: scenes, samplers, perception noise).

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

/// SplitMix64's output function (Steele, Lea and Flood 2014): a bijective,
/// well-spread mix of 64 bits; the same on every platform (std's
/// distributions are not).
[[nodiscard]] constexpr std::uint64_t splitmix64_mix(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
/// SplitMix64's increment (the golden ratio's 64-bit fraction).
inline constexpr std::uint64_t kSplitmix64Gamma = 0x9e3779b97f4a7c15ULL;
/// The next value of the SplitMix64 stream in `state` (advanced by one step).
[[nodiscard]] constexpr std::uint64_t splitmix64_next(std::uint64_t& state) noexcept {
  return splitmix64_mix(state += kSplitmix64Gamma);
}
/// A uniform double in [0, 1) from the next value's top 53 bits.
[[nodiscard]] constexpr double splitmix64_unit(std::uint64_t& state) noexcept {
  return static_cast<double>(splitmix64_next(state) >> 11) * 0x1.0p-53;
}

/// `text` with A-Z lower-cased, every other byte kept (whatever the locale).
[[nodiscard]] VIRESKILL_EXPORT std::string ascii_lower(std::string_view text);

/// A 64-bit value as 16 lower-case hex digits.
[[nodiscard]] VIRESKILL_EXPORT std::string hex64(std::uint64_t value);
/// fnv1a64 of `bytes` as 16 lower-case hex digits (image fingerprints).
[[nodiscard]] VIRESKILL_EXPORT std::string fnv1a64_hex(std::span<const std::uint8_t> bytes);

}  // namespace vireskill
