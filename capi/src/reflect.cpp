// vsk_rollout (a rollout with its video) and vsk_reflector (the four
// diagnosers). A rollout's JSON carries no pixels, so rollouts cross as
// handles that keep their frames; hosts may also build one from JSON and
// their own frames.
#include "capi/src/json_forms.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/reflect/last_frame_reflector.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/reflect/video_reflector.hpp"

struct vsk_reflector {
  std::unique_ptr<vireskill::Reflector> reflector;
};

using namespace vireskill;
using namespace vireskill::capi;

namespace {

template <class Made>
int store_reflector(vsk_reflector** out, Made&& made) {
  if (!made) return set_error(made.error());
  *out = new vsk_reflector{std::move(*made)};
  return VSK_OK;
}

}  // namespace

extern "C" {

int vsk_rollout_from_json(vsk_rollout** out, const char* rollout_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(rollout_json);
    auto r = rollout_from_json(rollout_json);
    if (!r) return set_error(r.error());
    *out = new vsk_rollout{std::move(*r)};
    return VSK_OK;
  });
}

void vsk_rollout_destroy(vsk_rollout* rollout) { delete rollout; }

int vsk_rollout_json(char** out_json, const vsk_rollout* rollout) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_json);
    *out_json = nullptr;
    VSK_REQUIRE(rollout);
    *out_json = duplicate(to_json(rollout->rollout));
    return VSK_OK;
  });
}

int vsk_rollout_frame_count(size_t* out_count, const vsk_rollout* rollout) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_count);
    VSK_REQUIRE(rollout);
    *out_count = rollout->rollout.frames.size();
    return VSK_OK;
  });
}

int vsk_rollout_frame(vsk_frame* out_frame, const vsk_rollout* rollout, size_t index) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_frame);
    VSK_REQUIRE(rollout);
    const auto& frames = rollout->rollout.frames;
    if (index >= frames.size())
      return set_error(ErrorCode::out_of_range,
                       "frame " + std::to_string(index) + " of a rollout with " + std::to_string(frames.size()));
    const Frame& f = frames[index];
    *out_frame = vsk_frame{f.width, f.height, f.step_index, f.timestamp, f.rgb.data()};
    return VSK_OK;
  });
}

int vsk_rollout_add_frame(vsk_rollout* rollout, const vsk_frame* frame) {
  return guarded([&]() -> int {
    VSK_REQUIRE(rollout);
    VSK_REQUIRE(frame);
    VSK_REQUIRE(frame->rgb);
    if (frame->width <= 0 || frame->height <= 0 || frame->width > 8192 || frame->height > 8192)
      return set_error(ErrorCode::invalid_argument, "frame size " + std::to_string(frame->width) + "x" +
                                                        std::to_string(frame->height) + " (expected 1..8192 each)");
    if (!std::isfinite(frame->timestamp)) return set_error(ErrorCode::invalid_argument, "frame timestamp is not finite");
    Frame f;
    f.width = frame->width;
    f.height = frame->height;
    f.step_index = frame->step_index;
    f.timestamp = frame->timestamp;
    f.rgb.assign(frame->rgb, frame->rgb + static_cast<size_t>(frame->width) * frame->height * 3);
    rollout->rollout.frames.push_back(std::move(f));
    return VSK_OK;
  });
}

int vsk_reflector_create_state(vsk_reflector** out) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    return store_reflector(out, reflect::StateReflector::create());
  });
}

int vsk_reflector_create_video(vsk_reflector** out, vsk_language_model* vlm) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(vlm);
    return store_reflector(out, reflect::VideoReflector::create(vlm->model, vlm->model));
  });
}

int vsk_reflector_create_last_frame(vsk_reflector** out, vsk_language_model* vlm) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(vlm);
    return store_reflector(out, reflect::LastFrameReflector::create(vlm->model));
  });
}

int vsk_reflector_create_scene_summary(vsk_reflector** out, vsk_language_model* llm) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    VSK_REQUIRE(llm);
    return store_reflector(out, reflect::SceneSummaryReflector::create(llm->model));
  });
}

void vsk_reflector_destroy(vsk_reflector* reflector) { delete reflector; }

int vsk_reflector_diagnose(char** out_reflection_json, vsk_reflector* reflector, const char* task_json,
                           const char* skill_json, const vsk_rollout* rollout, vsk_cancel* cancel) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_reflection_json);
    *out_reflection_json = nullptr;
    VSK_REQUIRE(reflector);
    VSK_REQUIRE(task_json);
    VSK_REQUIRE(skill_json);
    VSK_REQUIRE(rollout);
    auto task = task_from_json(task_json);
    if (!task) return set_error(task.error());
    auto skill = skill_from_json(skill_json);
    if (!skill) return set_error(skill.error());
    auto r = reflector->reflector->diagnose(*task, *skill, rollout->rollout, control_of(cancel));
    if (!r) return set_error(r.error());
    *out_reflection_json = duplicate(dump({{"diagnosis", jd::to_value(r->diagnosis)}, {"usage", jd::usage_to_value(r->usage)}}));
    return VSK_OK;
  });
}

}  // extern "C"
