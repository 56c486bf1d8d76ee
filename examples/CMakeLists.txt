# Examples built in-tree. examples/consumer/ is a separate project built by a
# ctest case against a staged install (tests/integration).
if(TARGET vireskill_mujoco)
  add_subdirectory(sim_render)
endif()

# The built-in demo (scripts/demo runs it): needs the MuJoCo world.
if(TARGET vireskill_mujoco)
  add_executable(vireskill_tour tour/main.cpp)
  target_link_libraries(vireskill_tour PRIVATE vireskill::vireskill vireskill::mujoco vireskill_warnings)
endif()

# One task planned, executed, diagnosed and repaired (offline planner + state reflector).
if(TARGET vireskill_mujoco)
  add_executable(vireskill_plan_and_repair plan_and_repair/main.cpp)
  target_link_libraries(vireskill_plan_and_repair PRIVATE vireskill::vireskill vireskill::mujoco vireskill_warnings)
endif()
