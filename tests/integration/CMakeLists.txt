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

# The module table of docs/architecture.md, checked on every #include.
add_test(NAME integration:module_rules
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_module_dag.py ${PROJECT_SOURCE_DIR})

# Hidden visibility holds: the C++ libraries export the vireskill namespace only.
get_target_property(_vireskill_type vireskill TYPE)
if(_vireskill_type STREQUAL "SHARED_LIBRARY")
  set(_exported_libraries $<TARGET_FILE:vireskill> $<TARGET_FILE:vireskill_testing>)
  if(TARGET vireskill_mujoco)
    list(APPEND _exported_libraries $<TARGET_FILE:vireskill_mujoco>)
  endif()
  if(TARGET vireskill_ros)
    list(APPEND _exported_libraries $<TARGET_FILE:vireskill_ros>)
  endif()
  add_test(NAME integration:library_exports
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_library_exports.sh ${_exported_libraries})
endif()

# The HTML report, rendered in a real browser (headless Chromium).
add_executable(make_sample_report make_sample_report.cpp)
target_link_libraries(make_sample_report PRIVATE vireskill::vireskill vireskill::testing vireskill_warnings)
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

  # Databases the command is not asked to change stay byte for byte as they
  # were: export onto its own input, damaged files, reads (issue 34).
  add_test(NAME integration:cli_databases
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_databases.sh $<TARGET_FILE:vireskill_cli>
            ${PROJECT_SOURCE_DIR}/src/sim/tasks/rlbench/push_button.json ${CMAKE_CURRENT_BINARY_DIR}/cli_databases)
  set_tests_properties(integration:cli_databases PROPERTIES TIMEOUT 300)
  vireskill_requires_postgres(integration:cli_databases)

  # Untrusted text printed escaped; empty instructions, `--store ""` and names given twice refused.
  add_test(NAME integration:cli_untrusted_input
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_untrusted_input.sh $<TARGET_FILE:vireskill_cli>
            ${PROJECT_SOURCE_DIR}/src/sim/tasks/rlbench/push_button.json ${CMAKE_CURRENT_BINARY_DIR}/cli_untrusted_input)
  set_tests_properties(integration:cli_untrusted_input PROPERTIES TIMEOUT 300)

  # LIBERO's BDDL files through the command line: import, list, show, train.
  add_test(NAME integration:cli_libero
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_libero.sh $<TARGET_FILE:vireskill_cli> ${PROJECT_SOURCE_DIR}/tests/data/libero_bddl
            ${CMAKE_CURRENT_BINARY_DIR}/cli_libero)
  set_tests_properties(integration:cli_libero PROPERTIES TIMEOUT 300)

  # The paper's Table I offline: all six strategies, labelled columns, no
  # planner call in evaluation (docs/loop.md "Strategies").
  add_test(NAME integration:six_strategies
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/six_strategies.py $<TARGET_FILE:vireskill_cli>
            ${CMAKE_CURRENT_BINARY_DIR}/six_strategies)
  set_tests_properties(integration:six_strategies PROPERTIES TIMEOUT 1500 RUN_SERIAL TRUE)

  # Trainers in several processes sharing one PostgreSQL memory (a server of the test's own).
  add_test(NAME integration:cli_postgres
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_postgres.py $<TARGET_FILE:vireskill_cli>
            ${VIRESKILL_POSTGRES_SERVER_SCRIPT} ${CMAKE_CURRENT_BINARY_DIR}/cli_postgres)
  set_tests_properties(integration:cli_postgres PROPERTIES TIMEOUT 600)

  # Two runs on one output directory: refused, or waited for with --wait.
  add_test(NAME integration:two_runs_one_directory
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/two_runs_one_directory.sh $<TARGET_FILE:vireskill_cli>
            ${PROJECT_SOURCE_DIR}/src/sim/tasks/rlbench/push_button.json ${CMAKE_CURRENT_BINARY_DIR}/two_runs)
  set_tests_properties(integration:two_runs_one_directory PROPERTIES TIMEOUT 300)

  # SIGKILL at seeded random moments of train + eval, resumed each time: the
  # final databases and report equal an uninterrupted run's, field by field.
  # Sanitizer builds run the world ~10x slower: one task and a few kills there
  # (the point under ASan is the memory safety of the resume paths).
  set(_resume_tasks ${CMAKE_CURRENT_BINARY_DIR}/resume_tasks)
  set(_chains --chains 6 --kills 5 --min-kills 20)
  set(_resume_timeout 1500)
  if(CMAKE_CXX_FLAGS MATCHES "sanitize")
    set(_resume_tasks ${CMAKE_CURRENT_BINARY_DIR}/resume_tasks_light)
    set(_chains --chains 2 --kills 3 --min-kills 3)
    set(_resume_timeout 2400)
  endif()
  add_test(NAME integration:kill_and_resume
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/kill_and_resume.py $<TARGET_FILE:vireskill_cli>
            ${_resume_tasks} ${CMAKE_CURRENT_BINARY_DIR}/resume ${_chains})
  set_tests_properties(integration:kill_and_resume PROPERTIES TIMEOUT ${_resume_timeout})
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/resume_tasks ${CMAKE_CURRENT_BINARY_DIR}/resume_tasks_light)
  configure_file(${PROJECT_SOURCE_DIR}/src/sim/tasks/rlbench/push_button.json
                 ${CMAKE_CURRENT_BINARY_DIR}/resume_tasks_light/push_button.json COPYONLY)
  # Three tasks whose first plans fail and get repaired: kills land in
  # planning, reflection, replanning, storing and evaluation.
  foreach(_task rlbench/push_button rlbench/rubbish_in_bin spatial/bowl_left_of_plate_on_plate)
    get_filename_component(_name ${_task} NAME)
    configure_file(${PROJECT_SOURCE_DIR}/src/sim/tasks/${_task}.json
                   ${CMAKE_CURRENT_BINARY_DIR}/resume_tasks/${_name}.json COPYONLY)
  endforeach()
endif()

# The Python package installed as a newcomer would, from a fresh clone into a
# fresh venv, offline (a full Release build of its own: the slowest case).
if(TARGET vireskill_python)
  add_test(NAME integration:pip_install_fresh_clone
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pip_install_fresh_clone.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/pip_fresh)
  set_tests_properties(integration:pip_install_fresh_clone PROPERTIES TIMEOUT 2400 LABELS packaging RUN_SERIAL TRUE)
endif()
