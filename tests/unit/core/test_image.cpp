#include <catch2/catch.hpp>

#include "vireskill/core/encoding.hpp"
#include "vireskill/core/image.hpp"

using namespace vireskill;

TEST_CASE("Frames encode to PNG", "[core][image]") {
  Frame f;
  f.width = 4;
  f.height = 2;
  f.rgb.assign(4 * 2 * 3, 200);
  auto png = encode_png(f);
  REQUIRE(png.ok());
  REQUIRE(png->size() > 8);
  CHECK((*png)[0] == 0x89);
  CHECK((*png)[1] == 'P');
  CHECK((*png)[2] == 'N');
  CHECK((*png)[3] == 'G');
  f.rgb.pop_back();
  CHECK(encode_png(f).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("base64 follows RFC 4648", "[core][image]") {
  auto b = [](std::string s) { return base64_encode(std::vector<std::uint8_t>(s.begin(), s.end())); };
  CHECK(b("") == "");
  CHECK(b("f") == "Zg==");
  CHECK(b("fo") == "Zm8=");
  CHECK(b("foo") == "Zm9v");
  CHECK(b("foobar") == "Zm9vYmFy");
  // The one decoder round-trips every length and refuses what is not base64.
  for (std::size_t n = 0; n < 40; ++n) {
    std::vector<std::uint8_t> bytes(n);
    for (std::size_t i = 0; i < n; ++i) bytes[i] = static_cast<std::uint8_t>(i * 37 + 11);
    auto back = base64_decode(base64_encode(bytes));
    REQUIRE(back);
    CHECK(*back == bytes);
  }
  CHECK_FALSE(base64_decode("Zm9v!"));
  CHECK_FALSE(base64_decode("Zg==Zg"));
}

TEST_CASE("FNV-1a 64 has the reference values", "[core][encoding]") {
  CHECK(fnv1a64("") == kFnv1a64Offset);
  CHECK(hex64(fnv1a64("a")) == "af63dc4c8601ec8c");
  CHECK(hex64(fnv1a64("foobar")) == "85944171f73967e8");
  // Continuing from a state equals hashing the concatenation.
  CHECK(fnv1a64("bar", fnv1a64("foo")) == fnv1a64("foobar"));
  static_assert(fnv1a64("") == kFnv1a64Offset, "usable at compile time");
}

TEST_CASE("SplitMix64 has the reference stream", "[core][encoding]") {
  // The reference implementation (Vigna's splitmix64.c) from x = 1234567.
  std::uint64_t state = 1234567;
  for (const std::uint64_t expected : {6457827717110365317ULL, 3203168211198807973ULL, 9817491932198370423ULL,
                                       4593380528125082431ULL, 16408922859458223821ULL})
    CHECK(splitmix64_next(state) == expected);
  CHECK(state == 1234567 + 5 * kSplitmix64Gamma);
  std::uint64_t a = 7, b = 7;
  const double u = splitmix64_unit(a);
  CHECK(u == static_cast<double>(splitmix64_next(b) >> 11) * 0x1.0p-53);
  CHECK(u >= 0.0);
  CHECK(u < 1.0);
}

TEST_CASE("ascii_lower lower-cases A-Z only", "[core][encoding]") {
  CHECK(ascii_lower("Retry-After: 3") == "retry-after: 3");
  CHECK(ascii_lower("") == "");
  CHECK(ascii_lower("\xC3\x89t\xC3\xA9") == "\xC3\x89t\xC3\xA9");  // UTF-8 bytes kept as they are
}

TEST_CASE("decode_png reads back what encode_png wrote, and refuses what is no image", "[core][image]") {
  Frame f;
  f.width = 5;
  f.height = 2;
  for (int i = 0; i < 5 * 2 * 3; ++i) f.rgb.push_back(static_cast<std::uint8_t>(i * 9));
  auto png = encode_png(f);
  REQUIRE(png);
  auto back = decode_png(*png);
  REQUIRE(back);
  CHECK(back->width == 5);
  CHECK(back->height == 2);
  CHECK(back->rgb == f.rgb);
  for (const std::vector<std::uint8_t>& bad : {std::vector<std::uint8_t>{}, std::vector<std::uint8_t>{1, 2, 3, 4},
                                               std::vector<std::uint8_t>(png->begin(), png->begin() + 20)}) {
    auto r = decode_png(bad);
    REQUIRE_FALSE(r);
    CHECK(r.error().code == ErrorCode::parse_error);
  }
}
