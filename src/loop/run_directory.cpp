#include "vireskill/loop/run_directory.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>

namespace vireskill::loop {
namespace {

std::string read_holder(int fd) {
  char buffer[512] = {0};
  const ssize_t n = pread(fd, buffer, sizeof buffer - 1, 0);
  std::string text = n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
  while (!text.empty() && (text.back() == '\n' || text.back() == '\0')) text.pop_back();
  return text;
}

}  // namespace

Result<RunDirectoryLock> RunDirectoryLock::acquire(const std::filesystem::path& directory,
                                                   const RunDirectoryLockOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) return make_error(ErrorCode::io_error, "cannot create the directory '" + directory.string() + "': " + ec.message());
  const auto path = directory / ".vireskill.lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0)
    return make_error(ErrorCode::io_error, "cannot open the lock file '" + path.string() + "': " + std::strerror(errno));
  for (;;) {
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) break;
    if (errno != EWOULDBLOCK && errno != EINTR) {
      const int e = errno;
      ::close(fd);
      return make_error(ErrorCode::io_error, "cannot lock '" + path.string() + "': " + std::strerror(e));
    }
    if (!options.wait) {
      const std::string holder = read_holder(fd);
      ::close(fd);
      return make_error(ErrorCode::busy, "the directory '" + directory.string() + "' is in use by another run (" +
                                             (holder.empty() ? std::string("holder unknown") : holder) +
                                             "); wait for it to finish, ask to wait (" + options.wait_hint +
                                             "), or use another directory");
    }
    if (options.control.should_stop()) {
      ::close(fd);
      return make_error(options.control.expired() ? ErrorCode::deadline_exceeded : ErrorCode::cancelled,
                        "stopped waiting for the lock on '" + directory.string() + "'");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const std::string holder = "pid " + std::to_string(::getpid()) + ", " + options.holder_description + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, holder.data(), holder.size(), 0) != static_cast<ssize_t>(holder.size())) {
    // The lock is held; only the holder's description is missing. Not worth failing the run.
  }
  return RunDirectoryLock(fd, path);
}

RunDirectoryLock::RunDirectoryLock(RunDirectoryLock&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) {
  other.fd_ = -1;
}

RunDirectoryLock& RunDirectoryLock::operator=(RunDirectoryLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    other.fd_ = -1;
  }
  return *this;
}

RunDirectoryLock::~RunDirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the flock
}

}  // namespace vireskill::loop
