#include "vireskill/reflect/chunking.hpp"

#include "vireskill/core/plan_line.hpp"

#include <algorithm>
#include <map>
#include <string>

namespace vireskill::reflect {

bool is_release_step(const Step& step) {
  return parse_plan_line(step.instruction).kind == PlanLine::Kind::release;
}

std::vector<Chunk> split_into_chunks(const Plan& plan, const std::vector<StepRecord>& records) {
  std::map<int, const StepRecord*> by_step;
  for (const auto& r : records) by_step[r.step_index] = &r;

  std::vector<Chunk> chunks;
  const int n = static_cast<int>(plan.steps.size());
  int first = 0;
  for (int i = 0; i < n; ++i) {
    const auto rec = by_step.find(i);
    const bool release = rec != by_step.end() && rec->second->gripper_action != GripperAction::none
                             ? rec->second->gripper_action == GripperAction::open
                             : is_release_step(plan.steps[static_cast<std::size_t>(i)]);
    if (!release && i != n - 1) continue;
    Chunk c;
    c.index = static_cast<int>(chunks.size());
    c.first_step = first;
    c.last_step = i;
    bool any = false;
    for (int s = first; s <= i; ++s) {
      auto it = by_step.find(s);
      if (it == by_step.end()) continue;
      if (!any) c.frame_begin = it->second->frame_begin;
      c.frame_end = std::max(it->second->frame_end, any ? c.frame_end : it->second->frame_end);
      any = true;
    }
    if (!any) {
      // Not executed: an empty range positioned after the previous chunk.
      c.frame_begin = c.frame_end = chunks.empty() ? 0 : chunks.back().frame_end;
    }
    c.executed = any;
    chunks.push_back(c);
    first = i + 1;
  }
  return chunks;
}

int chunk_of_step(const std::vector<Chunk>& chunks, int step) {
  for (const auto& c : chunks)
    if (step >= c.first_step && step <= c.last_step) return c.index;
  return -1;
}

std::vector<int> sample_frames(int begin, int end, int count) {
  std::vector<int> out;
  if (count <= 0 || end <= begin) return out;
  const int n = end - begin;
  if (n <= count) {
    for (int i = begin; i < end; ++i) out.push_back(i);
    return out;
  }
  if (count == 1) return {begin + (n - 1) / 2};
  for (int i = 0; i < count; ++i) {
    const double x = begin + static_cast<double>(i) * (n - 1) / (count - 1);
    out.push_back(static_cast<int>(x + 0.5));
  }
  return out;
}

}  // namespace vireskill::reflect
