#pragma once
// One scripted reference solution per built-in task (tests only).

#include <map>

#include "scripted.hpp"

namespace vireskill::sim::scripted {

using Solution = std::function<bool(Script&)>;

inline const std::map<std::string, Solution>& solutions() {
  constexpr double kAcross = 1.5707963267948966;  // jaws closing along x
  static const std::map<std::string, Solution> all = {
      {"object/red_block_in_basket", [](Script& s) { return s.pick_and_place_in("red block", "basket"); }},
      {"object/green_can_in_basket", [](Script& s) { return s.pick_and_place_in("green can", "basket"); }},
      {"object/yellow_bottle_in_basket",
       [](Script& s) {
         // Grasp high enough that the palm clears the bottle's neck.
         const auto b = s.object("yellow bottle");
         if (!s.pick("yellow bottle", 0.3, b.aabb.max.z() - b.aabb.min.z() - 0.065)) return false;
         const auto basket = s.object("basket");
         return s.place("yellow bottle", basket.aabb.center().head<2>(), basket.aabb.min.z() + 0.03, 0.3);
       }},
      {"spatial/bowl_left_of_plate_on_plate", [](Script& s) { return s.pick_and_place_on("black bowl 1", "plate", 0.2, 0.0); }},
      {"spatial/bowl_in_front_of_plate_on_plate", [](Script& s) { return s.pick_and_place_on("black bowl 2", "plate", 0.2, 0.0); }},
      {"spatial/bowl_next_to_cup_on_plate", [=](Script& s) { return s.pick_and_place_on("black bowl 1", "plate", 0.2, kAcross); }},
      {"goal/open_top_drawer", [](Script& s) { return s.open_drawer("top drawer"); }},
      {"goal/bowl_on_plate", [](Script& s) { return s.pick_and_place_on("black bowl", "plate", 0.2, 0.0); }},
      {"goal/push_plate_to_front",
       [](Script& s) {
         const auto p = s.object("plate");
         const Eigen::Vector3d c = p.aabb.center();
         const double x0 = p.aabb.min.x() - 0.025;
         return s.run({wp({x0, c.y(), 0.2}, 1), wp({x0, c.y(), 0.024}, 1, 0, 0.5),
                       wp({x0 + (0.25 - c.x()), c.y(), 0.024}, 1, 0, 0.4), wp({x0 + (0.25 - c.x()) - 0.03, c.y(), 0.2}, 1)});
       }},
      {"goal/cup_in_bowl",
       [](Script& s) {
         const auto cup = s.object("white cup");
         const double h = cup.aabb.max.z() - cup.aabb.min.z();
         if (!s.pick("white cup", 0.22, h - 0.014)) return false;
         const auto bowl = s.object("black bowl");
         return s.place("white cup", bowl.aabb.center().head<2>(), bowl.aabb.min.z() + 0.014, 0.22);
       }},
      {"goal/bottle_on_cabinet",
       [](Script& s) {
         const auto b = s.object("red bottle");
         if (!s.pick("red bottle", 0.4, b.aabb.max.z() - b.aabb.min.z() - 0.065)) return false;
         const auto cab = s.object("cabinet");
         return s.place("red bottle", cab.pose.position.head<2>(), cab.aabb.max.z() + 0.01, 0.4);
       }},
      {"long/both_cups_on_tray",
       [](Script& s) {
         const auto tray = s.object("tray");
         const Eigen::Vector2d c = tray.aabb.center().head<2>();
         if (!s.pick("red cup", 0.22) || !s.place("red cup", c + Eigen::Vector2d(0, -0.055), tray.aabb.min.z() + 0.015)) return false;
         return s.pick("blue cup", 0.22) && s.place("blue cup", c + Eigen::Vector2d(0, 0.055), tray.aabb.min.z() + 0.015);
       }},
      {"long/open_drawer_put_bowl_inside",
       [](Script& s) {
         if (!s.open_drawer("top drawer")) return false;
         const auto cab = s.object("cabinet");
         const auto drawer = s.object("top drawer");
         const double front_face = cab.pose.position.x() + 0.1;   // cabinet depth 0.2 m
         const double panel_inner = drawer.aabb.max.x() - 0.066;  // handle bar and panel ahead of it
         if (!s.pick("black bowl", 0.32, -1.0, 0.0)) return false;
         return s.place("black bowl", {0.5 * (front_face + panel_inner), drawer.aabb.center().y()},
                        drawer.aabb.min.z() + 0.015, 0.32);
       }},
      {"rlbench/take_lid_off_saucepan",
       [](Script& s) {
         if (!s.pick("lid", 0.2, 0.034)) return false;
         const auto pan = s.object("saucepan");
         return s.place("lid", {pan.pose.position.x() + 0.2, pan.pose.position.y() + 0.05}, 0.008, 0.2);
       }},
      {"rlbench/close_drawer", [](Script& s) { return s.close_drawer("top drawer"); }},
      {"rlbench/push_button",
       [](Script& s) {
         const auto b = s.object("red button");
         return s.press(b.pose.position.x(), b.pose.position.y(), b.aabb.max.z() - 0.011);
       }},
      {"rlbench/rubbish_in_bin", [](Script& s) { return s.pick_and_place_in("rubbish", "bin", 0.3); }},
      {"rlbench/turn_off_lamp",
       [](Script& s) {
         // The rocker's raised end: 2 cm along its own +y (the lamp may be turned).
         const auto sw = s.object("lamp switch");
         const Eigen::Vector3d end = sw.pose.position + sw.pose.orientation * Eigen::Vector3d(0, 0.02, 0);
         return s.press(end.x(), end.y(), 0.021);
       }},
  };
  return all;
}

}  // namespace vireskill::sim::scripted
