// Perception from RGB-D frames and the perception-grounded reflector, on
// scenes ray-cast from known boxes (tests/unit/reflect/perception_scene.hpp).
#include <catch2/catch.hpp>

#include "perception_scene.hpp"
#include "reflect_test_support.hpp"
#include "vireskill/core/instruction.hpp"
#include "vireskill/reflect/perception.hpp"
#include "vireskill/reflect/perception_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"

using namespace vireskill;
using namespace vireskill::reflect;
using reflect_test::LabelledBox;

namespace {

using reflect_test::box_at;
const Eigen::Vector3d kBlock{0.04, 0.04, 0.04};
const Eigen::Vector3d kPlate{0.16, 0.16, 0.015};
const Eigen::Vector3d kPlateAt{0.0, 0.12, 0.0075};

std::vector<LabelledBox> scene_with_block_at(const Eigen::Vector3d& block_centre) {
  return {{"table", box_at({0, 0, -0.025}, {1.2, 1.2, 0.05}), {120, 100, 80}, false},
          {"plate", box_at(kPlateAt, kPlate), {230, 230, 230}},
          {"red block", box_at(block_centre, kBlock), {220, 30, 30}}};
}

EndEffectorState ee(const Eigen::Vector3d& tcp, double opening) { return reflect_test::gripper_at(tcp, opening); }

const std::vector<std::string> kLines{"move to 10cm on top of the red block",
                                      "grasp the red block at 50% of its height",
                                      "move up by 15cm",
                                      "move the red block onto the plate, 3cm above its top",
                                      "open gripper",
                                      "back to default pose"};

/// One plan step's end: where the block is and what the gripper reads.
struct Beat {
  Eigen::Vector3d block;
  EndEffectorState gripper;
};

/// The good story: the block is grasped, lifted, carried and set on the plate.
std::vector<Beat> good_story() {
  const Eigen::Vector3d start{0.0, -0.12, 0.02};
  const Eigen::Vector3d on_plate{0.0, 0.12, 0.015 + 0.02};
  return {{start, ee({0.0, -0.12, 0.14}, 1.0)},
          {start, ee({0.0, -0.12, 0.02}, 0.4)},
          {{0.0, -0.12, 0.17}, ee({0.0, -0.12, 0.17}, 0.4)},
          {{0.0, 0.12, 0.065}, ee({0.0, 0.12, 0.065}, 0.4)},
          {on_plate, ee({0.0, 0.12, 0.065}, 1.0)},
          {on_plate, ee({0.0, 0.0, 0.3}, 1.0)}};
}

/// A failed rollout of kLines whose steps end as `story` says (3 frames per step).
Rollout rollout_of(const std::vector<Beat>& story, std::uint64_t seed = 7) {
  Rollout r;
  r.seed = seed;
  int frame = 0;
  // The scene before anything moved.
  for (int i = 0; i < 3; ++i) r.frames.push_back(reflect_test::render(scene_with_block_at(story.front().block), 320, 240, -1));
  frame = 3;
  for (std::size_t s = 0; s < story.size(); ++s) {
    StepRecord rec;
    rec.step_index = static_cast<int>(s);
    rec.instruction = kLines[s];
    rec.frame_begin = frame;
    for (int i = 0; i < 3; ++i) r.frames.push_back(reflect_test::render(scene_with_block_at(story[s].block), 320, 240, rec.step_index));
    frame += 3;
    rec.frame_end = frame;
    rec.end_effector = story[s].gripper;
    r.steps.push_back(rec);
  }
  return r;
}

Skill skill() {
  Skill s = reflect_test::skill_of(kLines);
  s.task_description = "put the red block on the plate";
  return s;
}
Task task() { return Task{"t", "put the red block on the plate", "test", "test", {}}; }

Diagnosis diagnose(const Rollout& r, PerceptionReflectorOptions o = {}) {
  auto refl = PerceptionReflector::create(o);
  REQUIRE(refl.ok());
  auto d = (*refl)->diagnose(task(), skill(), r);
  REQUIRE(d.ok());
  return d->diagnosis;
}

}  // namespace

TEST_CASE("perceive: boxes from depth and masks", "[reflect][perception]") {
  const Eigen::Vector3d at{0.05, -0.1, 0.02};
  const Frame f = reflect_test::render(scene_with_block_at(at), 320, 240);
  PerceptionNoise exact;
  exact.mask_erosion_px = 0;
  exact.depth_noise_mm = 0;
  exact.depth_noise_per_m = 0;
  exact.missed_detection = 0;
  exact.box_percentile = 0;
  auto s = perceive(f, exact, 1);
  REQUIRE(s.ok());
  const auto* block = s->find("red block");
  REQUIRE(block);
  CHECK_FALSE(s->find("table"));  // unsegmented background is never an object
  // The visible faces (top, front) are where the block is; the hidden back is not seen.
  CHECK(block->box.max.z() == Approx(0.04).margin(0.004));
  CHECK(block->box.min.z() == Approx(0.0).margin(0.006));
  CHECK(block->box.center().y() == Approx(-0.1).margin(0.005));
  CHECK(block->box.max.x() == Approx(0.07).margin(0.004));
  CHECK(block->mean_rgb.x() > 0.8);

  SECTION("realistic noise moves the box by millimetres, deterministically") {
    auto a = perceive(f, PerceptionNoise{}, 5), b = perceive(f, PerceptionNoise{}, 5);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    const auto* x = a->find("red block");
    REQUIRE(x);
    CHECK((x->box.center() - block->box.center()).norm() < 0.01);
    CHECK(x->box.min == b->find("red block")->box.min);
  }
  SECTION("the robot's own pixels are seen but are no scene object") {
    auto boxes = scene_with_block_at(at);
    boxes.push_back({Frame::kRobotSegmentLabel, reflect_test::box_at({0.05, 0.15, 0.1}, {0.06, 0.06, 0.2}), {220, 220, 225}});
    const Frame with_arm = reflect_test::render(boxes, 320, 240);
    REQUIRE(std::find(with_arm.segment_labels.begin(), with_arm.segment_labels.end(), "robot") != with_arm.segment_labels.end());
    auto seen = perceive(with_arm, exact, 1);
    REQUIRE(seen.ok());
    CHECK(seen->find("red block"));
    CHECK_FALSE(seen->find("robot"));
    CHECK(seen->objects.size() == s->objects.size());
  }
  SECTION("missed detections") {
    PerceptionNoise blind;
    blind.missed_detection = 1.0;
    auto none = perceive(f, blind, 1);
    REQUIRE(none.ok());
    CHECK(none->objects.empty());
  }
  SECTION("a frame without depth or masks is unsupported") {
    Frame rgb_only = f;
    rgb_only.depth_mm.clear();
    CHECK(perceive(rgb_only, {}, 1).error().code == ErrorCode::unsupported);
    PerceptionNoise bad;
    bad.missed_detection = 2;
    CHECK(perceive(f, bad, 1).error().code == ErrorCode::invalid_argument);
  }
}

TEST_CASE("PerceptionReflector: the first unmet chunk effect, from what the camera sees", "[reflect][perception]") {
  SECTION("a grasp that closes on nothing") {
    auto story = good_story();
    for (std::size_t s = 1; s < story.size(); ++s) story[s].block = story[0].block;
    story[1].gripper.gripper_opening = 0.0;
    const Diagnosis d = diagnose(rollout_of(story));
    CHECK(d.kind == DiagnosisKind::execution_failure);
    CHECK(d.cause == FailureCause::grasp_missed);
    CHECK(d.step_index == 1);
    CHECK(d.chunk_index == 0);
    CHECK_FALSE(d.evidence_frames.empty());
  }
  SECTION("the block slips out during the lift") {
    auto story = good_story();
    for (std::size_t s = 2; s < story.size(); ++s) story[s].block = story[0].block;
    story[2].gripper.gripper_opening = 0.0;
    const Diagnosis d = diagnose(rollout_of(story));
    CHECK(d.cause == FailureCause::slipped);
    CHECK(d.step_index == 2);
    // REFLECT's per-step summaries do not follow the hold: the first failed subgoal is the placement.
    PerceptionReflectorOptions steps;
    steps.mode = PerceptionMode::step_summaries;
    const Diagnosis r = diagnose(rollout_of(story), steps);
    CHECK(r.cause == FailureCause::placed_off_target);
    CHECK(r.step_index == 4);
    CHECK(r.explanation.find("First failed subgoal") != std::string::npos);
  }
  SECTION("released beside the plate") {
    auto story = good_story();
    story[4].block = story[5].block = {0.0, 0.3, 0.02};
    const Diagnosis d = diagnose(rollout_of(story));
    CHECK(d.cause == FailureCause::placed_off_target);
    CHECK(d.step_index == 4);
    CHECK(d.explanation.find("plate") != std::string::npos);
  }
  SECTION("every chunk did its part: a plan-level logic check") {
    const Diagnosis d = diagnose(rollout_of(good_story()));
    CHECK(d.kind == DiagnosisKind::logic_error);
    CHECK(d.cause == FailureCause::goal_unmet);
    CHECK(d.step_index == -1);
  }
}

TEST_CASE("PerceptionReflector never reads privileged state", "[reflect][perception]") {
  auto story = good_story();
  story[4].block = story[5].block = {0.0, 0.3, 0.02};
  Rollout plain = rollout_of(story);
  Rollout with_state = plain;
  // A privileged state that says the opposite: everything held, goals met.
  for (auto& s : with_state.steps) {
    SceneState lie;
    lie.held = "red block";
    lie.predicates["On(red block, plate)"] = true;
    lie.objects.push_back({"red block", {}, box_at(kPlateAt, kBlock)});
    s.end_state = lie;
    s.end_effector->holding = "plate";
  }
  CHECK(diagnose(plain) == diagnose(with_state));
  // The oracle does read it (and so disagrees here).
  auto oracle = StateReflector::create();
  REQUIRE(oracle.ok());
  auto o = (*oracle)->diagnose(task(), skill(), with_state);
  REQUIRE(o.ok());
  CHECK_FALSE(o->diagnosis == diagnose(plain));
}

TEST_CASE("PerceptionReflector: errors, the last frame (Reflexion) and bad input", "[reflect][perception]") {
  SECTION("a rollout that ended on an error is that error, as for every reflector") {
    Rollout r = rollout_of(good_story());
    r.steps[3].error = make_error(ErrorCode::no_path, "blocked");
    r.steps.resize(4);
    const Diagnosis d = diagnose(r);
    CHECK(d.cause == FailureCause::unreachable);
    CHECK(d.step_index == 3);
    CHECK(d.error_code == ErrorCode::no_path);
  }
  SECTION("last_frame: what is wrong, not where; reflections remembered per task") {
    auto story = good_story();
    story[4].block = story[5].block = {0.0, 0.3, 0.02};
    PerceptionReflectorOptions o;
    o.mode = PerceptionMode::last_frame;
    o.memory_size = 2;
    auto refl = PerceptionReflector::create(o);
    REQUIRE(refl.ok());
    for (int i = 0; i < 3; ++i) {
      auto d = (*refl)->diagnose(task(), skill(), rollout_of(story));
      REQUIRE(d.ok());
      CHECK(d->diagnosis.step_index == -1);
      CHECK(d->diagnosis.chunk_index == -1);
      CHECK(d->diagnosis.cause == FailureCause::placed_off_target);
      CHECK(d->diagnosis.explanation.find("not on the plate") != std::string::npos);
    }
    CHECK((*refl)->memory("t").size() == 2);
    CHECK((*refl)->name() == "perception_last_frame");
  }
  SECTION("frames without perception are unsupported, bad options invalid") {
    Rollout r = rollout_of(good_story());
    for (auto& f : r.frames) f.segments.clear();
    auto refl = PerceptionReflector::create();
    REQUIRE(refl.ok());
    CHECK((*refl)->diagnose(task(), skill(), r).error().code == ErrorCode::unsupported);
    PerceptionReflectorOptions bad;
    bad.frames = 0;
    CHECK(PerceptionReflector::create(bad).error().code == ErrorCode::invalid_argument);
  }
}

TEST_CASE("parse_instruction: the goals an instruction states", "[reflect][instruction]") {
  const std::vector<std::string> names{"alphabet soup", "cream cheese box", "basket", "top drawer", "black bowl"};
  auto g = parse_instruction("put both the alphabet soup and the cream cheese box in the basket", names);
  REQUIRE(g.ok());
  REQUIRE(g->size() == 2);
  CHECK((*g)[1].object == "cream cheese box");
  CHECK((*g)[1].inside);
  auto h = parse_instruction("open the top drawer and put the black bowl inside", names);
  REQUIRE(h.ok());
  REQUIRE(h->size() == 2);
  CHECK((*h)[0].kind == InstructionGoal::Kind::open);
  CHECK((*h)[1].target == "top drawer");
  CHECK(parse_instruction("juggle the basket", names).error().code == ErrorCode::unsupported_instruction);
  CHECK(object_kind("black bowl 1") == "bowl");
}
