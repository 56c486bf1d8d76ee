# The ROS bridge end to end against a real roscore (label "ros"): the sim node
# and vireskill_ros, driven through their services by ros_call.
add_executable(vireskill_ros_call ros_call.cpp)
target_link_libraries(vireskill_ros_call PRIVATE vireskill_ros_messages nlohmann_json::nlohmann_json)
foreach(case train_and_replay controller_silent camera_stopped sim_killed tool_paths launch_file)
  add_test(NAME ros:${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/ros_bridge.py ${PROJECT_BINARY_DIR}/bin $<TARGET_FILE:vireskill_ros_call> ${case})
  set_tests_properties(ros:${case} PROPERTIES TIMEOUT 600 LABELS ros)
endforeach()
# The in-process side of the bridge's overhead benchmark (tests/bench/ros_bridge_overhead.py).
add_executable(vireskill_replay_in_process replay_in_process.cpp)
target_link_libraries(vireskill_replay_in_process PRIVATE vireskill::vireskill vireskill::mujoco vireskill_warnings)
# The link's parts that need no master (config JSON, image conversion, result mapping).
add_executable(unit_ros test_ros_link_parts.cpp $<TARGET_OBJECTS:vireskill_catch_main>)
target_link_libraries(unit_ros PRIVATE vireskill::ros vireskill_ros_support Catch2::Catch2 vireskill_warnings)
catch_discover_tests(unit_ros TEST_PREFIX "unit_ros:" PROPERTIES TIMEOUT 60)
