#include <catch2/catch.hpp>

#include "vireskill/core/plan_line.hpp"

using namespace vireskill;
using K = PlanLine::Kind;
using R = PlanLine::Relation;

TEST_CASE("Plan lines parse into kind, object, target and relation", "[core][plan_line]") {
  auto g = parse_plan_line("grasp the blue cup");
  CHECK(g.kind == K::grasp);
  CHECK(g.object == "blue cup");
  CHECK(parse_plan_line("composer(\"pick up the bowl\")").object == "bowl");
  auto m = parse_plan_line("move to 5cm on top of the tray");
  CHECK(m.kind == K::move);
  CHECK(m.target == "tray");
  CHECK(m.relation == R::on);
  CHECK(m.offset_cm == 5.0);
  auto in = parse_plan_line("Move into the basket.");
  CHECK(in.kind == K::move);
  CHECK(in.relation == R::in);
  CHECK(in.target == "basket");
  auto near = parse_plan_line("move to the left of the plate");
  CHECK(near.relation == R::near);
  CHECK(near.target == "plate");
  CHECK(parse_plan_line("move to the center of the plate").relation == R::on);
  CHECK(parse_plan_line("open gripper").kind == K::release);
  CHECK(parse_plan_line("release the cup").kind == K::release);
  CHECK(parse_plan_line("close gripper").kind == K::close);
  CHECK(parse_plan_line("back to default pose").kind == K::reset);
  CHECK(parse_plan_line("push the plate to the front").kind == K::push);
  auto lamp = parse_plan_line("turn off the lamp");
  CHECK(lamp.kind == K::press);
  CHECK(lamp.object == "lamp");
  CHECK(parse_plan_line("press the button").object == "button");
  CHECK(parse_plan_line("dance").kind == K::other);
}

TEST_CASE("Object phrases resolve to scene names", "[core][plan_line]") {
  const std::vector<std::string> names{"black bowl", "plate", "bowl", "white mug"};
  CHECK(resolve_object("the black bowl next to the plate", names) == std::optional<std::string>("black bowl"));
  CHECK(resolve_object("plate", names) == std::optional<std::string>("plate"));
  CHECK(resolve_object("the White Mug", names) == std::optional<std::string>("white mug"));
  CHECK_FALSE(resolve_object("the teapot", names));
  CHECK_FALSE(resolve_object("plates", names));
}
