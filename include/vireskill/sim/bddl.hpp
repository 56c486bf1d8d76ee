#pragma once
// A reader for LIBERO's BDDL problem files (the dialect of the LIBERO
// benchmark's task files: `(define (problem ...) (:domain robosuite)
// (:language ...) (:regions ...) (:fixtures ...) (:objects ...)
// (:obj_of_interest ...) (:init ...) (:goal ...))`), first part of issue #20.
// It reads and checks the document; building a scene from it (LIBERO's
// arenas, assets and samplers) is not built yet (docs/sim.md).
//
// Text is case-insensitive as LIBERO's reader treats it (names and predicates
// are lower-cased; the language instruction keeps its words); `;` starts a
// comment. Every error is a parse_error "<source>:<line>:<column>: <what>":
// malformed syntax, a missing or repeated section, a region without a
// target, an unknown predicate, a predicate or object of interest that names
// nothing in the problem or a region whose target is neither a fixture nor an
// object.

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vireskill/core/error.hpp"
#include "vireskill/sim/export.hpp"

namespace vireskill::sim {

/// Where something is in the file (1-based).
struct BddlLocation {
  int line = 0;
  int column = 0;
};

/// A ground predicate: `(On moka_pot_1 flat_stove_1_cook_region)`.
struct BddlPredicate {
  std::string name;               ///< lower case: on, in, open, close, turnon, turnoff, up, true, false, printjointstate
  std::vector<std::string> args;  ///< object, fixture or region names (lower case)
  BddlLocation at;
};

/// A goal: a predicate, or And / Or / Not of goals.
struct BddlCondition {
  enum class Kind { predicate, all, any, negation } kind = Kind::all;
  BddlPredicate predicate;                ///< kind == predicate
  std::vector<BddlCondition> children;    ///< all / any: any number; negation: one
  BddlLocation at;
};

/// A named region: its target (a fixture or an object), the rectangles it
/// spans on the target (x_min, y_min, x_max, y_max in the target's frame; none
/// for regions an object defines, such as a basket's contain_region), and
/// the yaw range objects placed in it are sampled from.
struct BddlRegion {
  std::string name;
  std::string target;
  std::vector<std::array<double, 4>> ranges;
  std::pair<double, double> yaw_rotation{0.0, 0.0};
  std::optional<std::array<double, 4>> rgba;
  BddlLocation at;
  /// How predicates name it: "<target>_<name>" (LIBERO's convention).
  [[nodiscard]] std::string key() const { return target + "_" + name; }
};

/// A named thing and its category: `moka_pot_1 - moka_pot`.
struct BddlThing {
  std::string name;
  std::string category;
  BddlLocation at;
};

struct BddlProblem {
  std::string source;          ///< the file (or the name given to parse_bddl)
  std::string problem_class;   ///< e.g. "libero_kitchen_tabletop_manipulation"
  std::string domain;          ///< "robosuite"
  std::string language;        ///< the instruction, words separated by single spaces
  std::vector<BddlRegion> regions;
  std::vector<BddlThing> fixtures;
  std::vector<BddlThing> objects;
  std::vector<std::string> objects_of_interest;  ///< things or region keys
  std::vector<BddlPredicate> init;
  BddlCondition goal;
  std::map<std::string, std::string> scene_properties;  ///< :scene_properties (floor, wall styles), if any
  /// Keys of regions whose target the problem does not declare. LIBERO's own
  /// files have some (its reader ignores them); using one is an error.
  std::vector<std::string> dangling_regions;

  [[nodiscard]] const BddlRegion* region(std::string_view key) const {
    for (const auto& r : regions)
      if (r.key() == key) return &r;
    return nullptr;
  }
  /// A fixture or an object.
  [[nodiscard]] const BddlThing* thing(std::string_view name) const {
    for (const auto* list : {&fixtures, &objects})
      for (const auto& t : *list)
        if (t.name == name) return &t;
    return nullptr;
  }
};

/// The predicate names the dialect knows (LIBERO's VALIDATE_PREDICATE_FN_DICT).
[[nodiscard]] VIRESKILL_SIM_EXPORT const std::vector<std::string>& bddl_predicates();

/// Reads a document. parse_error "<source_name>:<line>:<column>: ..." for
/// anything malformed or inconsistent (see the file comment).
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<BddlProblem> parse_bddl(std::string_view text, const std::string& source_name);

/// Reads a file: io_error when it cannot be read, else parse_bddl's errors.
[[nodiscard]] VIRESKILL_SIM_EXPORT Result<BddlProblem> read_bddl_file(const std::filesystem::path& path);

}  // namespace vireskill::sim
