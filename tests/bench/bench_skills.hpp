#pragma once
// Skills as a trained memory looks: plans of 4-12 lines drawn from templated
// manipulation sentences (8 colours x 12 objects x 8 places). Shared by the
// memory benchmarks (bench_memory, bench_postgres).
#include <random>
#include <string>
#include <vector>

#include "vireskill/core/plan.hpp"

namespace vireskill::bench {

inline const std::vector<std::string> kColours = {"red", "blue", "green", "yellow", "black", "white", "orange", "purple"};
inline const std::vector<std::string> kObjects = {"cup",   "bowl", "block", "plate",  "sponge", "mug",
                                           "can",   "box",  "bottle", "spoon", "apple",  "banana"};
inline const std::vector<std::string> kPlaces = {"basket", "drawer", "tray", "shelf", "sink", "bin", "cabinet", "stove"};

// unique_descriptions: append the task number, so no two descriptions are
// equal (the worst case for the description index).
inline Skill realistic_skill(std::mt19937& rng, int i, bool unique_descriptions) {
  auto pick = [&](const std::vector<std::string>& v) -> const std::string& { return v[rng() % v.size()]; };
  const std::string obj = pick(kColours) + " " + pick(kObjects);
  const std::string other = pick(kColours) + " " + pick(kObjects);
  const std::string place = pick(kPlaces);
  Skill s;
  s.task_id = "bench/" + std::to_string(i);
  s.task_description = (rng() % 2 ? "put the " + obj + " in the " + place : "stack the " + obj + " on the " + other);
  if (unique_descriptions) s.task_description += " variant " + std::to_string(i);
  const std::vector<std::string> templates = {
      "grasp the " + obj,
      "move the " + obj + " above the " + place,
      "open gripper",
      "close gripper",
      "lift the " + obj + " by " + std::to_string(5 + rng() % 4 * 5) + " cm",
      "open the " + place,
      "close the " + place,
      "move to the left of the " + other,
      "rotate the " + obj + " by 90 degrees",
      "place the " + obj + " on the " + other,
      "push the " + other + " away",
      "move back to the home pose"};
  const int n = 4 + static_cast<int>(rng() % 9);  // 4..12 lines
  for (int k = 0; k < n; ++k) {
    const std::string& line = templates[rng() % templates.size()];
    s.plan.steps.push_back({line});
    s.code[{LmpKind::composer, line}] = "composer('" + line + "')";
  }
  s.provenance.strategy = "vireskill";
  return s;
}

}  // namespace vireskill::bench
