#include <catch2/catch.hpp>

#include "vireskill/core/error.hpp"

using namespace vireskill;

TEST_CASE("Result holds a value or an error", "[core][error]") {
  Result<int> good = 42;
  REQUIRE(good.ok());
  CHECK(*good == 42);
  CHECK(good.value_or(7) == 42);

  Result<int> bad = make_error(ErrorCode::no_path, "blocked by 'box'");
  REQUIRE_FALSE(bad.ok());
  CHECK(bad.error().code == ErrorCode::no_path);
  CHECK(bad.value_or(7) == 7);
  CHECK(bad.error().describe() == "no_path: blocked by 'box'");

  Result<void> v = ok();
  CHECK(v.ok());
  Result<void> e = make_error(ErrorCode::io_error, "disk");
  CHECK_FALSE(e.ok());
  CHECK(e.error().code == ErrorCode::io_error);
}

TEST_CASE("Error codes have stable names and numbers", "[core][error]") {
  // The numbers are the C ABI's (negated): changing one breaks hosts.
  CHECK(static_cast<int>(ErrorCode::invalid_argument) == 1);
  CHECK(static_cast<int>(ErrorCode::code_error) == 12);
  CHECK(static_cast<int>(ErrorCode::internal) == 24);
  CHECK(static_cast<int>(ErrorCode::busy) == 25);
  for (int i = 1; i <= 25; ++i) {
    const auto code = static_cast<ErrorCode>(i);
    const auto name = to_string(code);
    CHECK(name != "unknown");
    ErrorCode back{};
    REQUIRE(error_code_from_string(name, back));
    CHECK(back == code);
  }
  ErrorCode out{};
  CHECK_FALSE(error_code_from_string("no_such_code", out));
}

TEST_CASE("printable: untrusted bytes are escaped and bounded", "[core][error]") {
  CHECK(printable("plain text") == "plain text");
  CHECK(printable("caf\xc3\xa9 \xe2\x9c\x93") == "caf\xc3\xa9 \xe2\x9c\x93");  // valid UTF-8 stays
  CHECK(printable(std::string("a\nb\tc\x01\x7f", 7)) == "a\\nb\\tc\\x01\\x7f");
  CHECK(printable("\xff\xfe bad") == "\\xff\\xfe bad");
  CHECK(printable("\xc3") == "\\xc3");                 // truncated sequence
  CHECK(printable("\xed\xa0\x80") == "\\xed\\xa0\\x80");  // a UTF-16 surrogate is not UTF-8
  CHECK(printable("\xc0\xaf") == "\\xc0\\xaf");         // overlong
  const std::string big(1000, 'x');
  const std::string cut = printable(big, 10);
  CHECK(cut == "xxxxxxxxxx... (990 more bytes)");
  CHECK(printable(std::string(3, '\0')) == "\\x00\\x00\\x00");
}
