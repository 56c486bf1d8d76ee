#pragma once
// VideoReflector: the paper's hierarchical video reflection (ViReSkill).
//
// 1. A rollout that ended on an error (code_error, cache_miss, no_path,
//    envelope_violation, ...) gives a Diagnosis of that kind at once, exactly
//    as StateReflector does; no model is called.
// 2. The plan and the video are split into chunks at each release step
//    (split_into_chunks over the rollout's step records).
// 3. Each chunk's plan lines and their composer programs (Skill::code, else
//    Rollout::generated_code) are summarised into one sentence by the LLM
//    (phase "summarise"). Summaries are cached per skill content hash and
//    chunk: diagnosing the same skill again makes no summarise call.
// 4. The VLM gets the numbered summaries and the whole video uniformly
//    down-sampled to `frames` frames (PNG, at most image_width x
//    image_height) and answers, with a JSON schema,
//    {"first_failing_chunk": int (-1 = every chunk succeeded), "reason": str}
//    (phase "reflect_video").
// 5. For a failing chunk the VLM gets that chunk's code, up to `chunk_frames`
//    of its frames, and the sizes and positions of the objects its lines name
//    as perception sees them before the chunk and after each of its steps
//    (boxes from the frames' depth and instance masks, reflect/perception.hpp;
//    never the simulator's privileged state) and answers {"explanation": str,
//    "cause": FailureCause name, "failing_step": index within the chunk
//    (optional)} (phase "reflect_chunk") -> execution_failure. The perceived
//    objects fill Diagnosis::objects; the chunk's summary is
//    Diagnosis::expected and the video check's reason Diagnosis::observed.
//    evidence_frames are the frames shown in this step.
// 6. When every chunk succeeded but the task failed, the LLM checks the
//    plan's logic {"explanation": str, "failing_step": plan step or -1}
//    (phase "reflect_logic") -> logic_error with cause goal_unmet;
//    evidence_frames are the frames shown in step 4.
//
// A reply that is not JSON, lacks a field or names a chunk / step out of
// range is asked again once (the model is told what was wrong); a second bad
// reply is a bad_response error. Model errors are returned as they are.
// A rollout without frames is `unsupported` (there is no video to watch).
// Reflection::usage holds the calls of each phase.
//
// Threading: diagnose() may be called from several threads at once (the
// cache is locked; the models must be thread-safe, as LanguageModel requires).
// Two threads diagnosing the same new skill at once may both summarise it.

#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "vireskill/core/language_model.hpp"
#include "vireskill/core/reflector.hpp"
#include "vireskill/reflect/chunking.hpp"
#include "vireskill/reflect/perception.hpp"

namespace vireskill::reflect {

struct VideoReflectorOptions {
  int frames = 30;          ///< frames of the whole video shown in the chunk check
  int chunk_frames = 16;    ///< frames of the failing chunk shown in its explanation
  int image_width = 256;    ///< frames larger than this are shrunk (aspect kept)
  int image_height = 256;
  std::string llm_model;    ///< ChatRequest::model for the LLM ("" = its configured model)
  std::string vlm_model;    ///< ChatRequest::model for the VLM ("" = its configured model)
  int max_tokens = 512;     ///< per answer (summaries: 128)
  std::size_t summary_cache_capacity = 4096;  ///< chunk summaries kept (oldest dropped first)
  PerceptionNoise noise;    ///< of the perception behind the object properties
};

class VIRESKILL_EXPORT VideoReflector final : public Reflector {
 public:
  /// `llm` summarises chunks and checks the plan's logic; `vlm` watches the
  /// frames. They may be the same model. invalid_argument for a null model
  /// or a non-positive option.
  [[nodiscard]] static Result<std::unique_ptr<VideoReflector>> create(std::shared_ptr<LanguageModel> llm,
                                                                     std::shared_ptr<LanguageModel> vlm,
                                                                     VideoReflectorOptions options = {});
  ~VideoReflector() override;
  [[nodiscard]] std::string name() const override { return "video"; }
  /// The video (object properties also read depth and masks when the frames have them).
  [[nodiscard]] ReflectorNeeds needs() const override { return {true, false, false}; }
  [[nodiscard]] const VideoReflectorOptions& options() const { return options_; }
  /// Chunk summaries currently cached.
  [[nodiscard]] std::size_t cached_summaries() const;

 protected:
  Result<Reflection> do_diagnose(const Task& task, const Skill& skill, const Rollout& rollout, const CallControl& control) override;

 private:
  VideoReflector(std::shared_ptr<LanguageModel> llm, std::shared_ptr<LanguageModel> vlm, VideoReflectorOptions options);
  /// Phase 2: one sentence per chunk, from the cache or the LLM (its calls
  /// are made by `ask`, which carries the diagnosis's control and usage).
  Result<std::vector<std::string>> summarise(
      const Skill& skill, const Rollout& rollout, const std::vector<Chunk>& chunks,
      const std::function<Result<std::string>(const std::string& chunk_code)>& ask);
  std::shared_ptr<LanguageModel> llm_;
  std::shared_ptr<LanguageModel> vlm_;
  VideoReflectorOptions options_;
  struct SummaryCache;  // chunk summaries by content, under a lock
  std::unique_ptr<SummaryCache> cache_;
};

}  // namespace vireskill::reflect
