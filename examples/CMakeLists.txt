# Examples built in-tree. examples/consumer/ is a separate project built by a
# ctest case against a staged install (tests/integration).
if(TARGET vireskill_mujoco)
  add_subdirectory(sim_render)
endif()
