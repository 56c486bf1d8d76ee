# pytest over the built package, one ctest case per test file.
# Under the sanitizers, Python itself is not instrumented: their runtimes are
# preloaded and LeakSanitizer is off (CPython's arenas look like leaks), as
# for tests/capi's ctypes host.
set(_py_env "PYTHONPATH=${VIRESKILL_PYTHON_PATH}:${CMAKE_CURRENT_SOURCE_DIR}" "PYTHONDONTWRITEBYTECODE=1")
if(CMAKE_CXX_FLAGS MATCHES "sanitize=address")
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE _ubsan OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND _py_env "LD_PRELOAD=${_asan}:${_ubsan}" "ASAN_OPTIONS=detect_leaks=0")
endif()
file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(t IN LISTS _py_tests)
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME python:${name}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${t}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set(_env ${_py_env})
  if(name STREQUAL "test_postgres" OR name STREQUAL "test_distributed")  # against ctest's PostgreSQL server
    list(APPEND _env "VIRESKILL_TEST_POSTGRES=${VIRESKILL_TEST_POSTGRES_URL}")
    set_tests_properties(python:${name} PROPERTIES FIXTURES_REQUIRED postgres)
  endif()
  # Under the sanitizers every worker process of test_distributed's Dask
  # cluster runs the instrumented library (about 10x slower): more time, not fewer cases.
  set(_timeout 600)
  if(CMAKE_CXX_FLAGS MATCHES "sanitize")
    set(_timeout 2400)
  endif()
  set_tests_properties(python:${name} PROPERTIES TIMEOUT ${_timeout} ENVIRONMENT "${_env}")
endforeach()

# The checked-in typing stubs match the built extension, and mypy checks user
# code against them (a correct file passes, a wrong one is rejected).
add_test(NAME python:stubs_current
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/python/generate_stubs.py --check ${PROJECT_SOURCE_DIR}/python)
add_test(NAME python:mypy_accepts
  COMMAND /usr/bin/python3 -m mypy --no-incremental --cache-dir=/dev/null ${CMAKE_CURRENT_SOURCE_DIR}/typed_user_code.py)
add_test(NAME python:mypy_rejects
  COMMAND /usr/bin/python3 -m mypy --no-incremental --cache-dir=/dev/null ${CMAKE_CURRENT_SOURCE_DIR}/bad_user_code.py)
# Rejected for the planted mistakes (not, say, for a missing module).
set_tests_properties(python:mypy_rejects PROPERTIES
  PASS_REGULAR_EXPRESSION "bad_user_code.py:4: error: Argument 1 to \"Task\" has incompatible type \"int\"; expected \"str\".*bad_user_code.py:5: error: Incompatible types in assignment.*bad_user_code.py:6: error: Incompatible types in assignment.*bad_user_code.py:7: error: Incompatible types in assignment")
set_tests_properties(python:stubs_current python:mypy_accepts python:mypy_rejects PROPERTIES TIMEOUT 300
  ENVIRONMENT "${_py_env}")

# The notebook example runs top to bottom in a real Jupyter kernel (nbclient).
add_test(NAME python:notebook
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_notebook.py ${PROJECT_SOURCE_DIR}/examples/notebooks/quickstart.ipynb
          ${CMAKE_CURRENT_BINARY_DIR}/notebook)
set_tests_properties(python:notebook PROPERTIES TIMEOUT 600 ENVIRONMENT "${_py_env}")
