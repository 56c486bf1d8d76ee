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

# The README's C++ example: a task planned offline, executed, stored as a skill.
if(TARGET vireskill_mujoco)
  add_executable(vireskill_cpp_quickstart cpp_quickstart/main.cpp)
  target_link_libraries(vireskill_cpp_quickstart PRIVATE vireskill::vireskill vireskill::mujoco vireskill_warnings)
  if(VIRESKILL_BUILD_TESTS)  # the example runs to a stored skill (the suite's first task, seed 1)
    add_test(NAME sim:cpp_quickstart_example COMMAND vireskill_cpp_quickstart ${CMAKE_CURRENT_BINARY_DIR}/cpp_quickstart.db)
    set_tests_properties(sim:cpp_quickstart_example PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "stored as version [0-9]+")
  endif()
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
