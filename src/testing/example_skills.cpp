#include "vireskill/testing/example_skills.hpp"

namespace vireskill::testing {
namespace {
std::string variable(std::string name) {
  for (char& c : name)
    if (c == ' ') c = '_';
  return name;
}
}  // namespace

std::string detect_program(const std::string& name) {
  const std::string v = variable(name);
  return v + " = detect('" + name + "')\nret_val = " + v + "\n";
}

Skill pick_and_place_skill(const PickAndPlace& p) {
  Skill s;
  s.task_id = p.task_id;
  s.task_description = p.description;
  const std::string grasp = "grasp the " + p.item;
  const std::string h = std::to_string(p.height_cm);
  const std::string move = "move to " + h + "cm on top of the " + p.target;
  s.plan.steps = {{grasp}, {"back to default pose"}, {move}, {"open gripper"}};
  if (p.reset_at_end) s.plan.steps.push_back({"back to default pose"});
  s.provenance.planner = "hand-written";

  const std::string at_item = "a point at the center of the " + p.item;
  const std::string hold_item = "open everywhere except 1cm around the " + p.item;
  const std::string above_target = "a point " + h + "cm above the " + p.target;
  const std::string item_var = variable(p.item), target_var = variable(p.target);
  auto& c = s.code;
  c[{LmpKind::composer, grasp}] = "movable = parse_query_obj('gripper')\n"
                                  "affordance_map = get_affordance_map('" + at_item + "')\n"
                                  "gripper_map = get_gripper_map('" + hold_item + "')\n"
                                  "execute(movable, affordance_map=affordance_map, gripper_map=gripper_map)\n";
  c[{LmpKind::composer, "back to default pose"}] = "reset_to_default_pose()\n";
  c[{LmpKind::composer, move}] = "movable = parse_query_obj('gripper')\n"
                                 "affordance_map = get_affordance_map('" + above_target + "')\n"
                                 "execute(movable, affordance_map=affordance_map)\n";
  c[{LmpKind::composer, "open gripper"}] = "movable = parse_query_obj('gripper')\n"
                                           "gripper_map = get_gripper_map('open everywhere')\n"
                                           "execute(movable, gripper_map=gripper_map)\n";
  for (const auto& n : {std::string("gripper"), p.item, p.target}) c[{LmpKind::parse_query_obj, n}] = detect_program(n);
  c[{LmpKind::affordance, at_item}] = "affordance_map = get_empty_affordance_map()\n" + item_var +
                                      " = parse_query_obj('" + p.item + "')\n"
                                      "x, y, z = " + item_var + ".position\n"
                                      "affordance_map[x, y, z] = 1\n"
                                      "ret_val = affordance_map\n";
  c[{LmpKind::gripper, hold_item}] = "gripper_map = get_empty_gripper_map()\n"
                                     "gripper_map[:, :, :] = 1\n" + item_var +
                                     " = parse_query_obj('" + p.item + "')\n"
                                     "set_voxel_by_radius(gripper_map, " + item_var + ".position, radius_cm=1, value=0)\n"
                                     "ret_val = gripper_map\n";
  c[{LmpKind::affordance, above_target}] = "affordance_map = get_empty_affordance_map()\n" + target_var +
                                           " = parse_query_obj('" + p.target + "')\n"
                                           "(min_x, min_y, min_z), (max_x, max_y, max_z) = " + target_var + ".aabb\n"
                                           "center_x, center_y, center_z = " + target_var + ".position\n"
                                           "z = max_z + cm2index(" + h + ", 'z')\n"
                                           "affordance_map[center_x, center_y, z] = 1\n"
                                           "ret_val = affordance_map\n";
  c[{LmpKind::gripper, "open everywhere"}] = "gripper_map = get_empty_gripper_map()\n"
                                             "gripper_map[:, :, :] = 1\n"
                                             "ret_val = gripper_map\n";
  return s;
}

}  // namespace vireskill::testing
