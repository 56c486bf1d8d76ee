# The C ABI from C (C11, warnings as errors) and from Python's ctypes.
add_executable(capi_test_c test_capi.c)
set_target_properties(capi_test_c PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_test_c PRIVATE -Wall -Wextra -Werror -pedantic)
find_package(Threads REQUIRED)
target_include_directories(capi_test_c PRIVATE ${PROJECT_SOURCE_DIR}/examples/c_host)  # c_world.h
target_link_libraries(capi_test_c PRIVATE vireskill::c Threads::Threads m)
add_test(NAME capi:c COMMAND capi_test_c ${CMAKE_CURRENT_BINARY_DIR}/c_runs)
set_tests_properties(capi:c PROPERTIES TIMEOUT 300)

# A C host's own planner, reflector and skill store under vsk_train.
add_executable(capi_test_host_parts test_capi_host_parts.c)
set_target_properties(capi_test_host_parts PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_test_host_parts PRIVATE -Wall -Wextra -Werror -pedantic)
target_include_directories(capi_test_host_parts PRIVATE ${PROJECT_SOURCE_DIR}/examples/c_host)
target_link_libraries(capi_test_host_parts PRIVATE vireskill::c Threads::Threads m)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/host_parts_runs)
add_test(NAME capi:host_parts COMMAND capi_test_host_parts ${CMAKE_CURRENT_BINARY_DIR}/host_parts_runs)
set_tests_properties(capi:host_parts PROPERTIES TIMEOUT 300)

# The library's parts from C: embedders, store I/O, retriever, optimiser,
# motion, rollouts and reflectors, evaluation alone, the MuJoCo world.
add_executable(capi_test_parts test_capi_parts.c)
set_target_properties(capi_test_parts PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_test_parts PRIVATE -Wall -Wextra -Werror -pedantic)
target_include_directories(capi_test_parts PRIVATE ${PROJECT_SOURCE_DIR}/examples/c_host)
target_link_libraries(capi_test_parts PRIVATE vireskill::c m)
target_compile_definitions(capi_test_parts PRIVATE VSK_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/parts_runs)
add_test(NAME capi:parts COMMAND capi_test_parts ${CMAKE_CURRENT_BINARY_DIR}/parts_runs)
set_tests_properties(capi:parts PROPERTIES TIMEOUT 300)

# The store by PostgreSQL URL, against ctest's test server.
add_executable(capi_test_postgres test_capi_postgres.c)
set_target_properties(capi_test_postgres PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(capi_test_postgres PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(capi_test_postgres PRIVATE vireskill::c)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/postgres_runs)
add_test(NAME capi:postgres COMMAND capi_test_postgres ${CMAKE_CURRENT_BINARY_DIR}/postgres_runs)
set_tests_properties(capi:postgres PROPERTIES TIMEOUT 120)
vireskill_requires_postgres(capi:postgres)

# The header compiles on its own — nothing but itself and the C library —
# as strict C11 and as C++: at build time (its macros used from C) and as a
# ctest that compiles the bare header file.
add_library(capi_header_c OBJECT header_only.c)
set_target_properties(capi_header_c PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)
target_compile_options(capi_header_c PRIVATE -Wall -Wextra -Werror -pedantic)
target_include_directories(capi_header_c PRIVATE ${PROJECT_SOURCE_DIR}/capi/include)
add_test(NAME capi:header_alone
  COMMAND sh -c "${CMAKE_C_COMPILER} -std=c11 -pedantic -Werror -Wall -Wextra -fsyntax-only -x c \"$0\" && ${CMAKE_CXX_COMPILER} -std=c++20 -pedantic -Werror -Wall -Wextra -fsyntax-only -x c++ \"$0\""
          ${PROJECT_SOURCE_DIR}/capi/include/vireskill/vireskill.h)

# The next checks read a shared library (or load one, for ctypes): a
# BUILD_SHARED_LIBS=OFF build has libvireskill_c.a instead.
get_target_property(_capi_type vireskill_c TYPE)
if(NOT _capi_type STREQUAL "SHARED_LIBRARY")
  return()
endif()

# Only vsk_* is exported from libvireskill_c.so.
add_test(NAME capi:exports COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_exports.sh $<TARGET_FILE:vireskill_c>)

# A host in Python with ctypes only: its own environment, the offline planner, a training run.
add_test(NAME capi:ctypes_host COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/ctypes_host.py
         $<TARGET_FILE:vireskill_c> ${CMAKE_CURRENT_BINARY_DIR}/ctypes_runs)
set_tests_properties(capi:ctypes_host PROPERTIES TIMEOUT 300)
if(CMAKE_CXX_FLAGS MATCHES "sanitize=address")
  # Python itself is not instrumented: the sanitizer runtimes must be loaded
  # first, and CPython's arenas look like leaks to LeakSanitizer.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE _ubsan OUTPUT_STRIP_TRAILING_WHITESPACE)
  set_tests_properties(capi:ctypes_host PROPERTIES
    ENVIRONMENT "LD_PRELOAD=${_asan}:${_ubsan};ASAN_OPTIONS=detect_leaks=0")
endif()

# The ABI may only grow: abidiff against capi/abi/libvireskill_c.abi (needs abigail-tools).
add_test(NAME capi:abi_compatible
  COMMAND ${PROJECT_SOURCE_DIR}/capi/abi/check_abi.sh $<TARGET_FILE:vireskill_c>
          ${PROJECT_SOURCE_DIR}/capi/include/vireskill)
