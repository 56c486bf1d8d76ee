# Examples built in-tree. examples/consumer/ is a separate project built by a
# ctest case against a staged install (tests/integration).
if(TARGET vireskill_mujoco)
  add_subdirectory(sim_render)
endif()

# The built-in demo (scripts/demo runs it): needs the MuJoCo world.
if(TARGET vireskill_mujoco)
  add_executable(vireskill_tour tour/main.cpp)
  target_link_libraries(vireskill_tour PRIVATE vireskill::vireskill vireskill::testing vireskill::mujoco vireskill_warnings)
endif()

# One task planned, executed, diagnosed and repaired (offline planner + state reflector).
if(TARGET vireskill_mujoco)
  add_executable(vireskill_plan_and_repair plan_and_repair/main.cpp)
  target_link_libraries(vireskill_plan_and_repair PRIVATE vireskill::vireskill vireskill::mujoco vireskill_warnings)
endif()

# A host written in C against the C ABI (docs/c-api.md): its own world, the planner, the loop.
if(TARGET vireskill_c)
  add_executable(vireskill_c_host c_host/main.c)
  set_target_properties(vireskill_c_host PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)
  target_compile_options(vireskill_c_host PRIVATE -Wall -Wextra -Werror -pedantic)
  target_link_libraries(vireskill_c_host PRIVATE vireskill::c m)
  if(VIRESKILL_BUILD_TESTS)  # the example runs to success
    add_test(NAME capi:c_host_example COMMAND vireskill_c_host ${CMAKE_CURRENT_BINARY_DIR}/c_host_run)
    set_tests_properties(capi:c_host_example PROPERTIES TIMEOUT 300)
  endif()
endif()
