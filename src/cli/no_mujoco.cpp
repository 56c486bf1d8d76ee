// The `vireskill` command when the library was built without MuJoCo.
#include <cstdio>

int main() {
  std::fprintf(stderr,
               "vireskill: this build has no MuJoCo world (libmujoco-dev was not found, or "
               "VIRESKILL_BUILD_MUJOCO=OFF), so the command line cannot run tasks.\n"
               "Install libmujoco-dev (scripts/setup does) and rebuild.\n");
  return 2;
}
