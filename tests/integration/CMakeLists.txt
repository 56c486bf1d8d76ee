# Installs vireskill into a staging prefix, then configures, builds and runs
# examples/consumer against it using only find_package(vireskill).
add_test(NAME integration:install_and_consume
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE=${PROJECT_SOURCE_DIR}/examples/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -DCXX=${CMAKE_CXX_COMPILER}
    -DCXX_FLAGS=${CMAKE_CXX_FLAGS}
    -DLINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_and_consume.cmake)
set_tests_properties(integration:install_and_consume PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# The HTML report, rendered in a real browser (headless Chromium).
add_executable(make_sample_report make_sample_report.cpp)
target_link_libraries(make_sample_report PRIVATE vireskill::vireskill vireskill_warnings)
add_test(NAME integration:report_in_chromium
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_in_chromium.sh $<TARGET_FILE:make_sample_report>
          ${CMAKE_CURRENT_BINARY_DIR}/sample_report)
set_tests_properties(integration:report_in_chromium PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)

# The `vireskill` command end to end on a one-task MuJoCo suite.
if(TARGET vireskill_mujoco)
  add_test(NAME integration:cli_end_to_end
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_end_to_end.sh $<TARGET_FILE:vireskill_cli>
            ${PROJECT_SOURCE_DIR}/src/sim/tasks/rlbench/push_button.json ${CMAKE_CURRENT_BINARY_DIR}/cli)
  set_tests_properties(integration:cli_end_to_end PROPERTIES TIMEOUT 300)
endif()
