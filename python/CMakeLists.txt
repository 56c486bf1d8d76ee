# vireskill._core (pybind11) and the pure-Python package around it. The build
# tree gets a ready-to-import package at ${PROJECT_BINARY_DIR}/python
# (PYTHONPATH=<build>/python): the .py files are copied there on every build
# and the extension is built into it.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(WARNING "vireskill: pybind11 not found (apt install pybind11-dev python3-dev); the Python bindings are not built")
  return()
endif()
message(STATUS "vireskill: Python bindings for ${Python_EXECUTABLE} (pybind11 ${pybind11_VERSION})")

file(GLOB _py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(vireskill_python ${_py_sources})
set(_py_package ${PROJECT_BINARY_DIR}/python/vireskill)
set_target_properties(vireskill_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${_py_package})
# Installed by CMake (lib/python3/dist-packages/vireskill/), the extension finds
# libvireskill*.so three levels up; the pip build (setup.py) sets
# CMAKE_INSTALL_RPATH=$ORIGIN itself and puts the libraries beside it.
if(NOT CMAKE_INSTALL_RPATH)
  set_target_properties(vireskill_python PROPERTIES INSTALL_RPATH "$ORIGIN/../../..")
endif()
target_include_directories(vireskill_python PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(vireskill_python PRIVATE vireskill::vireskill vireskill::testing nlohmann_json::nlohmann_json
                                               vireskill_warnings)
vireskill_use_mujoco_world(vireskill_python)

file(GLOB _py_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vireskill/*.py ${CMAKE_CURRENT_SOURCE_DIR}/vireskill/py.typed)
# The extension's typing stubs (python/generate_stubs.py writes them; python:stubs_current checks them).
file(GLOB _py_stubs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vireskill/_core/*.pyi)
add_custom_target(vireskill_python_files ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_py_package}/_core
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_py_files} ${_py_package}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_py_stubs} ${_py_package}/_core
  DEPENDS ${_py_files} ${_py_stubs}
  COMMENT "Copying the vireskill Python package into the build tree")
add_dependencies(vireskill_python vireskill_python_files)
set(VIRESKILL_PYTHON_PATH ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "PYTHONPATH of the built package")

install(TARGETS vireskill_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/vireskill)
install(FILES ${_py_files} DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/vireskill)
install(FILES ${_py_stubs} DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/vireskill/_core)
