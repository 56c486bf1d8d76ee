#include <catch2/catch.hpp>

#include "vireskill/reflect/chunking.hpp"

using namespace vireskill;
using namespace vireskill::reflect;

namespace {
Plan plan_of(std::vector<std::string> lines) {
  Plan p;
  for (auto& l : lines) p.steps.push_back({l});
  return p;
}
std::vector<StepRecord> records(const std::vector<std::pair<int, int>>& frame_ranges) {
  std::vector<StepRecord> out;
  for (std::size_t i = 0; i < frame_ranges.size(); ++i) {
    StepRecord r;
    r.step_index = static_cast<int>(i);
    r.frame_begin = frame_ranges[i].first;
    r.frame_end = frame_ranges[i].second;
    out.push_back(r);
  }
  return out;
}
}  // namespace

TEST_CASE("A plan without a release step is one chunk", "[reflect][chunking]") {
  auto p = plan_of({"grasp the drawer handle", "move away from the drawer"});
  auto c = split_into_chunks(p, records({{0, 4}, {4, 9}}));
  REQUIRE(c.size() == 1);
  CHECK(c[0].first_step == 0);
  CHECK(c[0].last_step == 1);
  CHECK(c[0].frame_begin == 0);
  CHECK(c[0].frame_end == 9);
  CHECK(c[0].executed);
}

TEST_CASE("Chunks end at each open gripper", "[reflect][chunking]") {
  auto p = plan_of({"grasp the red cup", "back to default pose", "move to 5cm on top of the tray", "open gripper",
                    "grasp the blue cup", "move to 5cm on top of the tray", "Open Gripper"});
  auto c = split_into_chunks(p, records({{0, 3}, {3, 5}, {5, 8}, {8, 9}, {9, 12}, {12, 15}, {15, 16}}));
  REQUIRE(c.size() == 2);
  CHECK(c[0].first_step == 0);
  CHECK(c[0].last_step == 3);
  CHECK(c[0].frame_begin == 0);
  CHECK(c[0].frame_end == 9);
  CHECK(c[1].first_step == 4);
  CHECK(c[1].last_step == 6);
  CHECK(c[1].frame_begin == 9);
  CHECK(c[1].frame_end == 16);
  CHECK(chunk_of_step(c, 3) == 0);
  CHECK(chunk_of_step(c, 4) == 1);
  CHECK(chunk_of_step(c, 7) == -1);
}

TEST_CASE("Trailing steps after the last release form their own chunk", "[reflect][chunking]") {
  auto p = plan_of({"grasp the lid", "open gripper", "back to default pose"});
  auto c = split_into_chunks(p, records({{0, 2}, {2, 3}, {3, 6}}));
  REQUIRE(c.size() == 2);
  CHECK(c[1].first_step == 2);
  CHECK(c[1].last_step == 2);
}

TEST_CASE("A rollout that stopped early leaves later chunks unexecuted", "[reflect][chunking]") {
  auto p = plan_of({"grasp the cup", "open gripper", "grasp the bowl", "open gripper"});
  auto c = split_into_chunks(p, records({{0, 5}}));
  REQUIRE(c.size() == 2);
  CHECK(c[0].executed);
  CHECK(c[0].frame_end == 5);
  CHECK_FALSE(c[1].executed);
  CHECK(c[1].frame_begin == 5);
  CHECK(c[1].frame_end == 5);
}

TEST_CASE("The record's gripper action overrides the text", "[reflect][chunking]") {
  auto p = plan_of({"grasp the cup", "let go of the cup", "grasp the bowl"});
  auto r = records({{0, 2}, {2, 3}, {3, 5}});
  r[1].gripper_action = GripperAction::open;
  auto c = split_into_chunks(p, r);
  REQUIRE(c.size() == 2);
  CHECK(c[0].last_step == 1);
  CHECK(split_into_chunks(Plan{}, {}).empty());
}

TEST_CASE("Uniform frame sampling", "[reflect][chunking]") {
  CHECK(sample_frames(0, 5, 30) == std::vector<int>{0, 1, 2, 3, 4});
  CHECK(sample_frames(3, 3, 30).empty());
  CHECK(sample_frames(0, 10, 0).empty());
  CHECK(sample_frames(0, 11, 3) == std::vector<int>{0, 5, 10});
  CHECK(sample_frames(10, 20, 1) == std::vector<int>{14});
  auto s = sample_frames(0, 300, 30);
  REQUIRE(s.size() == 30);
  CHECK(s.front() == 0);
  CHECK(s.back() == 299);
  CHECK(std::is_sorted(s.begin(), s.end()));
  CHECK(std::adjacent_find(s.begin(), s.end()) == s.end());
}
