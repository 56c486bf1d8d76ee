#pragma once
// Chunking of a plan and its video, shared by every reflector (the paper's
// hierarchical reflection step 1): a chunk ends at each "open gripper" step,
// so each chunk is one grasp-move-release unit. Frame ranges come from the
// rollout's step records.

#include <vector>

#include "vireskill/core/plan.hpp"
#include "vireskill/core/rollout.hpp"
#include "vireskill/export.hpp"

namespace vireskill::reflect {

struct Chunk {
  int index = 0;
  int first_step = 0;   ///< inclusive
  int last_step = 0;    ///< inclusive: the "open gripper" step, or the plan's last step
  int frame_begin = 0;  ///< first frame of the chunk's executed steps
  int frame_end = 0;    ///< one past the last; frame_begin == frame_end if none ran
  bool executed = false;  ///< at least one of its steps has a record in the rollout
};

/// True for plan lines that release the gripper ("open gripper", "release the cup").
[[nodiscard]] VIRESKILL_EXPORT bool is_release_step(const Step& step);

/// Splits the plan at each release step. A step record's gripper_action
/// (when the rollout has one) takes precedence over the line's text. A plan
/// with no release step is one chunk. An empty plan has no chunks.
[[nodiscard]] VIRESKILL_EXPORT std::vector<Chunk> split_into_chunks(const Plan& plan,
                                                                    const std::vector<StepRecord>& records);

/// The chunk containing plan step `step`, or -1.
[[nodiscard]] VIRESKILL_EXPORT int chunk_of_step(const std::vector<Chunk>& chunks, int step);

/// Uniformly down-samples frame indices in [begin, end) to at most `count`:
/// all of them when there are no more than `count`; otherwise `count`
/// indices spread evenly from begin to end-1 inclusive (rounded to nearest).
[[nodiscard]] VIRESKILL_EXPORT std::vector<int> sample_frames(int begin, int end, int count);

}  // namespace vireskill::reflect
