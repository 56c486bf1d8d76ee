// Fuzz target for LIBERO BDDL problem files (vireskill/sim/bddl.hpp) and their
// import (vireskill/sim/libero.hpp): any text is a checked problem or a
// parse_error "<source>:<line>:<column>: ..."; a problem imports or fails with
// a typed error — never a crash, a hang or an exception. Its seeds are LIBERO task files (MIT,
// tests/data/libero_bddl/LICENSE).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vireskill/sim/bddl.hpp"
#include "vireskill/sim/libero.hpp"

using namespace vireskill;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto p = sim::parse_bddl(text, "fuzz.bddl");
  if (!p) {
    if (p.error().code != ErrorCode::parse_error || p.error().message.rfind("fuzz.bddl:", 0) != 0) __builtin_trap();
    return 0;
  }
  // A problem that reads has an instruction and a class, and every region of
  // a target it does not declare is listed as dangling.
  if (p->language.empty() || p->problem_class.empty()) __builtin_trap();
  for (const auto& r : p->regions)
    if (!p->thing(r.target) &&
        std::find(p->dangling_regions.begin(), p->dangling_regions.end(), r.key()) == p->dangling_regions.end())
      __builtin_trap();
  // The importer on what reads: a task, or a typed error (an unknown category,
  // problem class or site; a predicate it cannot check; a missing asset).
  auto def = sim::import_bddl(*p, "fuzz", "task");
  if (!def && def.error().code != ErrorCode::parse_error && def.error().code != ErrorCode::not_found &&
      def.error().code != ErrorCode::invalid_argument)
    __builtin_trap();
  return 0;
}
