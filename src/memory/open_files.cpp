// The write guard: no file a SkillMemory of this process has open (nor its
// -wal, -shm or -journal file) is ever the destination of a write, however
// its path is spelled (symlinks, hard links, relative paths): files are
// compared by device and inode, not by name.
#include <sys/stat.h>

#include <map>
#include <mutex>
#include <filesystem>
#include <system_error>

#include "memory/open_files.hpp"
#include "vireskill/core/error.hpp"
#include "vireskill/memory/skill_memory.hpp"

namespace vireskill {
namespace memory_detail {
namespace {

struct FileId {
  dev_t device = 0;
  ino_t inode = 0;
  friend bool operator==(const FileId&, const FileId&) = default;
};

struct OpenDatabase {
  std::string path;  ///< as the store was opened (for messages)
  std::string absolute;  ///< where its sidecar files are
  FileId id;  ///< the database file when it was opened
};

struct Registry {
  std::mutex mutex;
  std::uint64_t next = 1;
  std::map<std::uint64_t, OpenDatabase> open;
};

Registry& registry() {
  static Registry r;  // never destroyed before a static store's destructor: a function-local static
  return r;
}

bool identify(const std::string& path, FileId& id) {
  struct stat st{};
  if (::stat(path.c_str(), &st) != 0) return false;  // follows symlinks: a link to the file is the file
  id = {st.st_dev, st.st_ino};
  return true;
}

}  // namespace

std::uint64_t remember_open_database(const std::string& path) {
  FileId id;
  if (path.empty() || path == ":memory:" || !identify(path, id)) return 0;
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  std::error_code ec;
  auto absolute = std::filesystem::absolute(path, ec);
  const std::uint64_t ticket = r.next++;
  r.open.emplace(ticket, OpenDatabase{path, ec ? path : absolute.string(), id});
  return ticket;
}

void forget_open_database(std::uint64_t ticket) noexcept {
  if (ticket == 0) return;
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  r.open.erase(ticket);
}

}  // namespace memory_detail

Result<void> check_write_destination(const std::filesystem::path& destination) {
  memory_detail::FileId target;
  // A file that does not exist yet is no open database (nor any file SQLite keeps beside one).
  if (destination.empty() || !memory_detail::identify(destination.string(), target)) return ok();
  auto& r = memory_detail::registry();
  std::lock_guard lock(r.mutex);
  for (const auto& [ticket, db] : r.open) {
    // The database and the files SQLite keeps beside it, as they are now.
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
      memory_detail::FileId id;
      const bool same = *suffix ? memory_detail::identify(db.absolute + suffix, id) && id == target
                                : db.id == target || (memory_detail::identify(db.absolute, id) && id == target);
      if (same)
        return make_error(ErrorCode::invalid_argument,
                          "refusing to write '" + printable(destination.string(), 400) + "': it is " +
                              (*suffix ? std::string("the ") + (suffix + 1) + " file of " : std::string()) +
                              "the skill database '" + printable(db.path, 400) +
                              "' this command has open; choose another file");
    }
  }
  return ok();
}

}  // namespace vireskill
