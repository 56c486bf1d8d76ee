# pytest over the built package, one ctest case per test file.
file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(t IN LISTS _py_tests)
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME python:${name}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${t}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python:${name} PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${VIRESKILL_PYTHON_PATH}:${CMAKE_CURRENT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
