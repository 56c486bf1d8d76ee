#include <catch2/catch.hpp>

#include "vireskill/core/instruction.hpp"
#include "vireskill/core/observation.hpp"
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
  auto handle = parse_plan_line("move to 10cm from the handle of the top drawer");
  CHECK(handle.kind == K::move);
  CHECK(handle.relation == R::near);
  CHECK(handle.target == "handle of the top drawer");
  CHECK(handle.offset_cm == 10.0);
  auto back = parse_plan_line("move back by 8cm");
  CHECK(back.kind == K::move);
  CHECK(back.offset_cm == 8.0);
  CHECK(parse_plan_line("release the handle of the top drawer").kind == K::release);
  CHECK(parse_plan_line("open gripper").kind == K::release);
  CHECK(parse_plan_line("release the cup").kind == K::release);
  CHECK(parse_plan_line("close gripper").kind == K::close);
  CHECK(parse_plan_line("back to default pose").kind == K::reset);
  CHECK(parse_plan_line("push the plate to the front").kind == K::push);
  auto lamp = parse_plan_line("turn off the lamp");
  CHECK(lamp.kind == K::press);
  CHECK(lamp.object == "lamp");
  CHECK(parse_plan_line("press the button").object == "button");
  auto knob = parse_plan_line("turn the stove knob counterclockwise by 90 degrees");
  CHECK(knob.kind == K::other);  // no press: the pads are not meant to go down into it
  CHECK(knob.object == "stove knob");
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

namespace {
SceneState::Object box_at(const std::string& name, double x, double y, double z, double half = 0.03) {
  SceneState::Object o;
  o.name = name;
  o.pose.position = {x, y, z};
  o.aabb = {Eigen::Vector3d(x - half, y - half, z - half), Eigen::Vector3d(x + half, y + half, z + half)};
  return o;
}
}  // namespace

TEST_CASE("References LIBERO's instructions use resolve from positions", "[core][plan_line]") {
  // Two bowls: one between the plate and the ramekin, on the cookies box, near the table centre and on the left;
  // the other far off to the right, low, beside a drawer.
  SceneState s;
  s.objects = {box_at("akita black bowl 1", 0.0, -0.05, 0.08), box_at("akita black bowl 2", 0.2, 0.3, 0.03),
               box_at("plate", 0.0, -0.2, 0.01), box_at("ramekin", 0.0, 0.1, 0.02),
               box_at("cookies box", 0.0, -0.05, 0.03, 0.04), box_at("top drawer", 0.2, 0.35, 0.05, 0.06)};
  CHECK(resolve_object("akita black bowl between the plate and the ramekin", s) == std::optional<std::string>("akita black bowl 1"));
  CHECK(resolve_object("akita black bowl on top of the cookies box", s) == std::optional<std::string>("akita black bowl 1"));
  CHECK(resolve_object("akita black bowl in the top drawer", s) == std::optional<std::string>("akita black bowl 2"));
  CHECK(resolve_object("akita black bowl at the table centre", s) == std::optional<std::string>("akita black bowl 1"));
  CHECK(resolve_object("akita black bowl on the left side", s) == std::optional<std::string>("akita black bowl 1"));
  CHECK(resolve_object("akita black bowl on the right side", s) == std::optional<std::string>("akita black bowl 2"));
}

TEST_CASE("The instruction grammar reads LIBERO's phrasings", "[core][instruction]") {
  using G = InstructionGoal;
  auto parse = [](const std::string& text, const std::vector<std::string>& names) {
    auto r = parse_instruction(text, names);
    INFO(text << ": " << (r ? std::string() : r.error().describe()));
    REQUIRE(r.ok());
    return *r;
  };
  auto soup = parse("Pick the alphabet soup and place it in the basket", {"alphabet soup", "basket"});
  REQUIRE(soup.size() == 1);
  CHECK(soup[0] == G{G::Kind::place, "alphabet soup", "basket", true, false, ""});

  auto mug = parse("put the yellow and white mug in the microwave and close it", {"yellow and white mug", "microwave", "microwave door"});
  REQUIRE(mug.size() == 2);
  CHECK(mug[0] == G{G::Kind::place, "yellow and white mug", "microwave", true, false, ""});
  CHECK(mug[1].kind == G::Kind::close);
  CHECK(mug[1].object == "microwave");

  auto pots = parse("put both moka pots on the stove", {"moka pot 1", "moka pot 2", "flat stove", "stove knob"});
  REQUIRE(pots.size() == 2);
  CHECK(pots[0].object == "moka pot 1");
  CHECK(pots[1].object == "moka pot 2");
  CHECK(pots[1].target == "flat stove");

  auto stove = parse("turn on the stove and put the moka pot on it", {"moka pot", "flat stove", "stove knob"});
  REQUIRE(stove.size() == 2);
  CHECK(stove[0].kind == G::Kind::press);
  CHECK(stove[1] == G{G::Kind::place, "moka pot", "flat stove", false, false, ""});

  const std::vector<std::string> cabinet{"akita black bowl", "wooden cabinet", "top drawer", "middle drawer", "bottom drawer"};
  auto drawer = parse("Open the top layer of the drawer and put the bowl inside", cabinet);
  REQUIRE(drawer.size() == 2);
  CHECK(drawer[0] == G{G::Kind::open, "top drawer", "", false, false, ""});
  CHECK(drawer[1] == G{G::Kind::place, "akita black bowl", "top drawer", true, false, ""});
  auto on_top = parse("Put the bowl on the top of the drawer", cabinet);
  CHECK(on_top.at(0).target == "wooden cabinet");

  auto plates = parse("put the white mug on the left plate and put the yellow and white mug on the right plate",
                      {"white mug", "yellow and white mug", "plate 1", "plate 2"});
  REQUIRE(plates.size() == 2);
  CHECK(plates[0].target == "plate on the left side");
  CHECK(plates[1] == G{G::Kind::place, "yellow and white mug", "plate on the right side", false, false, ""});

  auto beside = parse("put the chocolate pudding to the right of the plate", {"chocolate pudding", "plate"});
  CHECK(beside.at(0) == G{G::Kind::place, "chocolate pudding", "plate", false, true, "right"});

  auto caddy = parse("pick up the book and place it in the back compartment of the caddy", {"black book", "desk caddy"});
  REQUIRE(caddy.size() == 1);
  CHECK(caddy[0] == G{G::Kind::place, "black book", "desk caddy", true, false, ""});

  auto between = parse("Pick the akita black bowl between the plate and the ramekin and place it on the plate",
                       {"akita black bowl 1", "akita black bowl 2", "plate", "ramekin"});
  REQUIRE(between.size() == 1);
  CHECK(between[0].object == "akita black bowl between the plate and the ramekin");
  CHECK(between[0].target == "plate");
  auto centre = parse("Pick the akita black bowl from table center and place it on the plate",
                      {"akita black bowl 1", "akita black bowl 2", "plate"});
  CHECK(centre.at(0).object == "akita black bowl at the table centre");
  // The built-in phrasing keeps its meaning: the relation picks the bowl, "on the plate" is the target.
  auto builtin = parse("put the black bowl to the left of the plate on the plate", {"black bowl 1", "black bowl 2", "plate"});
  CHECK(builtin.at(0) == G{G::Kind::place, "black bowl to the left of the plate", "plate", false, false, ""});
}
