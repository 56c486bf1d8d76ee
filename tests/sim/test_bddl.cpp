// The BDDL reader (vireskill/sim/bddl.hpp) on LIBERO's own task files and on
// malformed documents: every error names file:line:column.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "vireskill/sim/bddl.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

// A copy of LIBERO's task files of the four suites the paper uses (MIT, see its LICENSE).
const std::filesystem::path kLibero = std::filesystem::path(VIRESKILL_TEST_DATA_DIR) / "libero_bddl";

const char* kSmall = R"((define (problem LIBERO_Kitchen_Tabletop_Manipulation)
  (:domain robosuite)
  (:language Turn on the stove and put the moka pot on it)
  (:regions
    (stove_init_region (:target kitchen_table) (:ranges ((-0.2 0.1 -0.1 0.2))) (:yaw_rotation ((0.0 0.0))))
    (cook_region (:target flat_stove_1)))
  (:fixtures kitchen_table - kitchen_table flat_stove_1 - flat_stove)
  (:objects moka_pot_1 moka_pot_2 - moka_pot)   ; two of a kind
  (:obj_of_interest moka_pot_1 flat_stove_1)
  (:init (On flat_stove_1 kitchen_table_stove_init_region))
  (:goal (And (Turnon flat_stove_1) (On moka_pot_1 flat_stove_1_cook_region)))
))";

std::string error_of(const std::string& text) {
  auto p = parse_bddl(text, "t.bddl");
  REQUIRE_FALSE(p.ok());
  CHECK(p.error().code == ErrorCode::parse_error);
  return p.error().message;
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("bddl: a problem's sections are read", "[bddl]") {
  auto p = parse_bddl(kSmall, "t.bddl");
  REQUIRE(p.ok());
  CHECK(p->problem_class == "libero_kitchen_tabletop_manipulation");
  CHECK(p->domain == "robosuite");
  CHECK(p->language == "Turn on the stove and put the moka pot on it");
  REQUIRE(p->regions.size() == 2);
  CHECK(p->regions[0].key() == "kitchen_table_stove_init_region");
  REQUIRE(p->regions[0].ranges.size() == 1);
  CHECK(p->regions[0].ranges[0][0] == -0.2);
  CHECK(p->regions[1].ranges.empty());  // an object-defined region
  REQUIRE(p->objects.size() == 2);
  CHECK(p->objects[1].name == "moka_pot_2");
  CHECK(p->objects[1].category == "moka_pot");
  CHECK(p->fixtures[1].category == "flat_stove");
  CHECK(p->objects_of_interest == std::vector<std::string>{"moka_pot_1", "flat_stove_1"});
  REQUIRE(p->init.size() == 1);
  CHECK(p->init[0].name == "on");
  REQUIRE(p->goal.kind == BddlCondition::Kind::all);
  REQUIRE(p->goal.children.size() == 2);
  CHECK(p->goal.children[0].predicate.name == "turnon");
  CHECK(p->goal.children[1].predicate.args == std::vector<std::string>{"moka_pot_1", "flat_stove_1_cook_region"});
}

TEST_CASE("bddl: malformed or inconsistent documents name file:line:column", "[bddl]") {
  const std::string s = kSmall;
  using Catch::Matchers::Contains;
  using Catch::Matchers::StartsWith;
  CHECK(error_of("") == "t.bddl:1:1: empty document: expected '(define (problem ...) ...)'");
  CHECK_THAT(error_of("(define (problem x)"), StartsWith("t.bddl:1:1: this '(' is never closed"));
  CHECK_THAT(error_of(s + ")"), Contains("text after the closing parenthesis"));
  CHECK_THAT(error_of(replaced(s, "(Turnon flat_stove_1)", "(Levitate flat_stove_1)")), StartsWith("t.bddl:11:16: unknown predicate 'Levitate'"));
  // A region of a missing target: kept and listed, an error where it is used.
  auto dangling = parse_bddl(
      replaced(s, "(cook_region (:target flat_stove_1)))", "(cook_region (:target flat_stove_1)) (left_region (:target rack_9)))"),
      "t.bddl");
  REQUIRE(dangling.ok());
  CHECK(dangling->dangling_regions == std::vector<std::string>{"rack_9_left_region"});
  CHECK_THAT(error_of(replaced(s, "(:obj_of_interest moka_pot_1", "(:obj_of_interest rack_9_left_region moka_pot_1")),
             Contains("'rack_9_left_region' in (:obj_of_interest ...) is neither"));
  CHECK_THAT(error_of(replaced(replaced(s, "(:target flat_stove_1)", "(:target oven_9)"), "flat_stove_1_cook_region",
                               "oven_9_cook_region")),
             StartsWith("t.bddl:11:37: 'oven_9_cook_region' in (on ...) is a region of 'oven_9' (line 6)"));
  CHECK_THAT(error_of(replaced(s, "moka_pot_1 flat_stove_1_cook_region", "moka_pot_1 flat_stove_1_grill_region")), Contains("'flat_stove_1_grill_region' in (on ...) is neither"));
  CHECK_THAT(error_of(replaced(s, "(-0.2 0.1 -0.1 0.2)", "(-0.2 0.1 -0.1)")), StartsWith("t.bddl:5:58: expected 4 numbers"));
  CHECK_THAT(error_of(replaced(s, "(-0.2 0.1 -0.1 0.2)", "(-0.2 0.1 -0.1 zero)")), Contains("'zero' is not a number"));
  CHECK_THAT(error_of(replaced(s, "moka_pot_1 moka_pot_2 - moka_pot", "moka_pot_1 moka_pot_2")), Contains("has no category"));
  CHECK_THAT(error_of(replaced(s, "(:domain robosuite)", "(:domain robosuite) (:domain robosuite)")), Contains("appears twice"));
  CHECK_THAT(error_of(replaced(s, "(:goal", "(:gaol")), Contains("unknown section ':gaol'"));
  CHECK_THAT(error_of(replaced(s, "(cook_region (:target flat_stove_1))", "(cook_region (:ranges ((0 0 1 1))))")), Contains("region 'cook_region' has no (:target ...)"));
  CHECK_THAT(error_of(std::string(200, '(')), Contains("nested more than"));
  CHECK(read_bddl_file("/nonexistent/x.bddl").error().code == ErrorCode::io_error);
}

TEST_CASE("bddl: every LIBERO task file of the four suites reads", "[bddl]") {
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(kLibero)) {
    if (e.path().extension() != ".bddl") continue;
    INFO(e.path().string());
    auto p = read_bddl_file(e.path());
    if (!p) FAIL(p.error().message);
    CHECK_FALSE(p->language.empty());
    CHECK_FALSE(p->objects.empty());
    CHECK(p->goal.kind == BddlCondition::Kind::all);
    ++files;
  }
  CHECK(files == 40);
}
