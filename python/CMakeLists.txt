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
# Where `cmake --install` puts the package, relative to the prefix: the
# shallowest entry of the interpreter's own sys.path under the prefix (Debian's
# lib/python3.11/dist-packages for /usr/local, lib/python3/dist-packages for
# /usr; lib64/python3.X/site-packages elsewhere), else its prefix scheme's
# platlib (a staging prefix). Set VIRESKILL_PYTHON_INSTALL_DIR to choose.
if(NOT VIRESKILL_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${Python_EXECUTABLE} -c "import os, sys, sysconfig
p = os.path.abspath(sys.argv[1])
d = [e for e in sys.path if e.startswith(p + os.sep) and e.endswith(('site-packages', 'dist-packages'))]
d = sorted((os.path.relpath(e, p) for e in d), key=lambda r: (r.count(os.sep), len(r)))
print(d[0] if d else sysconfig.get_path('platlib', 'posix_prefix', vars={'base': p, 'platbase': p})[len(p) + 1:])"
            ${CMAKE_INSTALL_PREFIX}
    OUTPUT_VARIABLE _py_site OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _py_site_rc)
  if(NOT _py_site_rc EQUAL 0 OR _py_site STREQUAL "")
    set(_py_site "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages")
  endif()
  set(VIRESKILL_PYTHON_INSTALL_DIR "${_py_site}" CACHE STRING "where the Python package is installed, relative to the prefix")
endif()
message(STATUS "vireskill: the Python package installs into <prefix>/${VIRESKILL_PYTHON_INSTALL_DIR}")
# Installed by CMake, the extension finds libvireskill*.so in the prefix's
# library directory; the pip build (setup.py) sets CMAKE_INSTALL_RPATH=$ORIGIN
# itself and puts the libraries beside it.
if(NOT CMAKE_INSTALL_RPATH)
  file(RELATIVE_PATH _py_to_lib "/p/${VIRESKILL_PYTHON_INSTALL_DIR}/vireskill" "/p/${CMAKE_INSTALL_LIBDIR}")
  set_target_properties(vireskill_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_py_to_lib}")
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

install(TARGETS vireskill_python LIBRARY DESTINATION ${VIRESKILL_PYTHON_INSTALL_DIR}/vireskill)
install(FILES ${_py_files} DESTINATION ${VIRESKILL_PYTHON_INSTALL_DIR}/vireskill)
install(FILES ${_py_stubs} DESTINATION ${VIRESKILL_PYTHON_INSTALL_DIR}/vireskill/_core)
