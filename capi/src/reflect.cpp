// vsk_rollout (a rollout with its video) and vsk_reflector (the four
// diagnosers). A rollout's JSON carries no pixels, so rollouts cross as
// handles that keep their frames; hosts may also build one from JSON and
// their own frames.
#include "capi/src/json_forms.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/reflect/last_frame_reflector.hpp"
#include "vireskill/reflect/scene_summary_reflector.hpp"
#include "vireskill/reflect/perception_reflector.hpp"
#include "vireskill/reflect/state_reflector.hpp"
#include "vireskill/reflect/video_reflector.hpp"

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

int vsk_rollout_to_json(char** out_json, const vsk_rollout* rollout) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_json);
    *out_json = nullptr;
    VSK_REQUIRE(rollout);
    *out_json = duplicate(to_json(rollout->view()));
    return VSK_OK;
  });
}

int vsk_rollout_frame_count(size_t* out_count, const vsk_rollout* rollout) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_count);
    VSK_REQUIRE(rollout);
    *out_count = rollout->view().frames.size();
    return VSK_OK;
  });
}

int vsk_rollout_frame(vsk_frame* out_frame, const vsk_rollout* rollout, size_t index) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out_frame);
    VSK_REQUIRE(rollout);
    const auto& frames = rollout->view().frames;
    if (index >= frames.size())
      return set_error(ErrorCode::out_of_range,
                       "frame " + std::to_string(index) + " of a rollout with " + std::to_string(frames.size()));
    auto& pointers = rollout->label_pointers;
    if (pointers.size() < frames.size()) pointers.resize(frames.size());
    if (auto r = frame_to_c(frames[index], *out_frame, pointers[index]); !r) return set_error(r.error());
    return VSK_OK;
  });
}

int vsk_rollout_add_frame(vsk_rollout* rollout, const vsk_frame* frame) {
  return guarded([&]() -> int {
    VSK_REQUIRE(rollout);
    VSK_REQUIRE(frame);
    if (rollout->borrowed) return set_error(ErrorCode::invalid_argument, "a rollout lent to a callback cannot be changed");
    auto f = frame_from_c(*frame, "frame");
    if (!f) return set_error(f.error());
    rollout->rollout.frames.push_back(std::move(*f));
    rollout->label_pointers.clear();  // the frames may have moved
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

namespace {

Result<reflect::PerceptionReflectorOptions> perception_options_from(const char* text) {
  reflect::PerceptionReflectorOptions o;
  auto doc = parse_optional(text);
  if (!doc) return std::move(doc).error();
  if (!*doc) return o;
  return jd::read([&]() -> Result<reflect::PerceptionReflectorOptions> {
    read_members(**doc, "$",
                 "mode, frames, evidence_frames, memory_size, on_tolerance, footprint_margin, near_distance, "
                 "hold_distance, min_held_opening, press_depth, noise",
                 [&](const std::string& key, const json& v, const std::string& p) {
                   if (key == "mode") {
                     const std::string m = jd::str(v, p);
                     if (m == "hierarchical") o.mode = reflect::PerceptionMode::hierarchical;
                     else if (m == "step_summaries") o.mode = reflect::PerceptionMode::step_summaries;
                     else if (m == "last_frame") o.mode = reflect::PerceptionMode::last_frame;
                     else jd::fail(p, "expected hierarchical, step_summaries or last_frame");
                   } else if (key == "frames") o.frames = static_cast<int>(jd::num_in(v, p, 1, 10000));
                   else if (key == "evidence_frames") o.evidence_frames = static_cast<int>(jd::num_in(v, p, 0, 10000));
                   else if (key == "memory_size") o.memory_size = static_cast<int>(jd::num_in(v, p, 1, 10000));
                   else if (key == "noise") {
                     auto& n = o.noise;
                     read_members(v, p,
                                  "mask_erosion_px, depth_noise_mm, depth_noise_per_m, missed_detection, min_pixels, "
                                  "box_percentile",
                                  [&](const std::string& k, const json& x, const std::string& q) {
                                    if (k == "mask_erosion_px") n.mask_erosion_px = static_cast<int>(jd::num_in(x, q, 0, 64));
                                    else if (k == "depth_noise_mm") n.depth_noise_mm = jd::num_in(x, q, 0, 1000);
                                    else if (k == "depth_noise_per_m") n.depth_noise_per_m = jd::num_in(x, q, 0, 1000);
                                    else if (k == "missed_detection") n.missed_detection = jd::num_in(x, q, 0, 1);
                                    else if (k == "min_pixels") n.min_pixels = static_cast<int>(jd::num_in(x, q, 1, 1e7));
                                    else if (k == "box_percentile") n.box_percentile = jd::num_in(x, q, 0, 24.9);
                                    else return false;
                                    return true;
                                  });
                   } else {
                     return read_listed_number(key, v, p,
                                               {{"on_tolerance", &o.on_tolerance},
                                                {"footprint_margin", &o.footprint_margin},
                                                {"near_distance", &o.near_distance},
                                                {"hold_distance", &o.hold_distance},
                                                {"min_held_opening", &o.min_held_opening},
                                                {"press_depth", &o.press_depth}},
                                               0, 10);
                   }
                   return true;
                 });
    return o;
  }, "perception reflector options");
}

}  // namespace

int vsk_reflector_create_perception(vsk_reflector** out, const char* options_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(out);
    *out = nullptr;
    auto o = perception_options_from(options_json);
    if (!o) return set_error(o.error());
    return store_reflector(out, reflect::PerceptionReflector::create(*o));
  });
}

int vsk_rollout_set_frame_perception(vsk_rollout* rollout, size_t index, const uint16_t* depth_mm, size_t depth_count,
                                     const uint8_t* segments, size_t segment_count, const char* labels_and_camera_json) {
  return guarded([&]() -> int {
    VSK_REQUIRE(rollout);
    VSK_REQUIRE(depth_mm);
    VSK_REQUIRE(segments);
    VSK_REQUIRE(labels_and_camera_json);
    if (rollout->borrowed) return set_error(ErrorCode::invalid_argument, "a rollout lent to a callback cannot be changed");
    auto& frames = rollout->rollout.frames;
    if (index >= frames.size())
      return set_error(ErrorCode::out_of_range, "frame " + std::to_string(index) + " of " + std::to_string(frames.size()));
    Frame& f = frames[index];
    const size_t n = f.pixels();
    if (depth_count != n || segment_count != n)
      return set_error(ErrorCode::invalid_argument, "frame " + std::to_string(index) + " is " + std::to_string(f.width) +
                                                        "x" + std::to_string(f.height) + ": depth and segments need " +
                                                        std::to_string(n) + " values each, got " +
                                                        std::to_string(depth_count) + " and " + std::to_string(segment_count));
    auto doc = jd::parse(labels_and_camera_json);
    if (!doc) return set_error(doc.error());
    auto read = jd::read([&]() -> Result<std::pair<std::vector<std::string>, FrameCamera>> {
      std::vector<std::string> labels;
      FrameCamera cam;
      read_members(*doc, "$", "labels, camera", [&](const std::string& key, const json& v, const std::string& p) {
        if (key == "labels") {
          const json& a = jd::array(v, p);
          if (a.size() > 255) jd::fail(p, "at most 255 labels");
          for (std::size_t i = 0; i < a.size(); ++i) labels.push_back(jd::str(a[i], p + "[" + std::to_string(i) + "]"));
        } else if (key == "camera") {
          read_members(v, p, "position, rotation, fovy_degrees", [&](const std::string& k, const json& x, const std::string& q) {
            if (k == "position") cam.position = jd::vec3(x, q);
            else if (k == "rotation") {
              const json& a = jd::array(x, q);
              if (a.size() != 9) jd::fail(q, "expected 9 numbers (row-major 3x3)");
              for (int i = 0; i < 9; ++i) cam.rotation(i / 3, i % 3) = jd::num(a[static_cast<std::size_t>(i)], q);
            } else if (k == "fovy_degrees") cam.fovy_degrees = jd::num_in(x, q, 1, 179);
            else return false;
            return true;
          });
        } else {
          return false;
        }
        return true;
      });
      return std::pair{std::move(labels), cam};
    }, "frame perception");
    if (!read) return set_error(read.error());
    for (size_t i = 0; i < n; ++i)
      if (segments[i] > read->first.size())
        return set_error(ErrorCode::invalid_argument, "segments[" + std::to_string(i) + "] = " + std::to_string(segments[i]) +
                                                          " but there are " + std::to_string(read->first.size()) + " labels");
    f.depth_mm.assign(depth_mm, depth_mm + n);
    f.segments.assign(segments, segments + n);
    f.segment_labels = std::move(read->first);
    f.camera = read->second;
    return VSK_OK;
  });
}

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
    auto r = reflector->reflector->diagnose(*task, *skill, rollout->view(), control_of(cancel));
    if (!r) return set_error(r.error());
    *out_reflection_json = duplicate(dump({{"diagnosis", jd::to_value(r->diagnosis)}, {"usage", jd::usage_to_value(r->usage)}}));
    return VSK_OK;
  });
}

}  // extern "C"
