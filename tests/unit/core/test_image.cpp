#include <catch2/catch.hpp>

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
}
