// VideoReflector over ScriptedModel and synthetic rollouts: chunking and
// frame sampling, what each prompt carries, JSON answers, retries, caching.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <thread>

#include "reflect_test_support.hpp"
#include "vireskill/reflect/prompting.hpp"
#include "vireskill/reflect/video_reflector.hpp"

using namespace vireskill;
using namespace vireskill::reflect;
using namespace reflect_test;
using vireskill::testing::ScriptedModel;

namespace {

const std::vector<std::string> kTwoPlacements = {
    "grasp the red block", "move to 5cm on top of the plate",     "open gripper", "grasp the blue block",
    "move to 5cm on top of the red block", "open gripper", "back to default pose"};

struct Models {
  std::shared_ptr<ScriptedModel> llm = std::make_shared<ScriptedModel>();
  std::shared_ptr<ScriptedModel> vlm = std::make_shared<ScriptedModel>();
  Models() {
    // One distinct sentence per chunk, chosen by the chunk's first line.
    auto summarise = [](std::string needle) {
      return [needle](const ChatRequest& r) { return r.phase == "summarise" && ScriptedModel::contains(r, needle); };
    };
    llm->when(summarise("[0] grasp the red block"), {"Puts the red block on the plate."})
        .when(summarise("[0] grasp the blue block"), {"  Stacks the blue block\n on the red block. "})
        .when(summarise("[0] back to default pose"), {"Returns home."})
        .when(summarise("[0] grasp the cup"), {"Moves the cup over the plate."});
  }
};

std::unique_ptr<VideoReflector> make(const Models& m, VideoReflectorOptions o = {}) {
  auto r = VideoReflector::create(m.llm, m.vlm, o);
  REQUIRE(r.ok());
  return std::move(r).value();
}

const char* kChunk1Fails = R"({"first_failing_chunk": 1, "reason": "the blue block fell off"})";
const char* kChunkAnswer =
    R"({"explanation": "The blue block was released 3 cm beside the red block.", "cause": "placed_off_target", "failing_step": 1})";

}  // namespace

TEST_CASE("VideoReflector: chunks at each open gripper, summaries concatenated, video sampled exactly", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  VideoReflectorOptions o;
  o.frames = 5;
  auto refl = make(m, o);
  const Skill skill = skill_of(kTwoPlacements);
  const Rollout rollout = rollout_of(skill.plan, {5, 5, 5, 5, 5, 5, 5});  // 35 frames
  auto r = refl->diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());

  // Three chunks: steps 0-2, 3-5, 6. One summary call each, with that chunk's lines and code only.
  const auto sums = of_phase(*m.llm, "summarise");
  REQUIRE(sums.size() == 3);
  CHECK(has(user_text(sums[0]), "# code for: grasp the red block"));
  CHECK(has(user_text(sums[0]), "[2] open gripper (plan step 2)"));
  CHECK_FALSE(has(user_text(sums[0]), "blue block"));
  CHECK(has(user_text(sums[1]), "[1] move to 5cm on top of the red block (plan step 4)"));
  CHECK(has(user_text(sums[1]), "# code for: move to 5cm on top of the red block"));
  CHECK_FALSE(has(user_text(sums[1]), "on top of the plate"));
  CHECK(has(user_text(sums[2]), "[0] back to default pose (plan step 6)"));
  for (const auto& s : sums) CHECK(image_count(s) == 0);

  const auto video = of_phase(*m.vlm, "reflect_video");
  REQUIRE(video.size() == 1);
  const std::string text = user_text(video[0]);
  CHECK(has(text, "[0] (plan steps 0-2) Puts the red block on the plate."));
  CHECK(has(text, "[1] (plan steps 3-5) Stacks the blue block on the red block."));
  CHECK(has(text, "[2] (plan step 6) Returns home."));
  // 35 frames down to 5: 0, 8.5, 17, 25.5, 34 rounded to nearest.
  CHECK(frames_shown(video[0], rollout) == std::vector<int>{0, 9, 17, 26, 34});
  CHECK(has(text, "image 2: video frame 9, chunk 0"));
  CHECK(has(text, "image 3: video frame 17, chunk 1"));
  CHECK(has(text, "image 5: video frame 34, chunk 2"));
  REQUIRE(video[0].response_format);
  CHECK(has(video[0].response_format->schema_json, "first_failing_chunk"));

  const auto& d = r->diagnosis;
  CHECK(d.kind == DiagnosisKind::execution_failure);
  CHECK(d.chunk_index == 1);
  CHECK(d.step_index == 4);
  CHECK(d.cause == FailureCause::placed_off_target);
  CHECK(d.explanation == "The blue block was released 3 cm beside the red block.");
}

TEST_CASE("VideoReflector: fewer frames than requested are all shown, default 30", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  auto refl = make(m);
  CHECK(refl->options().frames == 30);
  const Skill skill = skill_of(kTwoPlacements);
  const Rollout rollout = rollout_of(skill.plan, {2, 2, 1, 2, 2, 2, 1});  // 12 frames
  REQUIRE(refl->diagnose(task_of(), skill, rollout).ok());
  const auto video = of_phase(*m.vlm, "reflect_video");
  REQUIRE(video.size() == 1);
  CHECK(frames_shown(video[0], rollout) == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11});

  // 100 frames down to the default 30: the first and the last are always shown.
  m.vlm->clear_requests();
  const Rollout longer = rollout_of(skill.plan, {20, 10, 10, 20, 20, 10, 10});
  REQUIRE(refl->diagnose(task_of(), skill, longer).ok());
  const auto shown = frames_shown(of_phase(*m.vlm, "reflect_video").at(0), longer);
  REQUIRE(shown.size() == 30);
  CHECK(shown.front() == 0);
  CHECK(shown.back() == 99);
  CHECK(std::is_sorted(shown.begin(), shown.end()));
  CHECK(std::adjacent_find(shown.begin(), shown.end()) == shown.end());
}

TEST_CASE("VideoReflector: the failing chunk gets its own code, frames and objects", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  VideoReflectorOptions o;
  o.chunk_frames = 4;
  auto refl = make(m, o);
  Skill skill = skill_of(kTwoPlacements);
  // One program was generated during the rollout rather than cached in the skill.
  skill.code.erase(LmpKey{LmpKind::composer, "grasp the blue block"});
  Rollout rollout = rollout_of(skill.plan, {5, 5, 5, 5, 5, 5, 5});
  rollout.generated_code[LmpKey{LmpKind::composer, "grasp the blue block"}] = "# generated grasp of the blue block\n";
  const std::vector<reflect_test::LabelledBox> scene{{"red block", Aabb{{0.10, 0.10, 0.0}, {0.14, 0.14, 0.04}}, {220, 30, 30}},
                                                    {"blue block", Aabb{{0.20, 0.10, 0.0}, {0.25, 0.15, 0.05}}, {30, 30, 220}},
                                                    {"plate", Aabb{{0.0, 0.0, 0.0}, {0.15, 0.15, 0.01}}, {230, 230, 230}},
                                                    {"green mug", Aabb{{-0.3, 0.3, 0.0}, {-0.22, 0.38, 0.1}}, {30, 200, 30}}};
  reflect_test::perceivable(rollout, std::vector<std::vector<reflect_test::LabelledBox>>(7, scene));
  for (auto& s : rollout.steps) {
    EndEffectorState ee;
    ee.pose.position = {0.0, 0.0, 0.35};
    ee.gripper_opening = 1.0;
    s.end_effector = ee;
  }
  rollout.steps[3].end_effector->pose.position = {0.225, 0.125, 0.025};  // closed on the blue block
  rollout.steps[3].end_effector->gripper_opening = 0.5;
  // The simulator's privileged state is never read: here it says something else.
  SceneState lie;
  lie.objects = {box("blue block", {0.5, 0.5, 0.5}, {0.9, 0.9, 0.9})};
  lie.held = "green mug";
  for (auto& s : rollout.steps) s.end_state = lie;

  auto r = refl->diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  const auto chunk = of_phase(*m.vlm, "reflect_chunk");
  REQUIRE(chunk.size() == 1);
  const std::string text = user_text(chunk[0]);
  CHECK(has(text, "# generated grasp of the blue block"));
  CHECK(has(text, "# code for: move to 5cm on top of the red block"));
  CHECK_FALSE(has(text, "# code for: grasp the red block"));
  CHECK(has(text, "What the video check saw: the blue block fell off"));
  // Objects the chunk's lines name, as perceived (boxes of visible surfaces); nothing else.
  CHECK(has(text, "as the camera sees them"));
  CHECK(has(text, "blue block (size "));
  CHECK(has(text, "red block (size "));
  CHECK(has(text, "Before the chunk:"));
  CHECK(has(text, "After [0] grasp the blue block:"));
  CHECK(has(text, "the gripper seems to hold the blue block"));
  CHECK_FALSE(has(text, "green mug"));
  CHECK_FALSE(has(text, "plate ("));
  CHECK_FALSE(has(text, "(0.700, 0.700, 0.700)"));  // the lie's centre
  // The perceived objects reach the repair, with the chunk's summary and what the video check saw.
  std::vector<std::string> names;
  for (const auto& seen : r->diagnosis.objects) names.push_back(seen.name);
  CHECK(names == std::vector<std::string>{"blue block", "red block"});
  // The blue block stands in front of the red one: the camera sees all of it and only the red one's top.
  REQUIRE(r->diagnosis.objects.size() == 2);
  CHECK(r->diagnosis.objects[0].box.extent().z() == Approx(0.05).margin(0.01));
  CHECK(r->diagnosis.objects[1].box.extent().z() > 0.01);
  CHECK(r->diagnosis.expected == "Stacks the blue block on the red block.");
  CHECK(r->diagnosis.observed == "the blue block fell off");
  // Chunk 1 is frames 15..29; 4 of them: 15, 19.67, 24.33, 29 rounded.
  const std::vector<int> expected{15, 20, 24, 29};
  CHECK(frames_shown(chunk[0], rollout) == expected);
  CHECK(r->diagnosis.evidence_frames == expected);
  REQUIRE(chunk[0].response_format);
  CHECK(has(chunk[0].response_format->schema_json, "placed_off_target"));
}

TEST_CASE("VideoReflector: without perception the object section is omitted", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  auto refl = make(m);
  const Skill skill = skill_of(kTwoPlacements);
  REQUIRE(refl->diagnose(task_of(), skill, rollout_of(skill.plan, {3, 3, 3, 3, 3, 3, 3})).ok());
  const auto chunk = of_phase(*m.vlm, "reflect_chunk");
  REQUIRE(chunk.size() == 1);
  CHECK_FALSE(has(user_text(chunk[0]), "Objects involved"));
  CHECK_FALSE(has(user_text(chunk[0]), "size "));
}

TEST_CASE("VideoReflector: a plan without open gripper is one chunk", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {R"({"first_failing_chunk": 0, "reason": "the cup never moved"})"})
      .when(phase_is("reflect_chunk"), {R"({"explanation": "The gripper missed the cup.", "cause": "grasp_missed"})"});
  VideoReflectorOptions o;
  o.chunk_frames = 3;
  auto refl = make(m, o);
  const Skill skill = skill_of({"grasp the cup", "move to 5cm on top of the plate", "back to default pose"});
  const Rollout rollout = rollout_of(skill.plan, {4, 4, 3});
  auto r = refl->diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  CHECK(m.llm->call_count("summarise") == 1);
  CHECK(has(user_text(of_phase(*m.vlm, "reflect_video").at(0)), "[0] (plan steps 0-2) Moves the cup over the plate."));
  CHECK_FALSE(has(user_text(of_phase(*m.vlm, "reflect_video").at(0)), "[1] ("));
  // The whole video is the one chunk: frames 0..10, 3 of them.
  CHECK(r->diagnosis.evidence_frames == std::vector<int>{0, 5, 10});
  CHECK(r->diagnosis.chunk_index == 0);
  CHECK(r->diagnosis.step_index == -1);  // failing_step omitted
  CHECK(r->diagnosis.cause == FailureCause::grasp_missed);
}

TEST_CASE("VideoReflector: a very short video and a chunk without frames", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  auto refl = make(m);
  const Skill skill = skill_of(kTwoPlacements);
  // Only the first step recorded a frame; every later step ran without one.
  const Rollout rollout = rollout_of(skill.plan, {1, 0, 0, 0, 0, 0, 0});
  auto r = refl->diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  const auto video = of_phase(*m.vlm, "reflect_video");
  REQUIRE(video.size() == 1);
  CHECK(frames_shown(video[0], rollout) == std::vector<int>{0});
  CHECK(has(user_text(video[0]), "image 1: video frame 0, chunk 0"));
  const auto chunk = of_phase(*m.vlm, "reflect_chunk");
  REQUIRE(chunk.size() == 1);
  CHECK(chunk[0].messages.back().images.empty());
  CHECK(has(user_text(chunk[0]), "No video frames were recorded for this chunk."));
  CHECK(r->diagnosis.evidence_frames.empty());
  CHECK(r->diagnosis.chunk_index == 1);
}

TEST_CASE("VideoReflector: every chunk succeeded -> the LLM checks the plan's logic", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {R"({"first_failing_chunk": -1, "reason": "both blocks were placed"})"});
  m.llm->when(phase_is("reflect_logic"),
              {R"({"explanation": "The blue block must go on the plate, not on the red block.", "failing_step": 4})"});
  VideoReflectorOptions o;
  o.frames = 3;
  auto refl = make(m, o);
  const Skill skill = skill_of(kTwoPlacements);
  const Rollout rollout = rollout_of(skill.plan, {2, 2, 2, 2, 2, 2, 2});
  auto r = refl->diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  CHECK(m.vlm->call_count("reflect_chunk") == 0);
  const auto logic = of_phase(*m.llm, "reflect_logic");
  REQUIRE(logic.size() == 1);
  const std::string text = user_text(logic[0]);
  CHECK(has(text, "[4] move to 5cm on top of the red block"));
  CHECK(has(text, "[1] (plan steps 3-5) Stacks the blue block on the red block."));
  CHECK(has(text, "both blocks were placed"));
  CHECK(image_count(logic[0]) == 0);
  const auto& d = r->diagnosis;
  CHECK(d.kind == DiagnosisKind::logic_error);
  CHECK(d.cause == FailureCause::goal_unmet);
  CHECK(d.step_index == 4);
  CHECK(d.chunk_index == 1);
  CHECK(d.explanation == "The blue block must go on the plate, not on the red block.");
  CHECK(d.evidence_frames == std::vector<int>{0, 7, 13});
  CHECK(r->usage.at("reflect_logic").calls == 1);
}

TEST_CASE("VideoReflector: usage is counted per phase", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  auto refl = make(m);
  const Skill skill = skill_of(kTwoPlacements);
  auto r = refl->diagnose(task_of(), skill, rollout_of(skill.plan, {1, 1, 1, 1, 1, 1, 1}));
  REQUIRE(r.ok());
  CHECK(r->usage.at("summarise").calls == 3);
  CHECK(r->usage.at("reflect_video").calls == 1);
  CHECK(r->usage.at("reflect_chunk").calls == 1);
  CHECK(r->usage.count("reflect_logic") == 0);
  CHECK(r->usage.at("reflect_video").prompt_tokens > 0);
  CHECK(r->usage.at("reflect_chunk").completion_tokens > 0);
}

TEST_CASE("VideoReflector: summaries are cached per skill content", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  auto refl = make(m);
  Skill skill = skill_of(kTwoPlacements);
  const Rollout rollout = rollout_of(skill.plan, {2, 2, 2, 2, 2, 2, 2});
  REQUIRE(refl->diagnose(task_of(), skill, rollout).ok());
  CHECK(m.llm->call_count("summarise") == 3);
  CHECK(refl->cached_summaries() == 3);

  // The same skill again (another rollout of it): no summarise call, same summaries in the prompt.
  auto again = refl->diagnose(task_of(), skill, rollout_of(skill.plan, {3, 3, 3, 3, 3, 3, 3}));
  REQUIRE(again.ok());
  CHECK(m.llm->call_count("summarise") == 3);
  CHECK(again->usage.count("summarise") == 0);
  CHECK(has(user_text(of_phase(*m.vlm, "reflect_video").back()), "Stacks the blue block on the red block."));

  // A revised skill (new code in chunk 1) has a new content hash: every chunk is summarised again.
  skill.code[LmpKey{LmpKind::composer, "grasp the blue block"}] = "# a new grasp\n";
  REQUIRE(refl->diagnose(task_of(), skill, rollout).ok());
  CHECK(m.llm->call_count("summarise") == 6);
  CHECK(refl->cached_summaries() == 6);
}

TEST_CASE("VideoReflector: the summary cache is bounded", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  VideoReflectorOptions o;
  o.summary_cache_capacity = 4;
  auto refl = make(m, o);
  Skill skill = skill_of(kTwoPlacements);
  const Rollout rollout = rollout_of(skill.plan, {1, 1, 1, 1, 1, 1, 1});
  REQUIRE(refl->diagnose(task_of(), skill, rollout).ok());
  skill.code[LmpKey{LmpKind::composer, "open gripper"}] = "# v2\n";
  REQUIRE(refl->diagnose(task_of(), skill, rollout).ok());
  CHECK(refl->cached_summaries() == 4);
}

TEST_CASE("VideoReflector: error-ended rollouts are diagnosed without a model call", "[reflect][video]") {
  Models m;
  auto refl = make(m);
  const Skill skill = skill_of(kTwoPlacements);
  Rollout rollout = rollout_of(skill.plan, {3, 3, 3, 3});
  rollout.steps[3].error = make_error(ErrorCode::code_error, "NameError: name 'blue_blok' is not defined");
  auto r = refl->diagnose(task_of(), skill, rollout);
  REQUIRE(r.ok());
  CHECK(r->diagnosis.kind == DiagnosisKind::code_error);
  CHECK(r->diagnosis.cause == FailureCause::code);
  CHECK(r->diagnosis.error_code == ErrorCode::code_error);
  CHECK(r->diagnosis.step_index == 3);
  CHECK(r->diagnosis.chunk_index == 1);
  CHECK(has(r->diagnosis.explanation, "blue_blok"));
  CHECK(r->diagnosis.evidence_frames == std::vector<int>{9, 10, 11});

  rollout.steps[3].error = make_error(ErrorCode::no_path, "no collision-free path");
  auto np = refl->diagnose(task_of(), skill, rollout);
  REQUIRE(np.ok());
  CHECK(np->diagnosis.kind == DiagnosisKind::execution_failure);
  CHECK(np->diagnosis.cause == FailureCause::unreachable);
  CHECK(np->diagnosis.error_code == ErrorCode::no_path);

  rollout.steps[3].error = make_error(ErrorCode::envelope_violation, "too fast");
  REQUIRE(refl->diagnose(task_of(), skill, rollout)->diagnosis.error_code == ErrorCode::envelope_violation);
  CHECK(m.llm->call_count() == 0);
  CHECK(m.vlm->call_count() == 0);
  CHECK(r->usage.empty());
}

TEST_CASE("VideoReflector: an out-of-range chunk is asked again once", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {R"({"first_failing_chunk": 3, "reason": "?"})", kChunk1Fails})
      .when(phase_is("reflect_chunk"), {kChunkAnswer});
  auto refl = make(m);
  const Skill skill = skill_of(kTwoPlacements);
  auto r = refl->diagnose(task_of(), skill, rollout_of(skill.plan, {1, 1, 1, 1, 1, 1, 1}));
  REQUIRE(r.ok());
  const auto video = of_phase(*m.vlm, "reflect_video");
  REQUIRE(video.size() == 2);
  // The retry carries the bad answer and what was wrong with it.
  REQUIRE(video[1].messages.size() == 4);
  CHECK(video[1].messages[2].role == "assistant");
  CHECK(has(video[1].messages[3].content, "outside -1..2"));
  CHECK(r->usage.at("reflect_video").calls == 2);
  CHECK(r->diagnosis.chunk_index == 1);
}

TEST_CASE("VideoReflector: bad answers twice are bad_response", "[reflect][video]") {
  const Skill skill = skill_of(kTwoPlacements);
  const Rollout rollout = rollout_of(skill.plan, {1, 1, 1, 1, 1, 1, 1});
  SECTION("not JSON") {
    Models m;
    m.vlm->when(phase_is("reflect_video"), {"chunk 1 failed, I think"});
    auto r = make(m)->diagnose(task_of(), skill, rollout);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
    CHECK(m.vlm->call_count("reflect_video") == 2);
  }
  SECTION("a missing field") {
    Models m;
    m.vlm->when(phase_is("reflect_video"), {R"({"first_failing_chunk": 1})"});
    auto r = make(m)->diagnose(task_of(), skill, rollout);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
    CHECK(has(r.error().message, "'reason'"));
    CHECK(m.vlm->call_count("reflect_video") == 2);
  }
  SECTION("a chunk answer with an unknown cause") {
    Models m;
    m.vlm->when(phase_is("reflect_video"), {kChunk1Fails})
        .when(phase_is("reflect_chunk"), {R"({"explanation": "x", "cause": "gremlins"})"});
    auto r = make(m)->diagnose(task_of(), skill, rollout);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
    CHECK(m.vlm->call_count("reflect_chunk") == 2);
  }
  SECTION("a failing step outside the chunk") {
    Models m;
    m.vlm->when(phase_is("reflect_video"), {kChunk1Fails})
        .when(phase_is("reflect_chunk"), {R"({"explanation": "x", "cause": "slipped", "failing_step": 3})"});
    auto r = make(m)->diagnose(task_of(), skill, rollout);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
  }
  SECTION("an empty summary") {
    Models m;
    m.llm = std::make_shared<ScriptedModel>();
    m.llm->when(phase_is("summarise"), {"   "});
    auto r = make(m)->diagnose(task_of(), skill, rollout);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
    CHECK(m.llm->call_count("summarise") == 2);
    CHECK(m.vlm->call_count() == 0);
  }
  SECTION("a logic answer with a step out of range") {
    Models m;
    m.vlm->when(phase_is("reflect_video"), {R"({"first_failing_chunk": -1, "reason": "fine"})"});
    m.llm->when(phase_is("reflect_logic"), {R"({"explanation": "x", "failing_step": 7})"});
    auto r = make(m)->diagnose(task_of(), skill, rollout);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().code == ErrorCode::bad_response);
    CHECK(m.llm->call_count("reflect_logic") == 2);
  }
}

TEST_CASE("VideoReflector: fenced JSON is accepted and model errors pass through", "[reflect][video]") {
  const Skill skill = skill_of(kTwoPlacements);
  const Rollout rollout = rollout_of(skill.plan, {1, 1, 1, 1, 1, 1, 1});
  Models m;
  m.vlm->when(phase_is("reflect_video"), {std::string("```json\n") + kChunk1Fails + "\n```"})
      .fail_when(phase_is("reflect_chunk"), make_error(ErrorCode::model_unavailable, "down"));
  auto r = make(m)->diagnose(task_of(), skill, rollout);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == ErrorCode::model_unavailable);
  CHECK(m.vlm->call_count("reflect_video") == 1);
  CHECK(m.vlm->call_count("reflect_chunk") == 1);  // a model error is not retried here
}

TEST_CASE("VideoReflector: argument errors", "[reflect][video]") {
  Models m;
  const Skill skill = skill_of(kTwoPlacements);
  Rollout rollout = rollout_of(skill.plan, {1, 1});
  CHECK(VideoReflector::create(nullptr, m.vlm).error().code == ErrorCode::invalid_argument);
  VideoReflectorOptions bad;
  bad.frames = 0;
  CHECK(VideoReflector::create(m.llm, m.vlm, bad).error().code == ErrorCode::invalid_argument);
  Rollout good = rollout;
  good.success = true;
  CHECK(make(m)->diagnose(task_of(), skill, good).error().code == ErrorCode::invalid_argument);
  Rollout blind = rollout;
  blind.frames.clear();
  CHECK(make(m)->diagnose(task_of(), skill, blind).error().code == ErrorCode::unsupported);
  CHECK(m.llm->call_count() + m.vlm->call_count() == 0);
  CHECK(make(m)->name() == "video");
  CHECK_FALSE(reflector_prompt_version().empty());
}

TEST_CASE("VideoReflector: large frames are shrunk to the configured resolution", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  VideoReflectorOptions o;
  o.image_width = 64;
  o.image_height = 64;
  const Skill skill = skill_of(kTwoPlacements);
  Rollout rollout = rollout_of(skill.plan, {1, 1, 1, 1, 1, 1, 1});
  for (std::size_t i = 0; i < rollout.frames.size(); ++i) rollout.frames[i] = frame_of(static_cast<int>(i), 0, 200, 100);
  REQUIRE(make(m, o)->diagnose(task_of(), skill, rollout).ok());
  const Image img = of_phase(*m.vlm, "reflect_video").at(0).messages.back().images.at(0);
  // PNG IHDR: width and height are big-endian at bytes 16..23.
  REQUIRE(img.bytes.size() > 24);
  auto be32 = [&](std::size_t at) {
    return (img.bytes[at] << 24) | (img.bytes[at + 1] << 16) | (img.bytes[at + 2] << 8) | img.bytes[at + 3];
  };
  CHECK(img.mime_type == "image/png");
  CHECK(be32(16) == 64);
  CHECK(be32(20) == 32);
}

TEST_CASE("fit_frame: area average, aspect kept, never enlarged", "[reflect][video]") {
  Frame f;
  f.width = 4;
  f.height = 2;
  const std::uint8_t cols[4] = {0, 100, 200, 50};
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      for (int c = 0; c < 3; ++c) f.rgb.push_back(cols[x]);
  auto small = fit_frame(f, 2, 2);
  REQUIRE(small.ok());
  CHECK(small->width == 2);
  CHECK(small->height == 1);
  CHECK(small->rgb == std::vector<std::uint8_t>{50, 50, 50, 125, 125, 125});
  auto same = fit_frame(f, 256, 256);
  REQUIRE(same.ok());
  CHECK(same->width == 4);
  CHECK(same->rgb == f.rgb);
  CHECK(fit_frame(f, 0, 2).error().code == ErrorCode::invalid_argument);
  Frame broken = f;
  broken.rgb.pop_back();
  CHECK(prompt_image(broken, 8, 8).error().code == ErrorCode::invalid_argument);
}

TEST_CASE("VideoReflector: concurrent diagnoses share the cache safely", "[reflect][video]") {
  Models m;
  m.vlm->when(phase_is("reflect_video"), {kChunk1Fails}).when(phase_is("reflect_chunk"), {kChunkAnswer});
  auto refl = make(m);
  const Skill skill = skill_of(kTwoPlacements);
  const Rollout rollout = rollout_of(skill.plan, {1, 1, 1, 1, 1, 1, 1});
  REQUIRE(refl->diagnose(task_of(), skill, rollout).ok());  // warm the cache
  std::vector<std::thread> threads;
  std::atomic<int> good{0};
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < 5; ++i) {
        auto r = refl->diagnose(task_of(), skill, rollout);
        if (r.ok() && r->diagnosis.chunk_index == 1) ++good;
      }
    });
  for (auto& t : threads) t.join();
  CHECK(good == 20);
  CHECK(m.llm->call_count("summarise") == 3);
  CHECK(m.vlm->call_count("reflect_video") == 21);
}
