// Reliability of SqliteSkillStore across processes: SIGKILL at random
// moments never loses an acknowledged put; two writer processes lose nothing
// and never see SQLITE_BUSY.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <random>
#include <thread>

#include "memory_test_support.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"

using namespace vireskill;
using vireskill::test::make_skill;
using vireskill::test::TempDir;

namespace {

// The n-th put of a crash round: two versions per task (iterations 1 and 2).
struct CrashPut {
  std::string task;
  int iteration;
  std::string line;
};
CrashPut crash_put(int round, int n) {
  return {"crash/r" + std::to_string(round) + "/t" + std::to_string(n / 2), n % 2 + 1,
          "grasp object " + std::to_string(n) + " of round " + std::to_string(round)};
}

bool write_all(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t w = ::write(fd, p, size);
    if (w <= 0) return false;
    p += w;
    size -= static_cast<std::size_t>(w);
  }
  return true;
}

// Child: put skills forever, acknowledging each committed put with its index
// (a negative number reports a failure). Never returns.
[[noreturn]] void crash_child(const std::string& path, int round, int ack_fd) {
  auto store = SqliteSkillStore::open({.path = path});
  if (!store) {
    const int failed = -1;
    write_all(ack_fd, &failed, sizeof failed);
    ::_exit(2);
  }
  for (int n = 0;; ++n) {
    const CrashPut p = crash_put(round, n);
    if (!(*store)->put(make_skill(p.task, {p.line, "open gripper"}), p.iteration).ok()) {
      const int failed = -2;
      write_all(ack_fd, &failed, sizeof failed);
      ::_exit(3);
    }
    if (!write_all(ack_fd, &n, sizeof n)) ::_exit(4);
  }
}

}  // namespace

TEST_CASE("sqlite store: acknowledged puts survive SIGKILL at random moments", "[memory][sqlite][crash]") {
  TempDir dir;
  const auto path = dir.file("crash.db");
  std::mt19937 rng(20261214);
  constexpr int kRounds = 200;
  std::map<int, std::vector<int>> acked_by_round;
  int total_acked = 0;
  for (int round = 0; round < kRounds; ++round) {
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      ::close(fds[0]);
      crash_child(path, round, fds[1]);
    }
    ::close(fds[1]);
    // Wait for 0..6 acknowledgements, then kill after a random extra delay so
    // the kill lands anywhere: during open, mid-transaction, between commits.
    const int wait_acks = std::uniform_int_distribution<int>(0, 6)(rng);
    std::vector<int>& acked = acked_by_round[round];
    int value = 0;
    while (static_cast<int>(acked.size()) < wait_acks && ::read(fds[0], &value, sizeof value) == sizeof value) {
      REQUIRE(value >= 0);
      acked.push_back(value);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 3000)(rng)));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    // Acknowledgements already in the pipe count too: the child sent them after commit.
    while (::read(fds[0], &value, sizeof value) == sizeof value) {
      REQUIRE(value >= 0);
      acked.push_back(value);
    }
    ::close(fds[0]);
    CHECK((WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL));

    // quick_check on open is skipped: the full integrity_check below covers it.
    auto store = SqliteSkillStore::open({.path = path, .verify_on_open = false});
    INFO("round " << round << ": " << (store ? "" : store.error().describe()));
    REQUIRE(store.ok());
    auto integrity = (*store)->check_integrity();
    INFO((integrity ? "" : integrity.error().describe()));
    REQUIRE(integrity.ok());
    for (int n : acked) {
      const CrashPut p = crash_put(round, n);
      auto got = (*store)->get(p.task, p.iteration);
      REQUIRE(got.ok());
      REQUIRE(got->has_value());
      CHECK((*got)->plan.steps.front().instruction == p.line);
    }
    total_acked += static_cast<int>(acked.size());
  }
  // Finally, every acknowledged put of every round is still there.
  auto store = SqliteSkillStore::open({.path = path});
  REQUIRE(store.ok());
  int present = 0;
  for (const auto& [round, acked] : acked_by_round)
    for (int n : acked) {
      const CrashPut p = crash_put(round, n);
      auto got = (*store)->get(p.task, p.iteration);
      if (got.ok() && got->has_value() && (*got)->plan.steps.front().instruction == p.line) ++present;
    }
  CHECK(present == total_acked);
  CHECK(total_acked > kRounds);  // the test exercised real commits, not only kills during open
}

TEST_CASE("sqlite store: two processes writing and reading concurrently lose nothing", "[memory][sqlite][multiprocess]") {
  TempDir dir;
  const auto path = dir.file("shared.db");
  {
    auto store = SqliteSkillStore::open({.path = path});
    REQUIRE(store.ok());
    REQUIRE((*store)->put(make_skill("shared", {"open gripper"}), 1).ok());
  }  // never carry an open connection across fork()
  constexpr int kPuts = 120;
  pid_t children[2];
  for (int c = 0; c < 2; ++c) {
    children[c] = ::fork();
    REQUIRE(children[c] >= 0);
    if (children[c] == 0) {
      auto store = SqliteSkillStore::open({.path = path, .busy_timeout_ms = 20000});
      if (!store) {
        std::fprintf(stderr, "child %d: %s\n", c, store.error().describe().c_str());
        ::_exit(2);
      }
      for (int i = 0; i < kPuts; ++i) {
        const std::string task = "proc" + std::to_string(c) + "/t" + std::to_string(i);
        auto put = (*store)->put(make_skill(task, {"grasp item " + std::to_string(i)}), 1);
        auto trial = (*store)->record_trial("shared", 1, c == 0);
        const std::string other = "proc" + std::to_string(1 - c) + "/t" + std::to_string(i / 2);
        auto read = (*store)->get(other);
        auto snap = (i % 20 == 0) ? (*store)->snapshot() : Result<std::vector<Skill>>(std::vector<Skill>{});
        if (!put || !trial || !read || !snap) {
          const Error& e = !put ? put.error() : !trial ? trial.error() : !read ? read.error() : snap.error();
          std::fprintf(stderr, "child %d op %d: %s\n", c, i, e.describe().c_str());
          ::_exit(3);
        }
      }
      ::_exit(0);
    }
  }
  for (pid_t pid : children) CHECK(vireskill::test::exited_cleanly(pid));
  auto store = SqliteSkillStore::open({.path = path});
  REQUIRE(store.ok());
  REQUIRE((*store)->check_integrity().ok());
  CHECK((*store)->tasks()->size() == 2 * kPuts + 1);
  auto hist = (*store)->history("shared");
  REQUIRE(hist->size() == 1);
  CHECK((*hist)[0].trials == 2 * kPuts);   // no lost read-modify-write
  CHECK((*hist)[0].successes == kPuts);
  for (int c = 0; c < 2; ++c)
    for (int i = 0; i < kPuts; ++i) {
      auto got = (*store)->get("proc" + std::to_string(c) + "/t" + std::to_string(i));
      REQUIRE(got.ok());
      REQUIRE(got->has_value());
      CHECK((*got)->plan.steps[0].instruction == "grasp item " + std::to_string(i));
    }
}
