// Value types, part 3: frames (pixels as numpy arrays without a copy),
// rollouts and model calls.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include <cstring>

#include "python/src/bindings.hpp"
#include "python/src/value_forms.hpp"
#include "vireskill/core/json.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/core/observation.hpp"
#include "vireskill/core/planner.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/core/skill_store.hpp"
#include "vireskill/core/trajectory.hpp"

namespace vireskill::python {
namespace {

/// (H, W, 3) uint8 view of a frame's pixels, alive as long as `owner`.
py::array_t<std::uint8_t> rgb_view(Frame& f, py::handle owner) {
  return py::array_t<std::uint8_t>({f.height, f.width, 3}, {f.width * 3, 3, 1}, f.rgb.data(), owner);
}

/// A uint8 (H, W, 3) array into a frame (copied: the frame owns its pixels).
/// Another dtype is a TypeError: casting floats in [0, 1] to uint8 would
/// silently give a black image.
void set_rgb(Frame& f, const py::array& any) {
  if (!py::isinstance<py::array_t<std::uint8_t>>(any))
    throw py::type_error("rgb must be a uint8 array of shape (height, width, 3), not " +
                         py::str(any.dtype()).cast<std::string>());
  auto a = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(any);
  if (a.ndim() != 3 || a.shape(2) != 3 || a.shape(0) < 1 || a.shape(1) < 1)
    throw py::value_error("rgb must have shape (height, width, 3), not " +
                          py::repr(py::tuple(py::cast(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()))))
                              .cast<std::string>());
  f.height = static_cast<int>(a.shape(0));
  f.width = static_cast<int>(a.shape(1));
  f.rgb.assign(a.data(), a.data() + a.size());
}


}  // namespace

void define_rollouts(py::module_& m) {
  // ---- frames and rollouts ----
  py::class_<FrameCamera>(m, "FrameCamera",
                          "A pinhole camera when a frame was taken: position, rotation (columns: the camera's x right, "
                          "y up, z axes; it looks along -z) and the vertical field of view in degrees.")
      .def(py::init([](const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation, double fovy_degrees) {
             return FrameCamera{position, rotation, fovy_degrees};
           }),
           py::arg("position"), py::arg("rotation"), py::arg("fovy_degrees") = 45.0)
      .def_readwrite("position", &FrameCamera::position,
                     "The camera's position in the world in metres, a read-only float64 (3,) view.")
      .def_readwrite("rotation", &FrameCamera::rotation,
                     "A 3x3 rotation whose columns are the camera's x (right in the image), y (up) and z axes in the "
                     "world; it looks along -z.")
      .def_readwrite("fovy_degrees", &FrameCamera::fovy_degrees,
                     "The vertical field of view in degrees, in (0, 180) (square pixels, principal point at the "
                     "centre).");

  py::class_<Frame>(m, "Frame",
                    "A camera frame: rgb is a (height, width, 3) uint8 numpy view (no copy); with perception, "
                    "depth_mm (height, width) uint16 and segments (height, width) uint8 views, segment_labels and camera.")
      .def(py::init([](const py::array& rgb, int step_index,
                       double timestamp) {
             Frame f;
             set_rgb(f, rgb);
             f.step_index = step_index;
             f.timestamp = timestamp;
             return f;
           }),
           py::arg("rgb"), py::arg("step_index") = -1, py::arg("timestamp") = 0.0)
      .def_readonly("width", &Frame::width, "The image width in pixels (set with rgb).")
      .def_readonly("height", &Frame::height, "The image height in pixels (set with rgb).")
      .def_readwrite("step_index", &Frame::step_index,
                     "The plan step (0-based) executing when the frame was taken; -1 outside any step.")
      .def_readwrite("timestamp", &Frame::timestamp, "Seconds since the environment's reset.")
      .def_property(
          "rgb", [](py::object self) { return rgb_view(self.cast<Frame&>(), self); },
          [](Frame& f, const py::array& a) { set_rgb(f, a); },
          "The pixels, top row first: a (height, width, 3) uint8 view (no copy; keeps the frame alive). Assigning\n"
          "copies a uint8 (H, W, 3) array and sets width and height (another dtype: TypeError; another shape:\n"
          "ValueError).")
      .def_property_readonly(
          "depth_mm",
          [](py::object self) -> py::object {
            Frame& f = self.cast<Frame&>();
            if (f.depth_mm.empty()) return py::none();
            return py::array_t<std::uint16_t>({f.height, f.width}, {f.width * 2, 2}, f.depth_mm.data(), self);
          },
          "Depth in millimetres (0 = no reading), a view; None without perception.")
      .def_property_readonly(
          "segments",
          [](py::object self) -> py::object {
            Frame& f = self.cast<Frame&>();
            if (f.segments.empty()) return py::none();
            return py::array_t<std::uint8_t>({f.height, f.width}, {f.width, 1}, f.segments.data(), self);
          },
          "Instance masks (0 = nothing, k = segment_labels[k - 1]), a view; None without perception.")
      .def_property_readonly("segment_labels", [](const Frame& f) { return f.segment_labels; },
                             "The segments' object names: value k in segments is segment_labels[k - 1] (at most 255; "
                             "a list copy; [] without perception).")
      .def_readonly("camera", &Frame::camera,
                    "The FrameCamera when the frame was taken, or None (needed to lift depth into the world).")
      .def_property_readonly("has_perception", &Frame::has_perception,
                             "True when the frame has depth_mm, segments of its size and a camera: what "
                             "PerceptionReflector needs.")
      .def(
          "set_perception",
          [](Frame& f, const py::array& depth, const py::array& segments, std::vector<std::string> labels,
             const FrameCamera& camera) {
            if (!py::isinstance<py::array_t<std::uint16_t>>(depth) || !py::isinstance<py::array_t<std::uint8_t>>(segments))
              throw py::type_error("depth_mm must be uint16 and segments uint8 arrays of shape (height, width)");
            auto d = py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast>::ensure(depth);
            auto s = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(segments);
            for (const py::array* a : {static_cast<const py::array*>(&d), static_cast<const py::array*>(&s)})
              if (a->ndim() != 2 || a->shape(0) != f.height || a->shape(1) != f.width)
                throw py::value_error("depth_mm and segments must have shape (" + std::to_string(f.height) + ", " +
                                      std::to_string(f.width) + ")");
            if (labels.size() > 255) throw py::value_error("at most 255 segment labels");
            for (py::ssize_t i = 0; i < s.size(); ++i)
              if (s.data()[i] > labels.size())
                throw py::value_error("segments name label " + std::to_string(s.data()[i]) + " but there are " +
                                      std::to_string(labels.size()) + " labels");
            f.depth_mm.assign(d.data(), d.data() + d.size());
            f.segments.assign(s.data(), s.data() + s.size());
            f.segment_labels = std::move(labels);
            f.camera = camera;
          },
          py::arg("depth_mm"), py::arg("segments"), py::arg("labels"), py::arg("camera"),
          "Adds what an RGB-D camera with a segmenter gives (copied), for PerceptionReflector.")
      .def("__repr__", [](const Frame& f) {
        return "Frame(" + std::to_string(f.width) + "x" + std::to_string(f.height) + ", step " + std::to_string(f.step_index) +
               (f.has_perception() ? ", with perception" : "") + ")";
      })
      .def(py::pickle(
          [](const Frame& f) {
            py::object cam = py::none();
            if (f.camera) cam = py::make_tuple(f.camera->position, f.camera->rotation, f.camera->fovy_degrees);
            return py::make_tuple(f.width, f.height, f.step_index, f.timestamp,
                                  py::bytes(reinterpret_cast<const char*>(f.rgb.data()), f.rgb.size()),
                                  py::bytes(reinterpret_cast<const char*>(f.depth_mm.data()), f.depth_mm.size() * 2),
                                  py::bytes(reinterpret_cast<const char*>(f.segments.data()), f.segments.size()),
                                  f.segment_labels, cam);
          },
          [](const py::tuple& t) {
            Frame f;
            f.width = t[0].cast<int>();
            f.height = t[1].cast<int>();
            f.step_index = t[2].cast<int>();
            f.timestamp = t[3].cast<double>();
            const std::string bytes = t[4].cast<std::string>();
            f.rgb.assign(bytes.begin(), bytes.end());
            if (t.size() >= 9) {
              const std::string depth = t[5].cast<std::string>(), seg = t[6].cast<std::string>();
              if (depth.size() % sizeof(std::uint16_t) != 0)
                throw py::value_error("frame pickle: the depth buffer has " + std::to_string(depth.size()) +
                                      " bytes, not a whole number of uint16 pixels");
              f.depth_mm.resize(depth.size() / sizeof(std::uint16_t));
              // No depth (a frame without perception): nothing to copy, and an empty vector's data() may be null.
              if (!depth.empty()) std::memcpy(f.depth_mm.data(), depth.data(), depth.size());
              f.segments.assign(seg.begin(), seg.end());
              f.segment_labels = t[7].cast<std::vector<std::string>>();
              if (!t[8].is_none()) {
                auto c = t[8].cast<py::tuple>();
                f.camera = FrameCamera{c[0].cast<Eigen::Vector3d>(), c[1].cast<Eigen::Matrix3d>(), c[2].cast<double>()};
              }
            }
            if (!f.well_formed()) throw py::value_error("frame pickle: pixels do not match the size");
            return f;
          }));

  py::class_<StepRecord>(m, "StepRecord", "What one plan step did in a rollout.")
      .def_readonly("step_index", &StepRecord::step_index, "The plan step, 0-based.")
      .def_readonly("instruction", &StepRecord::instruction, "The plan line that ran.")
      .def_readonly("frame_begin", &StepRecord::frame_begin,
                    "The index into Rollout.frames of the step's first frame.")
      .def_readonly("frame_end", &StepRecord::frame_end,
                    "One past the index of the step's last frame (equal to frame_begin: no frames).")
      .def_readonly("seconds", &StepRecord::seconds, "The step's wall time in seconds.")
      .def_property_readonly("error",
                             [](const StepRecord& s) -> std::optional<std::pair<std::string, std::string>> {
                               if (!s.error) return std::nullopt;
                               return std::pair{std::string(to_string(s.error->code)), s.error->message};
                             },
                             "(code, message) when the step failed, else None")
      .def_readonly("end_state", &StepRecord::end_state,
                    "Environment.state() when the step ended (a SceneState), or None when the world has no "
                    "privileged state.")
      .def_readonly("end_effector", &StepRecord::end_effector, "The gripper's pose and opening when the step ended.")
      .def("__repr__", [](const StepRecord& s) {
        return "StepRecord(" + std::to_string(s.step_index) + ", " + repr_of(s.instruction) +
               (s.error ? ", error=" + std::string(to_string(s.error->code)) : std::string()) + ")";
      });

  auto to_rollout_state = [](const Rollout& r) {
    py::list frames;
    for (const auto& f : r.frames) frames.append(py::cast(f));
    return py::make_tuple(to_json(r), frames);
  };
  py::class_<Rollout>(m, "Rollout", "One execution of a skill: success, the steps, the trajectory and the frames.")
      .def(py::init<>())
      .def_readwrite("success", &Rollout::success, "Whether the task's goal held at the end.")
      .def_readwrite("seed", &Rollout::seed,
                     "The environment seed (the stochastic factor xi, a non-negative int) given to reset.")
      .def_readwrite("trajectory", &Rollout::trajectory,
                     "Everything sent to Environment.follow, in order (a Trajectory).")
      // Lists of copies: a reference into the vector would dangle once it grows.
      .def_property_readonly("steps", [](const Rollout& r) { return r.steps; },
                             "One StepRecord per plan step run, in order (a list of copies).")
      .def_property("frames", [](const Rollout& r) { return r.frames; },
                    [](Rollout& r, std::vector<Frame> f) { r.frames = std::move(f); }, "A copy of the frames (a list).")
      .def("add_frame", [](Rollout& r, const Frame& f) { r.frames.push_back(f); }, py::arg("frame"),
           "Appends a copy of the Frame to the rollout's frames. Returns None.")
      .def_property_readonly("errors",
                             [](const Rollout& r) {
                               std::vector<std::pair<std::string, std::string>> e;
                               for (const auto& x : r.errors) e.emplace_back(std::string(to_string(x.code)), x.message);
                               return e;
                             },
                             "Every error met, in order, as (code, message) tuples; code is an ErrorCode name (e.g.\n"
                             "'no_path').")
      .def_property_readonly("model_calls", &Rollout::model_calls,
                             "Model calls made during the rollout over every phase, failed ones included (0 for a "
                             "pure replay).")
      .def_readonly("timings", &Rollout::timings,
                    "Seconds spent by phase ('execute', 'optimise', 'motion', ...), a dict copy.")
      .def("to_json", [](const Rollout& r) { return to_json(r); }, "JSON without the pixels (docs/schema.md).")
      .def_static("from_json", [](const std::string& s) { return unwrap(rollout_from_json(s)); }, py::arg("text"))
      .def("__eq__", [](const Rollout& a, const Rollout& b) { return to_json(a) == to_json(b) && a.frames.size() == b.frames.size(); })
      .def("__repr__", [](const Rollout& r) {
        return std::string("Rollout(success=") + (r.success ? "True" : "False") + ", " + std::to_string(r.steps.size()) +
               " steps, " + std::to_string(r.frames.size()) + " frames)";
      })
      .def(py::pickle(to_rollout_state, [](const py::tuple& t) {
        Rollout r = unwrap(rollout_from_json(t[0].cast<std::string>()));
        for (auto f : t[1]) r.frames.push_back(f.cast<Frame>());
        return r;
      }));

  // ---- model calls ----
  py::class_<Image>(m, "Image", "An encoded image in a chat message (PNG or JPEG bytes).")
      .def(py::init([](py::bytes data, std::string mime) {
             Image i;
             const std::string s = data;
             i.bytes.assign(s.begin(), s.end());
             i.mime_type = std::move(mime);
             return i;
           }),
           py::arg("data"), py::arg("mime_type") = "image/png")
      .def_readwrite("mime_type", &Image::mime_type, "'image/png' or 'image/jpeg'.")
      .def_property_readonly("data", [](const Image& i) {
        return py::bytes(reinterpret_cast<const char*>(i.bytes.data()), i.bytes.size());
      }, "The encoded image file (bytes, a copy).");
  py::class_<ChatMessage>(m, "ChatMessage", "role ('system', 'user', 'assistant'), content, images.")
      .def(py::init([](std::string role, std::string content, std::vector<Image> images) {
             return ChatMessage{std::move(role), std::move(content), std::move(images)};
           }),
           py::arg("role"), py::arg("content"), py::arg("images") = std::vector<Image>{})
      .def_readwrite("role", &ChatMessage::role, "'system', 'user' or 'assistant'.")
      .def_readwrite("content", &ChatMessage::content, "The message's text.")
      .def_property("images", [](const ChatMessage& c) { return c.images; },
                    [](ChatMessage& c, std::vector<Image> i) { c.images = std::move(i); },
                    "Images attached to the message (a list of Image copies; assign a list to replace them).")
      .def("__repr__", [](const ChatMessage& c) { return "ChatMessage(" + repr_of(c.role) + ", " + std::to_string(c.content.size()) + " chars)"; });
  py::class_<ChatRequest>(m, "ChatRequest", "One chat call as the library makes it.")
      .def(py::init<>())
      .def_property("messages", [](const ChatRequest& r) { return r.messages; },
                    [](ChatRequest& r, std::vector<ChatMessage> messages) { r.messages = std::move(messages); },
                    "The conversation, a list of ChatMessage (copies; assign a list to replace it); must not be empty.")
      .def_readwrite("model", &ChatRequest::model, "The model to ask; '' = the implementation's configured model.")
      .def_readwrite("temperature", &ChatRequest::temperature,
                     "The sampling temperature, a finite number (0 = the most deterministic; always sent).")
      .def_readwrite("max_tokens", &ChatRequest::max_tokens,
                     "The most tokens the reply may have, >= 1 (default 512).")
      .def_readwrite("seed", &ChatRequest::seed, "The sampling seed (a non-negative int), or None.")
      .def_readwrite("stop", &ChatRequest::stop, "Stop sequences, a list of str (a copy).")
      .def_readwrite("phase", &ChatRequest::phase, "The accounting label: 'plan', 'composer', 'reflect', ...")
      .def_property_readonly("response_schema",
                             [](const ChatRequest& r) -> std::optional<std::string> {
                               if (!r.response_format) return std::nullopt;
                               return r.response_format->schema_json;
                             },
                             "The JSON schema the reply must follow, if any (JSON text).")
      .def("__repr__", [](const ChatRequest& r) {
        return "ChatRequest(phase=" + repr_of(r.phase) + ", " + std::to_string(r.messages.size()) + " messages)";
      });
  py::class_<Completion>(m, "Completion", "A model's reply: text, model, finish reason, token counts.")
      .def(py::init([](std::string text, std::string model, long long prompt_tokens, long long completion_tokens) {
             Completion c;
             c.text = std::move(text);
             c.model = std::move(model);
             c.finish_reason = "stop";
             c.prompt_tokens = prompt_tokens;
             c.completion_tokens = completion_tokens;
             return c;
           }),
           py::arg("text"), py::arg("model") = "", py::arg("prompt_tokens") = 0, py::arg("completion_tokens") = 0)
      .def_readwrite("text", &Completion::text, "The reply's text.")
      .def_readwrite("model", &Completion::model,
                     "The model that answered, as the server names it ('' if not reported).")
      .def_readwrite("finish_reason", &Completion::finish_reason,
                     "Why generation ended, as the server says: 'stop', 'length', ...")
      .def_readwrite("prompt_tokens", &Completion::prompt_tokens,
                     "Prompt tokens, as reported by the server (0 if not reported).")
      .def_readwrite("completion_tokens", &Completion::completion_tokens,
                     "Completion tokens, as reported by the server (0 if not reported).")
      .def("__repr__", [](const Completion& c) { return "Completion(" + repr_of(c.text.substr(0, 60)) + ")"; });
  py::class_<ModelUsage>(m, "ModelUsage", "Model calls, tokens and seconds spent.")
      .def_readonly("calls", &ModelUsage::calls,
                    "Logical model calls (one per LanguageModel.complete), failed ones included.")
      .def_readonly("failed", &ModelUsage::failed, "Of calls, those that returned an error.")
      .def_readonly("prompt_tokens", &ModelUsage::prompt_tokens,
                    "Prompt tokens over the calls, as the server reported them.")
      .def_readonly("completion_tokens", &ModelUsage::completion_tokens,
                    "Completion tokens over the calls, as the server reported them.")
      .def_readonly("seconds", &ModelUsage::seconds, "Wall time spent in the calls, in seconds.")
      .def("__repr__", [](const ModelUsage& u) { return "ModelUsage(calls=" + std::to_string(u.calls) + ")"; });
}

}  // namespace vireskill::python
