#pragma once
// The database files this process has open (SqliteSkillStore registers its
// file for as long as it is open), for check_write_destination().
#include <cstdint>
#include <string>

namespace vireskill::memory_detail {

/// Registers `path` as an open database file; returns a ticket for
/// forget_open_database(). A path that cannot be stat'ed (":memory:") is not
/// registered (ticket 0).
std::uint64_t remember_open_database(const std::string& path);
void forget_open_database(std::uint64_t ticket) noexcept;

}  // namespace vireskill::memory_detail
