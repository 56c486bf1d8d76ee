// VideoReflector (see video_reflector.hpp).

#include "vireskill/reflect/video_reflector.hpp"

#include <algorithm>
#include <deque>
#include <mutex>
#include <unordered_map>
#include <set>

#include "reflect/reflect_support.hpp"
#include "reflect/reflector_prompts.hpp"
#include "reflect/sight.hpp"
#include "vireskill/core/plan_line.hpp"
#include "vireskill/reflect/chunking.hpp"
#include "vireskill/reflect/prompting.hpp"

namespace vireskill::reflect {
namespace {

using detail::json;

std::string steps_range(const Chunk& c) {
  return c.first_step == c.last_step ? "plan step " + std::to_string(c.first_step)
                                     : "plan steps " + std::to_string(c.first_step) + "-" + std::to_string(c.last_step);
}

/// The composer program of a plan line: the skill's cached code, else the code generated during the rollout.
const std::string* composer_code(const Skill& skill, const Rollout& rollout, const std::string& line) {
  if (const std::string* c = skill.find_code(LmpKind::composer, line)) return c;
  auto it = rollout.generated_code.find(LmpKey{LmpKind::composer, line});
  return it == rollout.generated_code.end() ? nullptr : &it->second;
}

/// The chunk's lines, indexed within the chunk, each with its composer code.
std::string chunk_code(const Skill& skill, const Rollout& rollout, const Chunk& c) {
  std::string out;
  for (int s = c.first_step; s <= c.last_step; ++s) {
    const std::string& line = skill.plan.steps[static_cast<std::size_t>(s)].instruction;
    out += "[" + std::to_string(s - c.first_step) + "] " + line + " (plan step " + std::to_string(s) + ")\n";
    if (const std::string* code = composer_code(skill, rollout, line)) {
      out += "```python\n" + *code;
      if (!code->empty() && code->back() != '\n') out += "\n";
      out += "```\n";
    } else {
      out += "(no composer code recorded)\n";
    }
  }
  return out;
}

/// One line of text: whitespace runs become single spaces; surrounding quotes go.
std::string one_line(const std::string& text) {
  std::string out;
  bool space = false;
  for (char ch : text) {
    if (ch == '\n' || ch == '\r' || ch == '\t' || ch == ' ') {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += ch;
  }
  if (out.size() >= 2 && out.front() == '"' && out.back() == '"') out = out.substr(1, out.size() - 2);
  return out;
}

/// The chunk that was executing when video frame `f` was taken, or -1.
int chunk_of_frame(const std::vector<Chunk>& chunks, const Rollout& rollout, int f) {
  for (const auto& c : chunks)
    if (c.executed && f >= c.frame_begin && f < c.frame_end) return c.index;
  return chunk_of_step(chunks, rollout.frames[static_cast<std::size_t>(f)].step_index);
}

struct ObjectProperties {
  std::string text;                    ///< "" when no frame of the chunk carries perception
  std::vector<ObjectProperty> objects;  ///< as perceived at the chunk's last perceived step
};

/// The objects the chunk's lines name, with sizes and positions as perceived
/// before the chunk and after each of its executed steps.
ObjectProperties object_properties(const Skill& skill, const Rollout& rollout, const Chunk& c, detail::Sight& sight) {
  std::vector<std::pair<std::string, SceneState>> states;
  auto add_state = [&](std::string label, const StepRecord& r) {
    const PerceivedScene seen = sight.ending(r.frame_begin, r.frame_end);
    if (seen.frame >= 0) states.emplace_back(std::move(label), detail::perceived_state(seen, r.end_effector));
  };
  if (const StepRecord* before = detail::record_of(rollout, c.first_step - 1)) add_state("Before the chunk", *before);
  else if (PerceivedScene start = sight.starting(); start.frame >= 0)
    states.emplace_back("Before the chunk", detail::perceived_state(start, std::nullopt));
  for (int s = c.first_step; s <= c.last_step; ++s)
    if (const StepRecord* r = detail::record_of(rollout, s))
      add_state("After [" + std::to_string(s - c.first_step) + "] " + skill.plan.steps[static_cast<std::size_t>(s)].instruction, *r);
  if (states.empty()) return {};

  std::vector<std::string> names;
  for (const auto& [label, st] : states)
    for (const auto& o : st.objects)
      if (std::find(names.begin(), names.end(), o.name) == names.end()) names.push_back(o.name);
  std::vector<std::string> related;
  auto add = [&](const std::string& phrase) {
    if (phrase.empty()) return;
    if (auto n = resolve_object(phrase, names); n && std::find(related.begin(), related.end(), *n) == related.end())
      related.push_back(*n);
  };
  for (int s = c.first_step; s <= c.last_step; ++s) {
    const PlanLine line = parse_plan_line(skill.plan.steps[static_cast<std::size_t>(s)].instruction);
    add(line.object);
    add(line.target);
  }
  if (related.empty()) related = names;  // nothing named: the whole (small) scene

  ObjectProperties out;
  out.text = "Objects involved (as the camera sees them: boxes of their visible surfaces; metres, x from back to front, "
             "y from left to right, z up):\n";
  for (const auto& [label, st] : states) {
    out.text += label + ": ";
    bool first = true;
    for (const auto& n : related) {
      const auto* o = st.find(n);
      if (!o) continue;
      out.text += (first ? "" : "; ") + detail::describe(*o);
      first = false;
    }
    out.text += std::string(first ? "" : "; ") + "the gripper seems to hold " + (st.held ? "the " + *st.held : "nothing") +
                " (from its opening).\n";
  }
  for (const auto& n : related)
    if (const auto* o = states.back().second.find(n)) out.objects.push_back({o->name, o->aabb});
  return out;
}

}  // namespace

/// Chunk summaries by content key, with their insertion order for eviction.
struct VideoReflector::SummaryCache {
  mutable std::mutex mutex;
  std::unordered_map<std::string, std::string> summaries;
  std::deque<std::string> order;
};

VideoReflector::VideoReflector(std::shared_ptr<LanguageModel> llm, std::shared_ptr<LanguageModel> vlm,
                               VideoReflectorOptions options)
    : llm_(std::move(llm)), vlm_(std::move(vlm)), options_(std::move(options)), cache_(std::make_unique<SummaryCache>()) {}
VideoReflector::~VideoReflector() = default;

Result<std::unique_ptr<VideoReflector>> VideoReflector::create(std::shared_ptr<LanguageModel> llm,
                                                               std::shared_ptr<LanguageModel> vlm,
                                                               VideoReflectorOptions options) {
  if (!llm || !vlm) return make_error(ErrorCode::invalid_argument, "VideoReflector needs an LLM and a VLM");
  if (options.frames < 1 || options.chunk_frames < 1 || options.image_width < 1 || options.image_height < 1 ||
      options.max_tokens < 1)
    return make_error(ErrorCode::invalid_argument,
                      "VideoReflectorOptions: frames, chunk_frames, image size and max_tokens must be positive");
  return std::unique_ptr<VideoReflector>(new VideoReflector(std::move(llm), std::move(vlm), std::move(options)));
}

std::size_t VideoReflector::cached_summaries() const {
  std::lock_guard lock(cache_->mutex);
  return cache_->summaries.size();
}

namespace {

/// One diagnosis: what every phase reads, and the two prompt helpers.
struct Session {
  const Task& task;
  const Skill& skill;
  const Rollout& rollout;
  const CallControl& control;
  const VideoReflectorOptions& options;
  std::vector<Chunk> chunks;
  std::string task_line;
  Reflection out;

  Result<std::vector<Image>> images_of(const std::vector<int>& frames) const {
    std::vector<Image> images;
    for (int f : frames) {
      auto img = prompt_image(rollout.frames[static_cast<std::size_t>(f)], options.image_width, options.image_height);
      if (!img) return make_error(img.error().code, "frame " + std::to_string(f) + ": " + img.error().message);
      images.push_back(std::move(*img));
    }
    return images;
  }
  ChatRequest request(std::string_view system, std::string user, std::vector<Image> images, const std::string& model,
                      std::string phase, std::string schema_name = {}, std::string schema = {}) const {
    ChatRequest r;
    r.messages.push_back(ChatMessage{"system", std::string(system), {}});
    r.messages.push_back(ChatMessage{"user", std::move(user), std::move(images)});
    r.model = model;
    r.max_tokens = options.max_tokens;
    r.phase = std::move(phase);
    r.control = control;
    if (!schema.empty()) r.response_format = ResponseSchema{std::move(schema_name), std::move(schema)};
    return r;
  }
};

}  // namespace

Result<std::vector<std::string>> VideoReflector::summarise(
    const Skill& skill, const Rollout& rollout, const std::vector<Chunk>& chunks,
    const std::function<Result<std::string>(const std::string& chunk_code)>& ask) {
  // Cached per skill content, chunk and code: diagnosing the same skill again asks nothing.
  const std::string hash = skill.content_hash();
  std::vector<std::string> summaries;
  for (const auto& c : chunks) {
    const std::string code = chunk_code(skill, rollout, c);
    const std::string key = hash + '\x1f' + std::to_string(c.first_step) + '-' + std::to_string(c.last_step) + '\x1f' + code;
    {
      std::lock_guard lock(cache_->mutex);
      if (auto it = cache_->summaries.find(key); it != cache_->summaries.end()) {
        summaries.push_back(it->second);
        continue;
      }
    }
    auto answer = ask(code);
    if (!answer) return std::move(answer).error();
    summaries.push_back(one_line(*answer));
    std::lock_guard lock(cache_->mutex);
    if (cache_->summaries.emplace(key, summaries.back()).second) {
      cache_->order.push_back(key);
      while (cache_->order.size() > std::max<std::size_t>(options_.summary_cache_capacity, 1)) {
        cache_->summaries.erase(cache_->order.front());
        cache_->order.pop_front();
      }
    }
  }
  return summaries;
}

namespace {

struct Verdict {
  int failing_chunk = -1;  ///< -1: every chunk did what its summary says
  std::string reason;
  std::vector<int> video;  ///< the frames shown
};

/// Phase 3: the VLM watches the down-sampled video and names the first failing chunk.
Result<Verdict> watch_video(Session& s, LanguageModel& vlm, const std::string& summary_text) {
  Verdict v;
  const int total_frames = static_cast<int>(s.rollout.frames.size());
  v.video = sample_frames(0, total_frames, s.options.frames);
  auto video_images = s.images_of(v.video);
  if (!video_images) return std::move(video_images).error();
  std::string text = s.task_line + summary_text + "\nThe task was not completed. The " + std::to_string(v.video.size()) +
                     " images are frames of the execution video (" + std::to_string(total_frames) +
                     " frames in all), uniformly sampled, in time order:\n";
  for (std::size_t i = 0; i < v.video.size(); ++i) {
    const int c = chunk_of_frame(s.chunks, s.rollout, v.video[i]);
    text += "image " + std::to_string(i + 1) + ": video frame " + std::to_string(v.video[i]) +
            (c >= 0 ? ", chunk " + std::to_string(c) : std::string(", outside any chunk")) + "\n";
  }
  text += "\n" + std::string(prompts::kVideoQuestion);
  const int n_chunks = static_cast<int>(s.chunks.size());
  auto verdict = detail::ask_json(
      vlm,
      s.request(prompts::kVideoSystem, std::move(text), std::move(*video_images), s.options.vlm_model, "reflect_video",
                "video_check", prompts::video_schema()),
      [&](const json& j) -> std::optional<std::string> {
        if (auto bad = detail::require_int(j, "first_failing_chunk", -1, n_chunks - 1)) return bad;
        return detail::require_string(j, "reason");
      },
      s.out.usage);
  if (!verdict) return std::move(verdict).error();
  v.failing_chunk = detail::int_or(*verdict, "first_failing_chunk", -1);
  v.reason = (*verdict)["reason"].get<std::string>();
  return v;
}

/// Phase 4: the failing chunk's code, frames and objects -> a grounded explanation.
Result<void> explain_chunk(Session& s, LanguageModel& vlm, const Chunk& c, const std::string& summary,
                           const std::string& reason) {
  const auto [fb, fe] = detail::clamp_frames(s.rollout, c.frame_begin, c.frame_end);
  const std::vector<int> frames = sample_frames(fb, fe, s.options.chunk_frames);
  auto images = s.images_of(frames);
  if (!images) return std::move(images).error();
  std::string text = s.task_line + "Failing chunk [" + std::to_string(c.index) + "] (" + steps_range(c) + "): " + summary +
                     "\nWhat the video check saw: " + reason + "\n\nThe chunk's lines and the code that ran for each:\n" +
                     chunk_code(s.skill, s.rollout, c);
  detail::Sight sight(s.rollout, s.options.noise);
  ObjectProperties props = object_properties(s.skill, s.rollout, c, sight);
  if (!props.text.empty()) text += "\n" + props.text;
  if (frames.empty()) {
    text += "\nNo video frames were recorded for this chunk.\n";
  } else {
    text += "\nThe " + std::to_string(frames.size()) + " images are this chunk's frames in time order:";
    for (std::size_t i = 0; i < frames.size(); ++i)
      text += std::string(i ? "," : "") + " image " + std::to_string(i + 1) + " = video frame " + std::to_string(frames[i]);
    text += "\n";
  }
  text += "\n" + std::string(prompts::kChunkQuestion);
  const int chunk_len = c.last_step - c.first_step + 1;
  auto why = detail::ask_json(
      vlm,
      s.request(prompts::kChunkSystem, std::move(text), std::move(*images), s.options.vlm_model, "reflect_chunk",
                "chunk_explanation", prompts::chunk_schema()),
      [&](const json& j) -> std::optional<std::string> {
        if (auto bad = detail::require_string(j, "explanation")) return bad;
        if (auto bad = detail::require_cause(j, "cause")) return bad;
        return detail::require_int(j, "failing_step", 0, chunk_len - 1, /*optional=*/true);
      },
      s.out.usage);
  if (!why) return std::move(why).error();
  Diagnosis& d = s.out.diagnosis;
  d.kind = DiagnosisKind::execution_failure;
  d.chunk_index = c.index;
  const int in_chunk = detail::int_or(*why, "failing_step", -1);
  d.step_index = in_chunk >= 0 ? c.first_step + in_chunk : -1;
  d.explanation = (*why)["explanation"].get<std::string>();
  d.cause = detail::cause_or(*why, "cause", FailureCause::unknown);
  d.evidence_frames = frames;
  d.objects = std::move(props.objects);
  d.expected = summary;
  d.observed = reason;
  return ok();
}

/// Phase 5: every chunk succeeded but the task failed: the plan's logic is wrong.
Result<void> check_logic(Session& s, LanguageModel& llm, const std::string& summary_text,
                         const Verdict& verdict) {
  std::string text = s.task_line + "Plan:\n" + detail::plan_listing(s.skill.plan) + "\n" + summary_text +
                     "\nThe video check found that every chunk did what its summary says: " + verdict.reason + "\n\n" +
                     std::string(prompts::kLogicQuestion);
  auto logic = detail::ask_logic_check(llm,
                                       s.request(prompts::kLogicSystem, std::move(text), {}, s.options.llm_model,
                                                 "reflect_logic", "logic_check", prompts::logic_schema()),
                                       s.skill.plan, s.chunks, s.out.diagnosis, s.out.usage);
  if (!logic) return std::move(logic).error();
  s.out.diagnosis.evidence_frames = verdict.video;
  s.out.diagnosis.expected = s.task.description;
  s.out.diagnosis.observed = verdict.reason;
  return ok();
}

}  // namespace

Result<Reflection> VideoReflector::do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout,
                                              const CallControl& control) {
  if (skill.plan.steps.empty()) return make_error(ErrorCode::invalid_argument, "the skill's plan is empty");
  Session s{task, skill, rollout, control, options_, split_into_chunks(skill.plan, rollout.steps),
            "Task: " + task.description + "\n\n", {}};

  // 1. The rollout ended on an error: the error is the diagnosis.
  if (auto e = detail::terminal_error_diagnosis(skill, rollout, s.chunks, options_.chunk_frames)) {
    s.out.diagnosis = std::move(*e);
    return std::move(s.out);
  }
  if (rollout.frames.empty())
    return make_error(ErrorCode::unsupported, "VideoReflector needs the rollout's frames; this rollout has none");

  auto summaries = summarise(skill, rollout, s.chunks, [&](const std::string& code) {  // 2.
    ChatRequest r = s.request(prompts::kSummariseSystem, s.task_line + "Chunk:\n" + code, {}, options_.llm_model, "summarise");
    r.max_tokens = std::min(options_.max_tokens, 128);
    return detail::ask(
        *llm_, std::move(r),
        [](const std::string& reply) -> std::optional<std::string> {
          if (one_line(reply).empty()) return "the summary is empty";
          return std::nullopt;
        },
        s.out.usage);
  });
  if (!summaries) return std::move(summaries).error();
  std::string summary_text = "Chunk summaries:\n";
  for (const auto& c : s.chunks)
    summary_text += "[" + std::to_string(c.index) + "] (" + steps_range(c) + ") " +
                    (*summaries)[static_cast<std::size_t>(c.index)] + "\n";

  auto verdict = watch_video(s, *vlm_, summary_text);  // 3.
  if (!verdict) return std::move(verdict).error();
  if (verdict->failing_chunk >= 0) {  // 4.
    const Chunk& c = s.chunks[static_cast<std::size_t>(verdict->failing_chunk)];
    if (auto r = explain_chunk(s, *vlm_, c, (*summaries)[static_cast<std::size_t>(c.index)], verdict->reason); !r)
      return std::move(r).error();
    return std::move(s.out);
  }
  if (auto r = check_logic(s, *llm_, summary_text, *verdict); !r) return std::move(r).error();  // 5.
  return std::move(s.out);
}

}  // namespace vireskill::reflect
