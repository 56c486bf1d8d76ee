# sim_tests: the MuJoCo world, its task suite and camera.
file(GLOB _sim_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(sim_tests ${_sim_test_sources} $<TARGET_OBJECTS:vireskill_catch_main>)
target_link_libraries(sim_tests PRIVATE vireskill::mujoco vireskill::testing vireskill_test_support Catch2::Catch2 vireskill_warnings
                                        mujoco::mujoco)
# test_world.cpp checks the private MuJoCo error trap (src/sim/mujoco_errors.hpp).
target_include_directories(sim_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
catch_discover_tests(sim_tests TEST_PREFIX "sim:" PROPERTIES TIMEOUT 1200)

# The perception reflector's agreement with the oracle (docs/reflect.md):
# a bounded measurement in ctest with a threshold it can fail; the documented
# figure is the same tool with --failures 200.
add_executable(reflector_agreement tools/reflector_agreement.cpp)
target_link_libraries(reflector_agreement PRIVATE vireskill::mujoco vireskill_warnings)
add_test(NAME sim:reflector_agreement COMMAND reflector_agreement --failures 40 --min-agreement 0.6 --jobs 2)
set_tests_properties(sim:reflector_agreement PROPERTIES TIMEOUT 1200 RUN_SERIAL TRUE LABELS sim)

# LIBERO's 40 task files: the scripted solution solves each on most seeds and
# doing nothing never does (docs/sim.md, "LIBERO's task files").
add_executable(libero_solvability tools/libero_solvability.cpp)
target_link_libraries(libero_solvability PRIVATE vireskill::mujoco vireskill_warnings)
# Sanitizer builds run the world ~10x slower: one seed of each task, for memory safety (no threshold).
set(_solvability_args --seeds 10 --min-successes 8 --max-unsupported 4)
if(CMAKE_CXX_FLAGS MATCHES "sanitize")
  set(_solvability_args --seeds 1 --min-successes 0 --max-unsupported 40)
endif()
add_test(NAME sim:libero_solvability
         COMMAND libero_solvability --libero ${PROJECT_SOURCE_DIR}/tests/data/libero_bddl ${_solvability_args} --jobs 2)
set_tests_properties(sim:libero_solvability PROPERTIES TIMEOUT 2400 RUN_SERIAL TRUE LABELS "sim;libero")
# The same scripted solutions on the Panda arm (issue 35), on the issue's own
# protocol (8 of 10 seeds): 36 of 40 when last measured, the issue's target
# (docs/sim.md lists the 4 others and why); a margin of one, as four tasks
# pass on exactly 8 seeds.
set(_arm_args --seeds 10 --min-successes 8 --max-unsupported 5)
if(CMAKE_CXX_FLAGS MATCHES "sanitize")
  set(_arm_args --seeds 1 --min-successes 0 --max-unsupported 40 --tasks libero_object/pick_up_the_milk_and_place_it_in_the_basket)
endif()
add_test(NAME sim:libero_solvability_panda
         COMMAND libero_solvability --libero ${PROJECT_SOURCE_DIR}/tests/data/libero_bddl ${_arm_args} --jobs 2 --robot panda)
set_tests_properties(sim:libero_solvability_panda PROPERTIES TIMEOUT 1200 RUN_SERIAL TRUE LABELS "sim;libero;arm")
