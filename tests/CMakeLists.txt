find_package(Catch2 2 REQUIRED)
include(Catch)

# The Catch2 main is slow to compile: build it once, at -O0, in its own object library.
add_library(vireskill_catch_main OBJECT catch_main.cpp)
target_link_libraries(vireskill_catch_main PUBLIC Catch2::Catch2)
target_compile_options(vireskill_catch_main PRIVATE -O0)

# Test helpers shared by the test executables (fixtures, data paths).
add_library(vireskill_test_support INTERFACE)
target_include_directories(vireskill_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(vireskill_test_support INTERFACE
  VIRESKILL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# The PostgreSQL test server (fixture "postgres"): started before the first
# test that needs it, stopped after the last. Its directory is outside the
# build tree (the server runs as the postgres user, who may not enter it) and
# unique per build tree.
string(MD5 _pg_hash "${CMAKE_BINARY_DIR}")
string(SUBSTRING "${_pg_hash}" 0 10 _pg_hash)
set(VIRESKILL_TEST_POSTGRES_DIR "/tmp/vireskill-test-pg-${_pg_hash}")
set(VIRESKILL_POSTGRES_SERVER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/support/postgres_server.sh)
add_test(NAME postgres:start COMMAND ${VIRESKILL_POSTGRES_SERVER_SCRIPT} start ${VIRESKILL_TEST_POSTGRES_DIR})
add_test(NAME postgres:stop COMMAND ${VIRESKILL_POSTGRES_SERVER_SCRIPT} stop ${VIRESKILL_TEST_POSTGRES_DIR})
set_tests_properties(postgres:start PROPERTIES FIXTURES_SETUP postgres TIMEOUT 120)
set_tests_properties(postgres:stop PROPERTIES FIXTURES_CLEANUP postgres TIMEOUT 120)
set(VIRESKILL_TEST_POSTGRES_URL
    "postgresql:///vireskill_test?host=${VIRESKILL_TEST_POSTGRES_DIR}/socket&user=vireskill")
target_compile_definitions(vireskill_test_support INTERFACE
  VIRESKILL_POSTGRES_SERVER_SCRIPT="${VIRESKILL_POSTGRES_SERVER_SCRIPT}")
# Test executables whose cases use the server.
set(VIRESKILL_POSTGRES_TESTS conformance unit_memory unit_loop)
# vireskill_requires_postgres(<test names...>): those tests run with the server.
function(vireskill_requires_postgres)
  set_tests_properties(${ARGN} PROPERTIES FIXTURES_REQUIRED postgres
                       ENVIRONMENT "VIRESKILL_TEST_POSTGRES=${VIRESKILL_TEST_POSTGRES_URL}")
endfunction()

# vireskill_add_test(<name> <source-glob-dir>): one Catch2 executable from every
# .cpp in the folder, registered test case by test case.
function(vireskill_add_test name dir)
  file(GLOB _src CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(NOT _src)
    return()
  endif()
  add_executable(${name} ${_src} $<TARGET_OBJECTS:vireskill_catch_main>)
  target_link_libraries(${name} PRIVATE vireskill::vireskill vireskill::testing vireskill_test_support Catch2::Catch2
                                        vireskill_warnings ${ARGN})
  set(_props TIMEOUT 300)
  if(name IN_LIST VIRESKILL_POSTGRES_TESTS)
    list(APPEND _props FIXTURES_REQUIRED postgres
         ENVIRONMENT "VIRESKILL_TEST_POSTGRES=${VIRESKILL_TEST_POSTGRES_URL}")
  endif()
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES ${_props})
endfunction()

# Unit tests: one executable per module folder under tests/unit/.
file(GLOB _unit_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
foreach(d IN LISTS _unit_dirs)
  if(IS_DIRECTORY ${d})
    get_filename_component(m ${d} NAME)
    vireskill_add_test(unit_${m} ${d})
    # A unit folder may link extra test-only dependencies (unit/models: the
    # loopback HTTP server) from a deps.cmake beside its sources.
    if(TARGET unit_${m} AND EXISTS ${d}/deps.cmake)
      include(${d}/deps.cmake)
    endif()
  endif()
endforeach()
if(TARGET vireskill_mujoco)
  add_subdirectory(sim)
endif()
if(TARGET vireskill_ros AND TARGET vireskill_sim_ros)
  add_subdirectory(ros)
endif()
vireskill_add_test(conformance ${CMAKE_CURRENT_SOURCE_DIR}/conformance)
if(TARGET vireskill_c)
  add_subdirectory(capi)
endif()
if(TARGET vireskill_python)
  add_subdirectory(${PROJECT_SOURCE_DIR}/python/tests ${CMAKE_CURRENT_BINARY_DIR}/python)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
if(VIRESKILL_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
