#include "vireskill/version.hpp"

namespace vireskill {
const char* version_string() noexcept { return VIRESKILL_VERSION_STRING; }
int version_number() noexcept { return VIRESKILL_VERSION_NUMBER; }
}  // namespace vireskill
