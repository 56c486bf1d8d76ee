#pragma once
// The PostgreSQL server the tests use: ctest starts one (fixture "postgres",
// tests/support/postgres_server.sh) and passes its URL in
// VIRESKILL_TEST_POSTGRES. Each test takes schemas of its own, so tests run
// in parallel against one server. A test that needs to stop or restart a
// server starts a private one (PrivatePostgres).
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace vireskill::test {

/// The shared server's URL; throws (the test fails) when ctest did not start one.
inline std::string postgres_url() {
  const char* url = std::getenv("VIRESKILL_TEST_POSTGRES");
  if (!url || !*url)
    throw std::runtime_error(
        "VIRESKILL_TEST_POSTGRES is not set: run this test through ctest (its fixture starts a PostgreSQL server), "
        "or set it to a server's URL, e.g. postgresql:///db?host=/tmp/socket");
  return url;
}

/// A schema name no other test (or process) uses.
inline std::string unique_schema(const std::string& prefix) {
  static std::atomic<int> counter{0};
  return prefix + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
}

/// `url` with schema=NAME added.
inline std::string with_schema(const std::string& url, const std::string& schema) {
  return url + (url.find('?') == std::string::npos ? "?" : "&") + "schema=" + schema;
}

#ifdef VIRESKILL_POSTGRES_SERVER_SCRIPT
/// A server of the test's own (started in the constructor, removed in the destructor).
class PrivatePostgres {
 public:
  PrivatePostgres() {
    static std::atomic<int> counter{0};
    dir_ = "/tmp/vireskill-pg-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
    if (run("start") != 0) throw std::runtime_error("could not start a private PostgreSQL server in " + dir_);
  }
  ~PrivatePostgres() { run("stop"); }
  PrivatePostgres(const PrivatePostgres&) = delete;
  PrivatePostgres& operator=(const PrivatePostgres&) = delete;
  [[nodiscard]] std::string url() const { return "postgresql:///vireskill_test?host=" + dir_ + "/socket&user=vireskill"; }
  int restart() { return run("restart"); }
  int kill() { return run("kill"); }
  int resume() { return run("resume"); }

 private:
  int run(const std::string& command) {
    const std::string line =
        std::string(VIRESKILL_POSTGRES_SERVER_SCRIPT) + " " + command + " " + dir_ + " >/dev/null";
    return std::system(line.c_str());
  }
  std::string dir_;
};
#endif

}  // namespace vireskill::test
