// Renders the MuJoCo tabletop world: one frame of a scene and a short PNG clip
// of a hand-written pick-and-place, for the docs.
//
//   example_sim_render [output_dir] [task_id]
//
// Writes <output_dir>/sim_<name>_front.png, sim_<name>_overhead.png and
// sim_<name>_clip_NN.png (every third recorded frame).
#include <cmath>
#include <cstdio>
#include <string>

#include "vireskill/sim/mujoco_environment.hpp"

using namespace vireskill;
using namespace vireskill::sim;

namespace {

Waypoint at(const Eigen::Vector3d& p, double gripper, double speed = 1.0) {
  Waypoint w;
  w.pose.position = p;
  w.gripper = gripper;
  w.speed_scale = speed;
  return w;
}

int fail(const Error& e) {
  std::fprintf(stderr, "error: %s\n", e.describe().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string out = argc > 1 ? argv[1] : ".";
  const std::string task_id = argc > 2 ? argv[2] : "object/red_block_in_basket";
  MujocoEnvironmentOptions options;
  options.frame_rate_hz = 10.0;
  auto created = MujocoEnvironment::create(options);
  if (!created) return fail(created.error());
  auto& env = **created;
  Task task;
  task.id = task_id;
  auto info = env.reset(task, 0);
  if (!info) return fail(info.error());
  std::string stem = task_id;
  for (auto& c : stem)
    if (c == '/') c = '_';

  for (const char* camera : {"front", "overhead"}) {
    auto view = env.render(camera);
    if (!view) return fail(view.error());
    const std::string path = out + "/sim_" + stem + "_" + camera + ".png";
    if (auto r = write_png(path, view->color); !r) return fail(r.error());
    std::printf("wrote %s\n", path.c_str());
  }

  // A pick-and-place of the first object into (or onto) the first container,
  // from privileged state: the kind of program a planner would produce.
  const auto state = env.state();
  const auto names = env.object_names();
  if (state && names.size() >= 2) {
    const auto* container = state->find(names[0]);
    const auto* item = state->find(names[1]);
    const Eigen::Vector3d c = item->aabb.center();
    const Eigen::Vector3d d = container->aabb.center();
    const double grasp_z = std::max(c.z(), item->aabb.min.z() + 0.024);
    const double drop_z = container->aabb.min.z() + 0.03 + (grasp_z - item->aabb.min.z());
    Trajectory pick;
    pick.waypoints = {at({c.x(), c.y(), 0.25}, 1), at({c.x(), c.y(), grasp_z}, 1, 0.6), at({c.x(), c.y(), grasp_z}, 0),
                      at({c.x(), c.y(), 0.25}, 0, 0.6)};
    Trajectory place;
    place.waypoints = {at({d.x(), d.y(), 0.25}, 0), at({d.x(), d.y(), drop_z}, 0, 0.5), at({d.x(), d.y(), drop_z}, 1),
                       at({d.x(), d.y(), 0.25}, 1)};
    if (auto r = env.follow(pick, 0); !r) return fail(r.error());
    if (auto r = env.follow(place, 1); !r) return fail(r.error());
    std::printf("task '%s': success = %s after %.1f s simulated, %zu frames\n", task_id.c_str(),
                env.success() ? "yes" : "no", env.sim_time(), env.frame_count());
  }
  const auto frames = env.frames();
  int written = 0;
  for (std::size_t i = 0; i < frames.size(); i += 3) {
    char name[64];
    std::snprintf(name, sizeof(name), "_clip_%02d.png", written++);
    if (auto r = write_png(out + "/sim_" + stem + name, frames[i]); !r) return fail(r.error());
  }
  std::printf("wrote %d clip frames\n", written);
  return 0;
}
