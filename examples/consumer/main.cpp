// Links against an installed vireskill (the library alone, no components)
// and exercises the public API: store a skill in an in-memory SQLite skill
// store, round-trip it through JSON, print what happened.
#include <cstdio>
#include <vireskill/vireskill.hpp>

int main() {
  using namespace vireskill;
  if (version_number() != VIRESKILL_VERSION_NUMBER) {
    std::fprintf(stderr, "header version %d != library version %d\n", VIRESKILL_VERSION_NUMBER, version_number());
    return 1;
  }
  auto opened = SqliteSkillStore::open({.path = ":memory:"});
  if (!opened) {
    std::fprintf(stderr, "%s\n", opened.error().describe().c_str());
    return 1;
  }
  SkillStore& store = **opened;
  Skill skill;
  skill.task_id = "consumer/red_on_blue";
  skill.task_description = "put the red block on the blue block";
  skill.plan.steps = {{"grasp the red block"}, {"move to 5cm on top of the blue block"}, {"open gripper"}};
  auto stored = store.put(skill, 1);
  if (!stored) {
    std::fprintf(stderr, "%s\n", stored.error().describe().c_str());
    return 1;
  }
  auto back = skill_from_json(to_json(skill));
  if (!back || !(*back == skill)) {
    std::fprintf(stderr, "JSON round trip failed\n");
    return 1;
  }
  std::printf("vireskill %s: stored %s version %d (%s)\n", version_string(), skill.task_id.c_str(), stored->version,
              stored->content_hash.c_str());
  return 0;
}
